//! `isomorph run`: one scene, one engine, trajectory and summary out.

use crate::registry::{Start, build_engine_for};
use isomorph_core::io::{extxyz_frame, write_file_atomically};
use isomorph_core::observables::Thermo;
use isomorph_core::run::{FrameWriter, LoopConfig, Output, Simulation, TrajectoryFile, TrajectoryFormat, run_loop};
use isomorph_core::scene::Scene;
use isomorph_core::{CoreError, Result};
use serde::Serialize;
use std::path::Path;

/// One stage of a run, as reported.
#[derive(Clone, Debug, Serialize)]
pub struct StageSummary {
    /// The stage's name.
    pub name: String,
    /// Engine description.
    pub engine: String,
    /// Integrator.
    pub integrator: String,
    /// Boundaries, one per axis.
    pub boundaries: Vec<String>,
    /// Time step.
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// Whether the stage's dynamics conserve energy (its drift is checked only then).
    pub conserves_energy: bool,
    /// Largest relative drift of the total energy in this stage (0 when not conserved).
    pub max_relative_energy_drift: f64,
    /// Thermodynamic samples, the first at the stage's start.
    pub thermo: Vec<Thermo>,
    /// Wall-clock seconds of stepping.
    pub seconds: f64,
    /// Warnings (a time step that came to exceed a stability limit).
    pub warnings: Vec<String>,
}

/// What `isomorph run` reports (and writes as `summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Scene name.
    pub scene: Option<String>,
    /// Engine description (of the last stage).
    pub engine: String,
    /// Integrator (of the last stage).
    pub integrator: String,
    /// Particles.
    pub n_particles: usize,
    /// Dimension.
    pub dimension: usize,
    /// Time step (of the last stage).
    pub dt: f64,
    /// Steps taken, over all stages.
    pub steps: u64,
    /// Thermodynamic samples of every stage, in order.
    pub thermo: Vec<Thermo>,
    /// Largest relative drift of the total energy over the stages that conserve it.
    pub max_relative_energy_drift: f64,
    /// Wall-clock seconds of stepping.
    pub seconds: f64,
    /// Atom-steps per second.
    pub atom_steps_per_second: f64,
    /// The stages (one for a scene without `stages`).
    pub stages: Vec<StageSummary>,
    /// Wall-clock seconds of each active term of the engines' rates, with its share of the
    /// stepping time (a timing: not part of the results).
    pub time_seconds: crate::study::TermTimes,
    /// Files written.
    pub files: Vec<String>,
}

/// Runs `scene` (every stage in turn, on one state) and writes its outputs into `out_dir`;
/// `progress` is told the step count after each step.
pub fn run_scene(scene: &Scene, out_dir: &Path, progress: &mut dyn FnMut(u64)) -> Result<RunSummary> {
    crate::with_dimension!(scene.dimension, run_scene_d(scene, out_dir, progress))
}

