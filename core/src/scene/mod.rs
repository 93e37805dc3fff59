//! Scenes: JSON files that say what to simulate.
//!
//! A scene fixes the dimension, the initial state (a lattice, or an extended-XYZ file), the
//! box and its boundaries, masses and velocities, the engine with its model, the integrator,
//! `dt`, the number of steps, neighbour-list settings and output. Unknown fields are errors,
//! so a typo never silently falls back to a default. The `model` is parsed into its type
//! ([`crate::model::Model`]) and validated when the scene loads, after `--set` overrides and
//! the stages' merge patches have been applied to the JSON.
//!
//! - [`overrides`]: `--set KEY=VALUE` and JSON merge patches;
//! - [`stages`]: scenes run as a list of stages on one state;
//! - [`initial`]: the initial state and box a scene describes.

pub mod initial;
pub mod limits;
pub mod overrides;
pub mod stages;
pub mod strict;

pub use limits::{MemoryEstimate, machine_memory_bytes};
pub use overrides::{OVERRIDE_ALIASES, apply_override, merge_patch};
pub use stages::{MAX_STAGES, Stage, StageSpec};
pub use strict::{humanize, parse_strict};

use crate::error::{CoreError, Result};
use crate::geometry::Boundary;
use crate::integrator::IntegratorKind;
use crate::lattice::LatticeKind;
use crate::model::Model;
use crate::neighbour::ListKind;
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};

/// Which engine runs a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngineKind {
    /// Molecular dynamics.
    Md,
    /// Smooth particle applied mechanics.
    Spam,
}

/// A lattice to start from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeSpec {
    /// `square` or `triangular`.
    pub kind: LatticeKind,
    /// Sites per axis; give this or `count`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cells: Option<Vec<usize>>,
    /// About this many particles in a near-square block; give this or `cells`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Sites per unit volume (default 1).
    #[serde(default = "one")]
    pub number_density: f64,
    /// Lower corner of the block (default: the box's lower corner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<Vec<f64>>,
    /// Displace every site by a seeded uniform random vector of at most this length per
    /// axis, as a fraction of the spacing (default 0: a perfect lattice, where forces vanish
    /// by symmetry). Periodic sites are wrapped back into the box.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub jitter: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// An explicit box; without one, a lattice scene's box is the lattice block itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower corner (default the origin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<Vec<f64>>,
    /// Edge lengths.
    pub lengths: Vec<f64>,
}

/// Neighbour-list settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighbourSpec {
    /// Verlet skin (default 0.3).
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// `half` (default: each pair once, half the pair work) or `full` (each pair under both
    /// particles, twice the work). Both run in parallel with the same bits on any threads.
    #[serde(default = "default_list")]
    pub list: ListKind,
    /// Optional cap on neighbours per particle; exceeding it is an error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capacity: Option<usize>,
}

impl Default for NeighbourSpec {
    fn default() -> Self {
        Self { skin: default_skin(), list: default_list(), capacity: None }
    }
}

/// What a run writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Steps between trajectory frames (0: first and last frame only).
    #[serde(default)]
    pub every: u64,
    /// Steps between thermodynamic samples (default 10).
    #[serde(default = "default_thermo")]
    pub thermo_every: u64,
    /// Trajectory formats: `extxyz`, `lammps-dump`.
    #[serde(default = "default_formats")]
    pub formats: Vec<String>,
    /// The run stops with an error when the total energy has drifted by more than this
    /// fraction of its scale (|E0| or the initial kinetic plus |potential|). Default 0.1.
    #[serde(default = "default_drift")]
    pub max_relative_energy_drift: f64,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            every: 0,
            thermo_every: default_thermo(),
            formats: default_formats(),
            max_relative_energy_drift: default_drift(),
        }
    }
}

fn one() -> f64 {
    1.0
}
fn default_skin() -> f64 {
    0.3
}
fn default_list() -> ListKind {
    ListKind::Half
}
fn default_thermo() -> u64 {
    10
}
fn default_formats() -> Vec<String> {
    vec!["extxyz".into()]
}
fn default_drift() -> f64 {
    0.1
}
fn default_integrator() -> IntegratorKind {
    IntegratorKind::VelocityVerlet
}

