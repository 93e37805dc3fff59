//! `isomorph run`: one scene, one engine, trajectory and summary out.

use crate::registry::{Start, build_engine_for};
use isomorph_core::io::{write_extxyz_file, write_file_atomically};
use isomorph_core::observables::Thermo;
use isomorph_core::run::{
    CarryBits, Flow, FrameWriter, LoopConfig, LoopProgress, Observer, Output, Simulation, StateBits, StepInfo,
    ThermoBits, TrajectoryFile, TrajectoryFormat, run_loop_resumed,
};
use isomorph_core::scene::{Scene, SceneSource};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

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
    /// Set when the run stopped before its end (a signal, or `--stop-at`), with where its
    /// checkpoint is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<Interruption>,
}

/// Why and where a run stopped before its end.
#[derive(Clone, Debug, Serialize)]
pub struct Interruption {
    /// `SIGINT`, `SIGTERM` or `stop-at`.
    pub reason: String,
    /// The signal's number (0 for `stop-at`): the exit status is 128 + it.
    pub signal: i32,
    /// The step the state is at.
    pub step: u64,
    /// The checkpoint's folder.
    pub checkpoint: String,
    /// The command that continues the run.
    pub resume: String,
}

/// How a run may be stopped before its end. A stopped run finishes its current step, writes
/// a checkpoint (`DIR/checkpoint/`) and a summary marked `interrupted`, and leaves no other
/// file; `isomorph run --resume DIR` continues it to the bytes of an uninterrupted run.
#[derive(Clone, Debug, Default)]
pub struct RunControl {
    /// Set to a signal's number (by a signal handler) to stop after the current step.
    pub signal: Option<Arc<AtomicUsize>>,
    /// Stop once `state.step` reaches this.
    pub stop_at: Option<u64>,
}

impl RunControl {
    fn stop_reason(&self, step: u64) -> Option<(String, i32)> {
        if let Some(flag) = &self.signal {
            let signal = flag.load(Ordering::SeqCst);
            if signal != 0 {
                let name = match signal as i32 {
                    2 => "SIGINT".to_string(),
                    15 => "SIGTERM".to_string(),
                    s => format!("signal {s}"),
                };
                return Some((name, signal as i32));
            }
        }
        match self.stop_at {
            Some(at) if step >= at => Some(("stop-at".into(), 0)),
            _ => None,
        }
    }
}

/// The folder a run writes into before it moves its files into place.
const STAGING: &str = ".isomorph-partial";
/// The checkpoint's folder inside a run's folder, and its file.
const CHECKPOINT_DIR: &str = "checkpoint";
const CHECKPOINT_FILE: &str = "checkpoint.json";
const CHECKPOINT_FORMAT: &str = "isomorph checkpoint 1";

/// A stage's summary, bit for bit, in a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct StageRecord {
    name: String,
    engine: String,
    integrator: String,
    boundaries: Vec<String>,
    dt: u64,
    steps: u64,
    conserves_energy: bool,
    max_relative_energy_drift: u64,
    thermo: Vec<ThermoBits>,
    seconds: f64,
    warnings: Vec<String>,
}

impl StageRecord {
    fn of(s: &StageSummary) -> Self {
        Self {
            name: s.name.clone(),
            engine: s.engine.clone(),
            integrator: s.integrator.clone(),
            boundaries: s.boundaries.clone(),
            dt: s.dt.to_bits(),
            steps: s.steps,
            conserves_energy: s.conserves_energy,
            max_relative_energy_drift: s.max_relative_energy_drift.to_bits(),
            thermo: s.thermo.iter().map(ThermoBits::from).collect(),
            seconds: s.seconds,
            warnings: s.warnings.clone(),
        }
    }

    fn summary(&self) -> StageSummary {
        StageSummary {
            name: self.name.clone(),
            engine: self.engine.clone(),
            integrator: self.integrator.clone(),
            boundaries: self.boundaries.clone(),
            dt: f64::from_bits(self.dt),
            steps: self.steps,
            conserves_energy: self.conserves_energy,
            max_relative_energy_drift: f64::from_bits(self.max_relative_energy_drift),
            thermo: self.thermo.iter().map(Thermo::from).collect(),
            seconds: self.seconds,
            warnings: self.warnings.clone(),
        }
    }
}