fn run_scene_d<const D: usize>(scene: &Scene, out_dir: &Path, progress: &mut dyn FnMut(u64)) -> Result<RunSummary> {
    let stages = scene.resolved_stages()?;
    let (mut state, first_box) = stages
        .first()
        .ok_or_else(|| CoreError::invalid("stages", "at least one stage, got an empty list"))?
        .scene
        .initial_state::<D>()?;
    // Every stage's engine is built before the first step, so that a mistake in a late
    // stage is reported at once rather than after the early ones have run.
    let mut plan = Vec::with_capacity(stages.len());
    for (k, stage) in stages.iter().enumerate() {
        let bx =
            Scene::box_with_boundaries(&first_box, stage.scene.boundaries.as_deref()).map_err(|e| stage.locate(e))?;
        let start = if k == 0 { Start::Fresh } else { Start::Continuing };
        let engine =
            build_engine_for::<D>(&stage.scene, stage.scene.engine, &bx, start).map_err(|e| stage.locate(e))?;
        plan.push((stage, bx, engine));
    }
    std::fs::create_dir_all(out_dir).map_err(|e| CoreError::io(out_dir.display().to_string(), e))?;
    let mut outputs: Vec<Box<dyn Output<D>>> = Vec::new();
    let mut files = Vec::new();
    for name in &scene.output.formats {
        let format = TrajectoryFormat::parse(name)?;
        outputs.push(Box::new(TrajectoryFile::create(out_dir, format)?));
        files.push(out_dir.join(format.file_name()).display().to_string());
    }
    let mut summaries = Vec::with_capacity(plan.len());
    let mut term_times = crate::study::TermTimes::default();
    let mut last_box = first_box.clone();
    for (k, (stage, bx, engine)) in plan.into_iter().enumerate() {
        // A boundary can change between stages: what was periodic is unwrapped as it is
        // (positions stay in the box), and a particle outside a new wall is an error.
        state.validate(&bx).map_err(|e| stage.locate(e))?;
        let conserves_energy = engine.dynamics.conserves_energy();
        let config = LoopConfig {
            dt: stage.scene.dt,
            steps: stage.scene.steps,
            thermo_every: Some(scene.output.thermo_every),
            max_relative_energy_drift: Some(scene.output.max_relative_energy_drift),
            check_time_step: true,
            sample_last: true,
        };
        let description = engine.description.clone();
        let mut sims = [Simulation::new(engine, stage.scene.integrator, state, bx.clone())];
        let mut frames = FrameWriter { outputs: &mut outputs, every: scene.output.every, record_first: k == 0 };
        let report = run_loop(&mut sims, &config, &mut [&mut frames], progress).map_err(|e| stage.locate(e))?;
        let [sim] = sims;
        term_times.add(&sim.engine.dynamics.term_seconds());
        let mut warnings = crate::study::ineffective_terms(&stage.scene.model);
        warnings.extend(report.warnings.into_iter().next().unwrap_or_default());
        state = sim.state;
        summaries.push(StageSummary {
            name: stage.name.clone(),
            engine: description,
            integrator: stage.scene.integrator.name().into(),
            boundaries: bx
                .boundaries()
                .iter()
                .map(|b| serde_json::to_value(b).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default())
                .collect(),
            dt: stage.scene.dt,
            steps: stage.scene.steps,
            conserves_energy,
            max_relative_energy_drift: report.max_relative_energy_drift[0],
            thermo: report.thermo.into_iter().next().unwrap_or_default(),
            seconds: report.seconds,
            warnings,
        });
        last_box = bx;
    }
    for out in outputs {
        out.finish()?;
    }
    // The final state, as a restartable initial state for another scene.
    let final_path = out_dir.join("final.xyz");
    write_file_atomically(&final_path, &extxyz_frame(&state, &last_box))?;
    files.push(final_path.display().to_string());
    let seconds: f64 = summaries.iter().map(|s| s.seconds).sum();
    term_times.finish(seconds);
    let last = summaries.last().ok_or_else(|| CoreError::invalid("stages", "at least one stage"))?;
    let summary = RunSummary {
        scene: scene.name.clone(),
        engine: last.engine.clone(),
        integrator: last.integrator.clone(),
        n_particles: state.len(),
        dimension: D,
        dt: last.dt,
        steps: scene.steps,
        thermo: summaries.iter().flat_map(|s| s.thermo.iter().cloned()).collect(),
        max_relative_energy_drift: summaries.iter().map(|s| s.max_relative_energy_drift).fold(0.0, f64::max),
        seconds,
        atom_steps_per_second: if seconds > 0.0 { state.len() as f64 * scene.steps as f64 / seconds } else { 0.0 },
        stages: summaries,
        time_seconds: term_times,
        files,
    };
    let summary_path = out_dir.join("summary.json");
    let mut summary_with_self = summary.clone();
    summary_with_self.files.push(summary_path.display().to_string());
    let text =
        serde_json::to_string_pretty(&summary_with_self).map_err(|e| CoreError::invalid("summary", e.to_string()))?;
    write_file_atomically(&summary_path, &text)?;
    Ok(summary_with_self)
}
