//! `isomorph run`: one scene, one engine, trajectory and summary out.

use crate::engines::build_engine;
use isomorph_core::integrator::Integrator;
use isomorph_core::io::{extxyz_frame, write_file_atomically};
use isomorph_core::observables::Thermo;
use isomorph_core::runner::{Output, RunConfig, TrajectoryFile, TrajectoryFormat, run};
use isomorph_core::scene::Scene;
use isomorph_core::{CoreError, Result};
use serde::Serialize;
use std::path::Path;

/// What `isomorph run` reports (and writes as `summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Scene name.
    pub scene: Option<String>,
    /// Engine description.
    pub engine: String,
    /// Integrator.
    pub integrator: String,
    /// Particles.
    pub n_particles: usize,
    /// Dimension.
    pub dimension: usize,
    /// Time step.
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// Thermodynamic samples.
    pub thermo: Vec<Thermo>,
    /// Largest relative drift of the total energy.
    pub max_relative_energy_drift: f64,
    /// Wall-clock seconds of stepping.
    pub seconds: f64,
    /// Atom-steps per second.
    pub atom_steps_per_second: f64,
    /// Files written.
    pub files: Vec<String>,
}

/// Runs `scene` and writes its outputs into `out_dir`; `progress` is told each step.
pub fn run_scene(scene: &Scene, out_dir: &Path, progress: &mut dyn FnMut(u64)) -> Result<RunSummary> {
    crate::with_dimension!(scene.dimension, run_scene_d(scene, out_dir, progress))
}

fn run_scene_d<const D: usize>(scene: &Scene, out_dir: &Path, progress: &mut dyn FnMut(u64)) -> Result<RunSummary> {
    let (mut state, bx) = scene.initial_state::<D>()?;
    let mut engine = build_engine::<D>(scene, scene.engine, &bx)?;
    let mut integrator = Integrator::<D>::new(scene.integrator);
    std::fs::create_dir_all(out_dir).map_err(|e| CoreError::io(out_dir.display().to_string(), e))?;
    let mut outputs: Vec<Box<dyn Output<D>>> = Vec::new();
    let mut files = Vec::new();
    for name in &scene.output.formats {
        let format = TrajectoryFormat::parse(name)?;
        outputs.push(Box::new(TrajectoryFile::create(out_dir, format, "X")?));
        files.push(out_dir.join(format.file_name()).display().to_string());
    }
    let config = RunConfig {
        dt: scene.dt,
        steps: scene.steps,
        frame_every: scene.output.every,
        thermo_every: scene.output.thermo_every,
        max_relative_energy_drift: scene.output.max_relative_energy_drift,
    };
    let report = run(engine.dynamics.as_mut(), &mut integrator, &mut state, &bx, &config, outputs, progress)?;
    // The final state, as a restartable initial state for another scene.
    let final_path = out_dir.join("final.xyz");
    write_file_atomically(&final_path, &extxyz_frame(&state, &bx, "X"))?;
    files.push(final_path.display().to_string());
    let summary = RunSummary {
        scene: scene.name.clone(),
        engine: engine.description.clone(),
        integrator: scene.integrator.name().into(),
        n_particles: state.len(),
        dimension: D,
        dt: scene.dt,
        steps: scene.steps,
        thermo: report.thermo,
        max_relative_energy_drift: report.max_relative_energy_drift,
        seconds: report.seconds,
        atom_steps_per_second: if report.seconds > 0.0 {
            state.len() as f64 * scene.steps as f64 / report.seconds
        } else {
            0.0
        },
        files,
    };
    let summary_path = out_dir.join("summary.json");
    let mut summary_with_self = summary.clone();
    summary_with_self.files.push(summary_path.display().to_string());
    let text = serde_json::to_string_pretty(&summary_with_self)
        .map_err(|e| CoreError::invalid("summary", e.to_string()))?;
    write_file_atomically(&summary_path, &text)?;
    Ok(summary_with_self)
}