/// Everything a stopped run needs to go on as if it had not stopped.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Checkpoint {
    format: String,
    dimension: usize,
    /// The scene's file text and overrides (rebuilt exactly as the run built it).
    source: SceneSource,
    /// The stage to run (in progress, or next).
    stage: usize,
    /// The state.
    state: StateBits,
    /// Within a stage: the simulation's carry and the loop's progress; at a stage's
    /// boundary (the next stage starts fresh, as in an uninterrupted run): none.
    within: Option<(CarryBits, LoopProgress)>,
    /// The finished stages.
    stages: Vec<StageRecord>,
    /// The trajectory files so far, by name (kept in the checkpoint's folder).
    trajectories: Vec<String>,
}

/// Keeps a copy of the state after every step that passed the blow-up checks, so that a run
/// that blows up can write the last good state.
struct LastGood<const D: usize> {
    state: Option<(ParticleState<D>, isomorph_core::geometry::SimulationBox<D>)>,
}

impl<const D: usize> Observer<D> for LastGood<D> {
    fn begin(&mut self, sims: &mut [Simulation<D>], _first: &[Thermo]) -> Result<()> {
        self.keep(sims);
        Ok(())
    }

    fn after_step(&mut self, sims: &mut [Simulation<D>], _info: &StepInfo<'_>) -> Result<Flow> {
        self.keep(sims);
        Ok(Flow::Continue)
    }
}

impl<const D: usize> LastGood<D> {
    fn keep(&mut self, sims: &[Simulation<D>]) {
        if let Some(sim) = sims.first() {
            match &mut self.state {
                Some((state, bx)) => {
                    state.clone_from(&sim.state);
                    bx.clone_from(&sim.bx);
                }
                None => self.state = Some((sim.state.clone(), sim.bx.clone())),
            }
        }
    }
}

/// Stops the loop after the step in which the run control says stop.
struct StopWhen<'a> {
    control: &'a RunControl,
}

impl<const D: usize> Observer<D> for StopWhen<'_> {
    fn after_step(&mut self, sims: &mut [Simulation<D>], _info: &StepInfo<'_>) -> Result<Flow> {
        let step = sims.first().map_or(0, |s| s.state.step);
        Ok(if self.control.stop_reason(step).is_some() { Flow::Stop } else { Flow::Continue })
    }
}

/// Removes the staging folder however the run ends.
struct Staging(PathBuf);

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Moves `names` from `from` into `to`, all or none: if one move fails, those already moved
/// are removed again.
fn move_all(from: &Path, to: &Path, names: &[String]) -> Result<()> {
    let mut moved = Vec::new();
    for name in names {
        let (a, b) = (from.join(name), to.join(name));
        if let Err(e) = std::fs::rename(&a, &b) {
            for m in &moved {
                let _ = std::fs::remove_file(to.join(m));
            }
            return Err(CoreError::io(b.display().to_string(), e));
        }
        moved.push(name.clone());
    }
    Ok(())
}

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> CoreError + '_ {
    move |e| CoreError::io(path.display().to_string(), e)
}

/// Runs `scene` (every stage in turn, on one state) and writes its outputs into `out_dir`;
/// `progress` is told the step count after each step.
pub fn run_scene(scene: &Scene, out_dir: &Path, progress: &mut dyn FnMut(u64)) -> Result<RunSummary> {
    run_scene_with(scene, out_dir, &RunControl::default(), progress)
}

/// [`run_scene`] that `control` may stop before its end (the summary then says
/// `interrupted`).
pub fn run_scene_with(
    scene: &Scene,
    out_dir: &Path,
    control: &RunControl,
    progress: &mut dyn FnMut(u64),
) -> Result<RunSummary> {
    crate::with_dimension!(scene.dimension, run_scene_d(scene, out_dir, control, None, progress))
}

/// The scene a stopped run in `dir` ran, and the step its checkpoint is at.
pub fn checkpoint_scene(dir: &Path) -> Result<(Scene, u64)> {
    let checkpoint = read_checkpoint(dir)?;
    Ok((checkpoint.source.scene()?, checkpoint.state.step))
}

/// Continues the stopped run in `dir` (written by a run that `control` stopped) into `dir`.
pub fn resume_run(dir: &Path, control: &RunControl, progress: &mut dyn FnMut(u64)) -> Result<RunSummary> {
    let checkpoint = read_checkpoint(dir)?;
    let scene = checkpoint.source.scene()?;
    if scene.dimension != checkpoint.dimension {
        return Err(CoreError::invalid(
            "checkpoint",
            format!("a scene of dimension {}, got {}", checkpoint.dimension, scene.dimension),
        ));
    }
    crate::with_dimension!(scene.dimension, run_scene_d(&scene, dir, control, Some(checkpoint), progress))
}