/// Where a scene's initial velocities come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VelocitySource {
    /// The `initial_state` file's velocities (zero where the file has none).
    FromFile,
    /// Seeded Gaussian velocities at `temperature` (replacing a file's).
    Thermal,
}

/// A scene.

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A short name for reports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// 1, 2 or 3.
    pub dimension: usize,
    /// Start from a lattice...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice: Option<LatticeSpec>,
    /// ...or from the first frame of an extended-XYZ file (relative to the scene file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<String>,
    /// The box (default: the lattice block, or the file's `Lattice`).
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    pub box_spec: Option<BoxSpec>,
    /// One boundary per axis: `periodic`, `open`, `reflecting` (default: periodic, or the
    /// file's `pbc`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundaries: Option<Vec<Boundary>>,
    /// Particle mass for lattice scenes and files without masses (default 1).
    #[serde(default = "one")]
    pub mass: f64,
    /// Several species: masses assigned in turn, particle `i` getting `species_masses[i % k]`
    /// (on a lattice, alternating sites). Replaces `mass` for lattice scenes and files
    /// without masses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub species_masses: Option<Vec<f64>>,
    /// Initial kinetic temperature (seeded Gaussian velocities, zero total momentum). With an
    /// `initial_state` file it needs `velocities: "thermal"`, which replaces the file's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<f64>,
    /// Where the initial velocities come from: `from-file` (an `initial_state`'s, the default
    /// there) or `thermal` (drawn at `temperature`, the default for a lattice). A scene with
    /// both an `initial_state` and a `temperature` must say which, so that a file's velocities
    /// are never replaced without the scene saying so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocities: Option<VelocitySource>,
    /// The memory a run may need, in GiB (default: this machine's memory, from /proc/meminfo).
    /// A scene whose estimated need exceeds it is refused before anything is allocated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub memory_limit_gib: Option<f64>,
    /// Seed for the velocities.
    #[serde(default)]
    pub seed: u64,
    /// `md` or `spam`.
    pub engine: EngineKind,
    /// The model, typed (each engine reads it as its own or as its twin's).
    #[serde(deserialize_with = "deserialize_model")]
    pub model: Model,
    /// `velocity-verlet` (default), `leapfrog` or `rk4`.
    #[serde(default = "default_integrator")]
    pub integrator: IntegratorKind,
    /// Time step.
    pub dt: f64,
    /// Number of steps. With `stages` it may be left out; it is then their sum.
    #[serde(default)]
    pub steps: u64,
    /// Stages run one after the other on one state (see [`StageSpec`]); none: one stage,
    /// the scene itself.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<StageSpec>,
    /// Neighbour-list settings.
    #[serde(default)]
    pub neighbour: NeighbourSpec,
    /// Output settings.
    #[serde(default)]
    pub output: OutputSpec,
    /// Where relative paths are resolved (the scene file's folder); not part of the file.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Each stage's model: the top-level model with the stage's merge patch applied, parsed
    /// and validated when the scene loads.
    #[serde(skip)]
    stage_models: Vec<Model>,
    /// Where the scene came from, when it was read from a file: the file's text and the
    /// `--set` overrides applied since, so that a checkpoint can rebuild it bit for bit.
    #[serde(skip)]
    pub source: Option<SceneSource>,
}

/// The text a scene was read from and the overrides applied to it, in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneSource {
    /// The file's text.
    pub text: String,
    /// The file's name, for messages.
    pub name: String,
    /// The folder relative paths in the scene are relative to.
    pub base_dir: PathBuf,
    /// Each `--set KEY=VALUE`, in order.
    pub overrides: Vec<String>,
}

impl SceneSource {
    /// The scene again, built exactly as it was: parsed from the text, then overridden.
    pub fn scene(&self) -> Result<Scene> {
        let mut scene = Scene::from_json(&self.text, &self.name)?;
        scene.base_dir.clone_from(&self.base_dir);
        let mut overridden = scene.with_overrides(&self.overrides)?;
        overridden.source = Some(self.clone());
        Ok(overridden)
    }
}

