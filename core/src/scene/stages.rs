//! Scenes run as a list of stages on one state: each stage is the top-level scene with the
//! stage's fields replacing its own, and its model the top-level model with the stage's
//! merge patch applied.

use super::{Scene, merge_patch};
use crate::error::{CoreError, Result};
use crate::geometry::{Boundary, SimulationBox};
use crate::integrator::IntegratorKind;
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// The most stages a scene may have (every stage's engine is built before the first step).
pub const MAX_STAGES: usize = 10_000;

/// One stage of a scene: the top-level scene with the stage's fields replacing its own,
/// run on the state the previous stage left.
///
/// ```json
/// "stages": [
///   {"name": "settle", "steps": 4000, "model": {"damping": {"time": 10}}},
///   {"name": "release", "steps": 8000, "boundaries": ["open", "reflecting"]}
/// ]
/// ```
///
/// Each stage starts from the top-level scene, not from the stage before it: a field a
/// stage leaves out has its top-level value. `model` is a JSON merge patch (RFC 7386) on
/// the top-level model: its keys replace the model's, `null` removes one (switching that
/// term off). The engine is built afresh for every stage (in the stage's box, with its
/// time-step limits checked at the state it starts from); the state, and the time and
/// step count, carry on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageSpec {
    /// A short name for reports (default `stage K`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Number of steps.
    pub steps: u64,
    /// Time step (default: the scene's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Integrator (default: the scene's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<IntegratorKind>,
    /// One boundary per axis (default: the scene's); the box keeps its corner and lengths.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundaries: Option<Vec<Boundary>>,
    /// A merge patch on the scene's model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<serde_json::Value>,
}

/// A stage resolved into a scene of its own (no `stages`, its own `steps`).

#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// Its name.
    pub name: String,
    /// Where errors about it point (`stages[K]`, or empty for a scene without stages).
    pub field_prefix: String,
    /// The scene it runs.
    pub scene: Scene,
}

impl Stage {
    /// `error` with its field put under this stage (`model.damping` becomes
    /// `stages[1].model.damping`), so a message says which stage is wrong.
    pub fn locate(&self, error: CoreError) -> CoreError {
        located(error, &self.field_prefix, &self.name)
    }
}

/// Each stage's model, parsed and validated, from the top-level model's JSON and the stages'
/// patches; each stage's other fields are validated too.
pub(super) fn stage_models(scene: &Scene, model_json: &serde_json::Value) -> Result<Vec<Model>> {
    let mut models = Vec::with_capacity(scene.stages.len());
    for (k, spec) in scene.stages.iter().enumerate() {
        let prefix = format!("stages[{k}]");
        let locate = |e: CoreError| located(e, &prefix, &stage_name(spec, k));
        let mut json = model_json.clone();
        if let Some(patch) = &spec.model {
            merge_patch(&mut json, patch);
        }
        let model = Model::from_value(&json).map_err(locate)?;
        let mut stage_scene = stage_scene(scene, spec, model.clone());
        stage_scene.stage_models.clear();
        stage_scene.validate().map_err(locate)?;
        model.validate(scene.dimension).map_err(locate)?;
        super::limits::check_kernel(&model, scene.dimension, "model.h").map_err(locate)?;
        models.push(model);
    }
    Ok(models)
}

fn stage_name(spec: &StageSpec, k: usize) -> String {
    spec.name.clone().unwrap_or_else(|| format!("stage {}", k + 1))
}

fn stage_scene(scene: &Scene, spec: &StageSpec, model: Model) -> Scene {
    let mut out = scene.clone();
    out.stages.clear();
    out.stage_models.clear();
    out.steps = spec.steps;
    if let Some(dt) = spec.dt {
        out.dt = dt;
    }
    if let Some(integrator) = spec.integrator {
        out.integrator = integrator;
    }
    if let Some(b) = &spec.boundaries {
        out.boundaries = Some(b.clone());
    }
    out.model = model;
    out
}

/// `error` with its field put under `prefix` (`model.damping` becomes
/// `stages[1].model.damping`), and an instability naming the stage.
fn located(error: CoreError, prefix: &str, name: &str) -> CoreError {
    if prefix.is_empty() {
        return error;
    }
    match error {
        CoreError::Unstable { step, time, reason } => {
            CoreError::Unstable { step, time, reason: format!("in {prefix} ({name}): {reason}") }
        }
        other => other.within(prefix),
    }
}

impl Scene {
    /// The stages to run: the scene itself when it has none, else each stage resolved
    /// against the top-level scene (already validated when the scene loaded).
    pub fn resolved_stages(&self) -> Result<Vec<Stage>> {
        if self.stages.is_empty() {
            let mut scene = self.clone();
            scene.stages.clear();
            let name = self.name.clone().unwrap_or_else(|| "run".into());
            return Ok(vec![Stage { name, field_prefix: String::new(), scene }]);
        }
        if self.stage_models.len() != self.stages.len() {
            return Err(CoreError::invalid(
                "stages",
                "stages resolved when the scene loaded (build scenes with Scene::from_value)",
            ));
        }
        Ok(self
            .stages
            .iter()
            .zip(&self.stage_models)
            .enumerate()
            .map(|(k, (spec, model))| Stage {
                name: stage_name(spec, k),
                field_prefix: format!("stages[{k}]"),
                scene: stage_scene(self, spec, model.clone()),
            })
            .collect())
    }

    /// `Ok` for a scene of one stage; commands that run one engine once (`compare`,
    /// `lyapunov`, `export-lammps`) call it before they start.
    pub fn require_single_stage(&self, command: &str) -> Result<()> {
        if self.stages.is_empty() {
            Ok(())
        } else {
            Err(CoreError::invalid(
                "stages",
                format!(
                    "a scene without stages for `{command}` (it runs one engine once); this one has {} stages: use `isomorph run`",
                    self.stages.len()
                ),
            ))
        }
    }

    /// The box of a later stage: `bx` (the first stage's) with `boundaries`.
    pub fn box_with_boundaries<const D: usize>(
        bx: &SimulationBox<D>,
        boundaries: Option<&[Boundary]>,
    ) -> Result<SimulationBox<D>> {
        let Some(b) = boundaries else { return Ok(bx.clone()) };
        if b.len() != D {
            return Err(CoreError::invalid("boundaries", format!("{D} entries (one per axis), got {}", b.len())));
        }
        SimulationBox::new(*bx.lower(), *bx.lengths(), std::array::from_fn(|a| b[a]))
    }
}