fn read_checkpoint(dir: &Path) -> Result<Checkpoint> {
    let path = dir.join(CHECKPOINT_DIR).join(CHECKPOINT_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        let hint = if dir.join("summary.json").exists() && !dir.join("summary.json.partial").exists() {
            " (a run that completed leaves no checkpoint: there is nothing to resume)"
        } else {
            ""
        };
        CoreError::io(format!("{}{hint}", path.display()), e)
    })?;
    let checkpoint: Checkpoint = serde_json::from_str(&text)
        .map_err(|e| CoreError::parse(path.display().to_string(), Some(e.line()), e.to_string()))?;
    if checkpoint.format != CHECKPOINT_FORMAT {
        return Err(CoreError::invalid(
            "checkpoint format",
            format!("{CHECKPOINT_FORMAT:?}, got {:?} (written by another version)", checkpoint.format),
        ));
    }
    Ok(checkpoint)
}

fn run_scene_d<const D: usize>(
    scene: &Scene,
    out_dir: &Path,
    control: &RunControl,
    resume: Option<Checkpoint>,
    progress: &mut dyn FnMut(u64),
) -> Result<RunSummary> {
    let stages = scene.resolved_stages()?;
    let (fresh_state, first_box) = stages
        .first()
        .ok_or_else(|| CoreError::invalid("stages", "at least one stage, got an empty list"))?
        .scene
        .initial_state::<D>()?;
    let start_stage = resume.as_ref().map_or(0, |c| c.stage);
    if start_stage >= stages.len() {
        return Err(CoreError::invalid(
            "checkpoint stage",
            format!("a stage of the scene's {}, got {start_stage}", stages.len()),
        ));
    }
    let mut state = match &resume {
        Some(c) => c.state.state::<D>()?,
        None => fresh_state,
    };
    // Every stage's engine is built before the first step, so that a mistake in a late
    // stage is reported at once rather than after the early ones have run.
    let mut plan = Vec::with_capacity(stages.len());
    for (k, stage) in stages.iter().enumerate().skip(start_stage) {
        let bx =
            Scene::box_with_boundaries(&first_box, stage.scene.boundaries.as_deref()).map_err(|e| stage.locate(e))?;
        let start = if k == 0 && resume.is_none() { Start::Fresh } else { Start::Continuing };
        let engine =
            build_engine_for::<D>(&stage.scene, stage.scene.engine, &bx, start).map_err(|e| stage.locate(e))?;
        plan.push((k, stage, bx, engine));
    }
    std::fs::create_dir_all(out_dir).map_err(io_error(out_dir))?;
    // Everything is written into a staging folder and moved into place at the end: a run's
    // files appear all together, or not at all.
    let staging_dir = out_dir.join(STAGING);
    let _ = std::fs::remove_dir_all(&staging_dir);
    std::fs::create_dir_all(&staging_dir).map_err(io_error(&staging_dir))?;
    let staging = Staging(staging_dir.clone());
    let checkpoint_dir = out_dir.join(CHECKPOINT_DIR);
    let mut outputs: Vec<Box<dyn Output<D>>> = Vec::new();
    let mut trajectory_names = Vec::new();
    for name in &scene.output.formats {
        let format = TrajectoryFormat::parse(name)?;
        let file = match &resume {
            Some(_) => {
                let earlier_path = checkpoint_dir.join(format.file_name());
                let earlier = std::fs::read(&earlier_path).map_err(io_error(&earlier_path))?;
                TrajectoryFile::create_continuing(&staging_dir, format, &earlier)?
            }
            None => TrajectoryFile::create(&staging_dir, format)?,
        };
        outputs.push(Box::new(file));
        trajectory_names.push(format.file_name().to_string());
    }
    let mut summaries: Vec<StageSummary> =
        resume.as_ref().map(|c| c.stages.iter().map(StageRecord::summary).collect()).unwrap_or_default();
    let mut within = resume.and_then(|c| c.within);
    let mut term_times = crate::study::TermTimes::default();
    let mut last_box = first_box.clone();
    let mut stopped: Option<Stopped> = None;
    let stage_count = stages.len();
    for (k, stage, bx, engine) in plan {
        // A boundary can change between stages: what was periodic is unwrapped as it is
        // (positions stay in the box), and a particle outside a new wall is an error.
        let resumed = within.take();
        let done = resumed.as_ref().map_or(0, |(_, p)| p.steps);
        if done == 0 {
            // Within a stage, positions are unwrapped between list builds: checked at its start.
            state.validate(&bx).map_err(|e| stage.locate(e))?;
        }
        let conserves_energy = engine.dynamics.conserves_energy();
        let config = LoopConfig {
            dt: stage.scene.dt,
            steps: stage.scene.steps.saturating_sub(done),
            thermo_every: Some(scene.output.thermo_every),
            max_relative_energy_drift: Some(scene.output.max_relative_energy_drift),
            check_time_step: true,
            sample_last: true,
        };
        let description = engine.description.clone();
        // Timed by term, the end-of-step upkeep included, so the summary's "other" share is
        // only what no term accounts for.
        let mut sims =
            [Simulation::new(crate::study::counted::timed(engine), stage.scene.integrator, state, bx.clone())];
        if let Some((carry, _)) = &resumed {
            carry.restore(&mut sims[0])?;
        }
        let record_first = k == 0 && done == 0 && summaries.is_empty();
        let mut frames = FrameWriter { outputs: &mut outputs, every: scene.output.every, record_first };
        let mut last_good = LastGood { state: None };
        let mut stop = StopWhen { control };
        let progress_list = resumed.as_ref().map(|(_, p)| std::slice::from_ref(p));
        let result = run_loop_resumed(
            &mut sims,
            &config,
            progress_list,
            &mut [&mut frames, &mut last_good, &mut stop],
            progress,
        );
        let report = match result {
            Ok(report) => report,
            Err(e) => return Err(stage.locate(with_last_good(e, &last_good, out_dir))),
        };
        let [sim] = sims;
        term_times.add(&sim.engine.dynamics.term_seconds());
        let steps_taken = done + report.steps;
        if steps_taken < stage.scene.steps {
            // Stopped within the stage.
            let (reason, signal) = control.stop_reason(sim.state.step).unwrap_or(("stop-at".into(), 0));
            let carry = CarryBits::of(&sim);
            let progress_record = LoopProgress {
                steps: steps_taken,
                thermo: report.thermo[0].iter().map(ThermoBits::from).collect(),
                max_relative_energy_drift: report.max_relative_energy_drift[0].to_bits(),
                warnings: report.warnings[0].clone(),
            };
            state = sim.state;
            stopped = Some((reason, signal, k, Some((carry, progress_record))));
            last_box = bx;
            break;
        }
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
        if k + 1 < stage_count
            && let Some((reason, signal)) = control.stop_reason(state.step)
        {
            stopped = Some((reason, signal, k + 1, None));
            break;
        }
    }
    if let Some((reason, signal, stage, within)) = stopped {
        return write_checkpoint(
            scene,
            out_dir,
            &staging,
            outputs,
            trajectory_names,
            summaries,
            term_times,
            state,
            stage,
            within,
            reason,
            signal,
        );
    }
    for out in outputs {
        out.finish()?;
    }
    let mut names = trajectory_names.clone();
    // The final state, as a restartable initial state for another scene.
    write_extxyz_file(staging_dir.join("final.xyz"), &state, &last_box)?;
    names.push("final.xyz".into());
    let mut files: Vec<String> = names.iter().map(|n| out_dir.join(n).display().to_string()).collect();
    let seconds: f64 = summaries.iter().map(|s| s.seconds).sum();
    term_times.finish(seconds);
    let last = summaries.last().ok_or_else(|| CoreError::invalid("stages", "at least one stage"))?;
    let summary_path = out_dir.join("summary.json");
    files.push(summary_path.display().to_string());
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
        interrupted: None,
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| CoreError::invalid("summary", e.to_string()))?;
    write_file_atomically(staging_dir.join("summary.json"), &text)?;
    names.push("summary.json".into());
    move_all(&staging_dir, out_dir, &names)?;
    // A resumed run that completed has no checkpoint left to resume from.
    let _ = std::fs::remove_dir_all(&checkpoint_dir);
    drop(staging);
    Ok(summary)
}