fn deserialize_model<'de, D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Model, D::Error> {
    let value = serde_json::Value::deserialize(deserializer)?;
    Model::from_value(&value).map_err(serde::de::Error::custom)
}

impl Scene {
    /// Parses scene JSON; `name` appears in errors.
    pub fn from_json(text: &str, name: &str) -> Result<Self> {
        Self::from_value(parse_strict(text, name)?, name)
    }

    /// Builds a scene from a JSON value (after overrides), validating it, its model, and each
    /// stage with its model (errors in a stage name `stages[K]`).
    pub fn from_value(value: serde_json::Value, name: &str) -> Result<Self> {
        if !value.is_object() {
            return Err(CoreError::parse(
                name,
                None,
                format!("a scene is a JSON object {{...}}, got {}", json_kind(&value)),
            ));
        }
        // Stages first, one by one, so that an error names the stage it is in.
        let mut specs = None;
        if let Some(stages) = value.get("stages") {
            let list = stages.as_array().ok_or_else(|| {
                CoreError::invalid("stages", format!("a list of stages [...], got {}", json_kind(stages)))
            })?;
            if list.is_empty() {
                return Err(CoreError::invalid(
                    "stages",
                    "at least one stage, got an empty list (leave `stages` out for a scene of one stage)",
                ));
            }
            if list.len() > MAX_STAGES {
                return Err(CoreError::invalid("stages", format!("at most {MAX_STAGES} stages, got {}", list.len())));
            }
            let mut parsed = Vec::with_capacity(list.len());
            for (k, stage) in list.iter().enumerate() {
                let spec: StageSpec = serde_json::from_value(stage.clone()).map_err(|e| {
                    CoreError::invalid(format!("stages[{k}]"), format!("a stage ({})", humanize(&e.to_string())))
                })?;
                parsed.push(spec);
            }
            specs = Some(parsed);
        }
        let mut stages_total = None;
        if let Some(list) = &specs {
            let mut total = 0u64;
            for (k, s) in list.iter().enumerate() {
                total = total.checked_add(s.steps).ok_or_else(|| {
                    CoreError::invalid(
                        format!("stages[{k}].steps"),
                        format!("stage steps that add up to at most {} in all", u64::MAX),
                    )
                })?;
            }
            stages_total = Some(total);
        }
        let given_steps = value.get("steps").and_then(serde_json::Value::as_u64);
        if value.get("steps").is_none() && stages_total.is_none() {
            return Err(CoreError::invalid("steps", "the number of steps (or a list of `stages`), found neither"));
        }
        let model_json = value.get("model").cloned().unwrap_or(serde_json::Value::Null);
        let mut scene: Scene = typed(value, "").map_err(|e| match e {
            CoreError::Parse { message, .. } => CoreError::parse(name, None, message),
            other => other,
        })?;
        if let Some(total) = stages_total {
            if let Some(given) = given_steps
                && given != total
            {
                return Err(CoreError::invalid(
                    "steps",
                    format!("the sum of the stages' steps ({total}) or no `steps` at all, got {given}"),
                ));
            }
            scene.steps = total;
        }
        scene.validate()?;
        if scene.stages.is_empty() {
            scene.model.validate(scene.dimension)?;
            limits::check_kernel(&scene.model, scene.dimension, "model.h")?;
        } else {
            scene.stage_models = stages::stage_models(&scene, &model_json)?;
        }
        scene.check_memory()?;
        Ok(scene)
    }