/// The error of a run that blew up, with the last good state written beside its outputs.
fn with_last_good<const D: usize>(error: CoreError, last_good: &LastGood<D>, out_dir: &Path) -> CoreError {
    let CoreError::Unstable { step, time, reason } = error else { return error };
    let Some((state, bx)) = &last_good.state else { return CoreError::Unstable { step, time, reason } };
    let path = out_dir.join("last_good.xyz");
    let reason = match write_extxyz_file(&path, state, bx) {
        Ok(()) => format!("{reason}; the last good state (step {}) is in {}", state.step, path.display()),
        Err(e) => format!("{reason}; the last good state (step {}) could not be written: {e}", state.step),
    };
    CoreError::Unstable { step, time, reason }
}

/// Why a run stopped early (reason, signal, the stage it stopped in, and the loop's carry and
/// progress when it stopped within that stage).
type Stopped = (String, i32, usize, Option<(CarryBits, LoopProgress)>);

#[allow(clippy::too_many_arguments)]
fn write_checkpoint<const D: usize>(
    scene: &Scene,
    out_dir: &Path,
    staging: &Staging,
    outputs: Vec<Box<dyn Output<D>>>,
    trajectory_names: Vec<String>,
    summaries: Vec<StageSummary>,
    mut term_times: crate::study::TermTimes,
    state: ParticleState<D>,
    stage: usize,
    within: Option<(CarryBits, LoopProgress)>,
    reason: String,
    signal: i32,
) -> Result<RunSummary> {
    let source = scene.source.clone().ok_or_else(|| {
        CoreError::invalid(
            "scene",
            "a scene read from a file, for a checkpoint to rebuild it from (--stop-at, signals)",
        )
    })?;
    for out in outputs {
        out.finish()?;
    }
    let staged_checkpoint = staging.0.join(CHECKPOINT_DIR);
    std::fs::create_dir_all(&staged_checkpoint).map_err(io_error(&staged_checkpoint))?;
    for name in &trajectory_names {
        let (a, b) = (staging.0.join(name), staged_checkpoint.join(name));
        std::fs::rename(&a, &b).map_err(io_error(&b))?;
    }
    let step = state.step;
    let mut partial_summaries = summaries.clone();
    if let Some((_, progress)) = &within
        && let Some(current) = scene.resolved_stages()?.get(stage)
    {
        partial_summaries.push(StageSummary {
            name: current.name.clone(),
            engine: String::new(),
            integrator: current.scene.integrator.name().into(),
            boundaries: Vec::new(),
            dt: current.scene.dt,
            steps: progress.steps,
            conserves_energy: true,
            max_relative_energy_drift: f64::from_bits(progress.max_relative_energy_drift),
            thermo: progress.thermo.iter().map(Thermo::from).collect(),
            seconds: 0.0,
            warnings: progress.warnings.clone(),
        });
    }
    let checkpoint = Checkpoint {
        format: CHECKPOINT_FORMAT.into(),
        dimension: D,
        source,
        stage,
        state: StateBits::of(&state),
        within,
        stages: summaries.iter().map(StageRecord::of).collect(),
        trajectories: trajectory_names.clone(),
    };
    let text = serde_json::to_string(&checkpoint).map_err(|e| CoreError::invalid("checkpoint", e.to_string()))?;
    write_file_atomically(staged_checkpoint.join(CHECKPOINT_FILE), &text)?;
    let checkpoint_dir = out_dir.join(CHECKPOINT_DIR);
    let summary_path = out_dir.join("summary.json");
    let seconds: f64 = partial_summaries.iter().map(|s| s.seconds).sum();
    term_times.finish(seconds);
    let summary = RunSummary {
        scene: scene.name.clone(),
        engine: partial_summaries.last().map(|s| s.engine.clone()).unwrap_or_default(),
        integrator: partial_summaries.last().map(|s| s.integrator.clone()).unwrap_or_default(),
        n_particles: state.len(),
        dimension: D,
        dt: partial_summaries.last().map_or(scene.dt, |s| s.dt),
        steps: step,
        thermo: partial_summaries.iter().flat_map(|s| s.thermo.iter().cloned()).collect(),
        max_relative_energy_drift: partial_summaries.iter().map(|s| s.max_relative_energy_drift).fold(0.0, f64::max),
        seconds,
        atom_steps_per_second: 0.0,
        stages: partial_summaries,
        time_seconds: term_times,
        files: vec![checkpoint_dir.display().to_string(), summary_path.display().to_string()],
        interrupted: Some(Interruption {
            reason,
            signal,
            step,
            checkpoint: checkpoint_dir.display().to_string(),
            resume: format!("isomorph run --resume {}", out_dir.display()),
        }),
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| CoreError::invalid("summary", e.to_string()))?;
    write_file_atomically(staging.0.join("summary.json"), &text)?;
    // The outputs of an earlier run in this folder are not this run's: remove them, so that
    // nothing here poses as a complete result.
    for name in ["trajectory.xyz", "trajectory.lammpstrj", "final.xyz"] {
        let _ = std::fs::remove_file(out_dir.join(name));
    }
    let _ = std::fs::remove_dir_all(&checkpoint_dir);
    std::fs::rename(&staged_checkpoint, &checkpoint_dir).map_err(io_error(&checkpoint_dir))?;
    move_all(&staging.0, out_dir, &["summary.json".to_string()])?;
    Ok(summary)
}