    /// Reads a scene file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(name.clone(), e))?;
        let mut scene = Self::from_json(&text, &name)?;
        scene.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        scene.source = Some(SceneSource { text, name, base_dir: scene.base_dir.clone(), overrides: Vec::new() });
        Ok(scene)
    }

    /// The scene as a JSON value, for overrides and reports.
    pub fn to_value(&self) -> serde_json::Value {
        let mut value = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if !self.stages.is_empty()
            && let Some(obj) = value.as_object_mut()
        {
            // The stages' sum, which an override of a stage's steps would contradict.
            obj.remove("steps");
        }
        value
    }

    /// A copy with `KEY=VALUE` overrides applied. Keys are dotted paths into the scene
    /// (`model.h`, `output.every`) or the aliases in [`OVERRIDE_ALIASES`]; values are JSON,
    /// or plain strings when they do not parse as JSON.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<Self> {
        let mut value = self.to_value();
        for item in overrides {
            let (key, raw) =
                item.split_once('=').ok_or_else(|| CoreError::invalid("--set", format!("KEY=VALUE, got {item:?}")))?;
            apply_override(&mut value, key.trim(), raw.trim())?;
        }
        let mut scene = Self::from_value(value, "--set").map_err(|e| name_override(e, overrides))?;
        scene.base_dir.clone_from(&self.base_dir);
        scene.source = self.source.as_ref().map(|source| {
            let mut source = source.clone();
            source.overrides.extend(overrides.iter().cloned());
            source
        });
        Ok(scene)
    }

    /// Checks the fields other than the model.
    fn validate(&self) -> Result<()> {
        if !(1..=3).contains(&self.dimension) {
            return Err(CoreError::invalid("dimension", format!("1, 2 or 3, got {}", self.dimension)));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(CoreError::invalid("dt", format!("a finite time step > 0, got {}", self.dt)));
        }
        check_mass("mass", self.mass)?;
        if let Some(list) = &self.species_masses {
            if list.is_empty() {
                return Err(CoreError::invalid("species_masses", "at least one mass, got an empty list"));
            }
            for (k, &m) in list.iter().enumerate() {
                check_mass(&format!("species_masses[{k}]"), m)?;
            }
        }
        if let Some(t) = self.temperature
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(CoreError::invalid("temperature", format!("a finite temperature >= 0, got {t}")));
        }
        match (self.velocities, self.lattice.is_some(), self.temperature.is_some()) {
            (Some(VelocitySource::FromFile), true, _) => {
                return Err(CoreError::invalid(
                    "velocities",
                    "`thermal` (or no `velocities`) for a lattice scene: `from-file` needs an `initial_state` file",
                ));
            }
            (Some(VelocitySource::FromFile), false, true) => {
                return Err(CoreError::invalid(
                    "temperature",
                    "no `temperature` with `velocities: from-file` (the file's velocities are kept); remove one of them",
                ));
            }
            (Some(VelocitySource::Thermal), _, false) => {
                return Err(CoreError::invalid("velocities", "a `temperature` to draw `thermal` velocities at"));
            }
            _ => {}
        }
        if let Some(limit) = self.memory_limit_gib
            && !(limit.is_finite() && limit > 0.0)
        {
            return Err(CoreError::invalid("memory_limit_gib", format!("a finite number of GiB > 0, got {limit}")));
        }
        match (&self.lattice, &self.initial_state) {
            (None, None) => {
                return Err(CoreError::invalid("lattice", "a `lattice` or an `initial_state` file, found neither"));
            }
            (Some(_), Some(_)) => {
                return Err(CoreError::invalid("lattice", "either a `lattice` or an `initial_state`, not both"));
            }
            _ => {}
        }
        if let Some(lat) = &self.lattice {
            match (&lat.cells, lat.count) {
                (Some(_), Some(_)) => {
                    return Err(CoreError::invalid("lattice.count", "either `cells` or `count`, not both"));
                }
                (None, None) => return Err(CoreError::invalid("lattice.count", "`cells` or `count`, found neither")),
                (Some(c), None) if c.len() != self.dimension => {
                    return Err(CoreError::invalid(
                        "lattice.cells",
                        format!("{} entries (one per axis), got {}", self.dimension, c.len()),
                    ));
                }
                (None, Some(0)) => return Err(CoreError::invalid("n", "at least one particle (lattice.count), got 0")),
                (Some(c), None) => {
                    if let Some(a) = c.iter().position(|&k| k == 0) {
                        return Err(CoreError::invalid(
                            format!("lattice.cells[{a}]"),
                            "at least 1 site per axis, got 0",
                        ));
                    }
                    if crate::lattice::checked_site_count(c).is_none() {
                        return Err(CoreError::invalid(
                            "lattice.cells",
                            format!("a lattice of at most {} sites, got {c:?} (their product overflows)", usize::MAX),
                        ));
                    }
                }
                _ => {}
            }
        }
        if let Some(b) = &self.boundaries
            && b.len() != self.dimension
        {
            return Err(CoreError::invalid(
                "boundaries",
                format!("{} entries (one per axis), got {}", self.dimension, b.len()),
            ));
        }
        if let Some(b) = &self.box_spec {
            if b.lengths.len() != self.dimension {
                return Err(CoreError::invalid(
                    "box.lengths",
                    format!("{} entries (one per axis), got {}", self.dimension, b.lengths.len()),
                ));
            }
            if let Some(l) = &b.lower
                && l.len() != self.dimension
            {
                return Err(CoreError::invalid(
                    "box.lower",
                    format!("{} entries (one per axis), got {}", self.dimension, l.len()),
                ));
            }
        }
        let skin = self.neighbour.skin;
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(CoreError::invalid("neighbour.skin", format!("a finite distance >= 0, got {skin}")));
        }
        for f in &self.output.formats {
            if !matches!(f.as_str(), "extxyz" | "lammps-dump") {
                return Err(CoreError::invalid("output.formats", format!("extxyz or lammps-dump, got {f:?}")));
            }
        }
        if self.output.thermo_every == 0 {
            return Err(CoreError::invalid("output.thermo_every", "at least 1, got 0"));
        }
        let drift = self.output.max_relative_energy_drift;
        if drift.is_nan() || drift <= 0.0 {
            return Err(CoreError::invalid("output.max_relative_energy_drift", format!("a fraction > 0, got {drift}")));
        }
        Ok(())
    }
}

/// An error about a field that a `--set` override wrote, with the override named.
fn name_override(error: CoreError, overrides: &[String]) -> CoreError {
    let CoreError::Invalid { field, expected } = error else { return error };
    // `stages[1].steps` and `stages.1.steps` name one field.
    let dotted = |path: &str| path.replace('[', ".").replace(']', "");
    let wrong = dotted(&field);
    let culprit = overrides.iter().rev().find(|item| {
        let key = item.split_once('=').map_or(item.as_str(), |(k, _)| k).trim();
        let path = dotted(overrides::override_path(key));
        wrong == path || wrong.starts_with(&format!("{path}.")) || path.starts_with(&format!("{wrong}."))
    });
    match culprit {
        Some(item) => CoreError::Invalid { field, expected: format!("{expected} (from `--set {item}`)") },
        None => CoreError::Invalid { field, expected },
    }
}

/// A particle mass: finite, and a normal double, so that `1/m` and `sqrt(T/m)` are finite.
fn check_mass(field: &str, m: f64) -> Result<()> {
    if m.is_finite() && m >= f64::MIN_POSITIVE {
        return Ok(());
    }
    let why = if m > 0.0 && m < f64::MIN_POSITIVE {
        " (below the smallest normal double 2.2e-308, where 1/m overflows)"
    } else {
        ""
    };
    Err(CoreError::invalid(field, format!("a finite mass > 0, got {m:?}{why}")))
}

/// `value` as a `T`, an error naming the field serde stopped at (under `prefix`), in words.
fn typed<T: serde::de::DeserializeOwned>(value: serde_json::Value, prefix: &str) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let inner = humanize(&e.inner().to_string());
        let path = e.path().to_string();
        let field = match (prefix.is_empty(), path == ".") {
            (true, true) => String::new(),
            (true, false) => path,
            (false, true) => prefix.to_string(),
            (false, false) => format!("{prefix}.{path}"),
        };
        // "invalid type: string \"abc\", expected a number" reads as "expected a number, got ...".
        let reworded = ["invalid type: ", "invalid value: "].iter().find_map(|start| {
            let rest = inner.strip_prefix(start)?;
            let (found, expected) = rest.rsplit_once(", expected ")?;
            Some(format!("{expected}, got {found}"))
        });
        match (field.is_empty(), reworded) {
            (false, Some(text)) => CoreError::invalid(field, text),
            (false, None) => CoreError::parse("scene", None, format!("`{field}`: {inner}")),
            (true, _) => CoreError::parse("scene", None, inner),
        }
    })
}

pub(crate) fn json_kind(value: &serde_json::Value) -> &'static str {
    match value {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}
