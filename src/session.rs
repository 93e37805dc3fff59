//! A simulation stepped a chunk at a time by a caller that looks at it between chunks (the
//! Python package's `Simulation`), and the small pieces of command-line logic the package
//! shares with `src/main.rs` (which scene a name means, which scene `compare` runs).
//!
//! A [`Session`] is built through the registry ([`build_engine`]) from a one-stage scene and
//! stepped by the core's one run loop ([`run_loop`]), so it moves exactly as `isomorph run`
//! does on the same scene: the same first evaluation and time-step refusal, thermodynamic
//! samples on the same steps (`output.thermo_every`), the same energy-drift limit measured
//! from the same start, the same warnings. The only difference is that every `step(n)` also
//! samples its last step, so the state's per-particle fields and the latest sample are fresh
//! when the caller looks; sampling evaluates observables only and never changes the
//! trajectory (`tests/session.rs` checks the bits against `run_scene`).
//!
//! [`AnySession`] erases the dimension, for callers that learn it from the scene at run time.

use crate::registry::build_engine;
use crate::scenes;
use isomorph_core::fields::FieldGrid;
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::TimeStepLimit;
use isomorph_core::io::extxyz_frame;
use isomorph_core::model::Model;
use isomorph_core::observables::Thermo;
use isomorph_core::run::{Flow, LoopConfig, Observer, Simulation, StepInfo, relative_energy_drift, run_loop};
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result, Vector};
use std::path::Path;

/// One simulation of a one-stage scene, stepped on demand.
#[derive(Debug)]
pub struct Session<const D: usize> {
    sim: Simulation<D>,
    dt: f64,
    thermo_every: u64,
    drift_limit: f64,
    initial: Thermo,
    history: Vec<Thermo>,
    max_relative_energy_drift: f64,
    warnings: Vec<String>,
}

/// Watches the samples of one `step(n)`: records them, measures the drift from the session's
/// start (not the chunk's) and warns once when `dt` comes to exceed a stability limit, in the
/// run loop's words.
struct Watch<'a> {
    initial: Thermo,
    dt: f64,
    drift_limit: f64,
    history: &'a mut Vec<Thermo>,
    max_drift: &'a mut f64,
    warnings: &'a mut Vec<String>,
}

impl<const D: usize> Observer<D> for Watch<'_> {
    fn after_step(&mut self, sims: &mut [Simulation<D>], info: &StepInfo<'_>) -> Result<Flow> {
        let (Some(samples), Some(sim)) = (info.samples, sims.first()) else { return Ok(Flow::Continue) };
        let Some(thermo) = samples.first().copied() else { return Ok(Flow::Continue) };
        self.history.push(thermo);
        if sim.engine.dynamics.conserves_energy() {
            let drift = relative_energy_drift(&self.initial, thermo.total);
            *self.max_drift = self.max_drift.max(drift);
            if drift > self.drift_limit {
                return Err(CoreError::Unstable {
                    step: sim.state.step,
                    time: sim.state.time,
                    reason: format!(
                        "the total energy moved from {} to {} ({:.3e} of its scale, limit {}); reduce dt (now {}) or raise output.max_relative_energy_drift",
                        self.initial.total, thermo.total, drift, self.drift_limit, self.dt
                    ),
                });
            }
        }
        if self.warnings.is_empty() {
            let limits = sim.engine.dynamics.time_step_limits(&sim.state);
            if let Some(limit) = TimeStepLimit::tightest(&limits)
                && self.dt > limit.value
            {
                self.warnings.push(format!(
                    "at step {} (t = {:.6}) dt = {} exceeds the {} stability limit {} = {:.6} of the current state; the run may go unstable (reduce dt)",
                    sim.state.step, sim.state.time, self.dt, limit.name, limit.formula, limit.value
                ));
            }
        }
        Ok(Flow::Continue)
    }
}

impl<const D: usize> Session<D> {
    /// The scene's initial state with engine `kind` (the scene's own when `None`), evaluated
    /// once, with `dt` checked against the engine's stability limits as a run's start is.
    pub fn new(scene: &Scene, kind: Option<EngineKind>) -> Result<Self> {
        scene.require_single_stage("Simulation")?;
        let (state, bx) = scene.initial_state::<D>()?;
        let engine = build_engine::<D>(scene, kind.unwrap_or(scene.engine), &bx)?;
        let mut sim = Simulation::new(engine, scene.integrator, state, bx);
        let start = LoopConfig { thermo_every: None, sample_last: false, ..LoopConfig::new(scene.dt, 0) };
        let report = run_loop(std::slice::from_mut(&mut sim), &start, &mut [], &mut |_| {})?;
        let initial = report.thermo.first().and_then(|t| t.first()).copied().ok_or_else(|| {
            CoreError::invalid("Simulation", "a first evaluation of the initial state (the run loop gave none)")
        })?;
        Ok(Self {
            sim,
            dt: scene.dt,
            thermo_every: scene.output.thermo_every,
            drift_limit: scene.output.max_relative_energy_drift,
            initial,
            history: vec![initial],
            max_relative_energy_drift: 0.0,
            warnings: Vec::new(),
        })
    }

    /// Takes `steps` steps of the run loop, sampling every `output.thermo_every` steps (on the
    /// step count since the start) and the last one. A run that becomes unstable is an error
    /// (its state is left where it was found out); the samples before it are kept.
    pub fn step(&mut self, steps: u64) -> Result<Thermo> {
        if steps > 0 {
            let config = LoopConfig {
                dt: self.dt,
                steps,
                thermo_every: Some(self.thermo_every),
                max_relative_energy_drift: None,
                check_time_step: false,
                sample_last: true,
            };
            let mut watch = Watch {
                initial: self.initial,
                dt: self.dt,
                drift_limit: self.drift_limit,
                history: &mut self.history,
                max_drift: &mut self.max_relative_energy_drift,
                warnings: &mut self.warnings,
            };
            run_loop(std::slice::from_mut(&mut self.sim), &config, &mut [&mut watch], &mut |_| {})?;
        }
        Ok(self.latest())
    }

    /// The latest sample (the initial one before any step).
    pub fn latest(&self) -> Thermo {
        self.history.last().copied().unwrap_or(self.initial)
    }

    /// A fresh evaluation of the current state (also refreshes its per-particle fields).
    pub fn measure(&mut self) -> Result<Thermo> {
        Ok(self.sim.measure()?.0)
    }

    /// The sample at the start.
    pub fn initial(&self) -> Thermo {
        self.initial
    }

    /// Every sample so far, the first at the start.
    pub fn history(&self) -> &[Thermo] {
        &self.history
    }

    /// The largest relative drift of the total energy from the start over the samples
    /// (0 for dynamics that do not conserve energy).
    pub fn max_relative_energy_drift(&self) -> f64 {
        self.max_relative_energy_drift
    }

    /// Warnings so far.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Sets the time step (the integrator starts afresh: leapfrog's staggered velocities
    /// depend on it).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::invalid("dt", format!("a finite time step > 0, got {dt}")));
        }
        self.dt = dt;
        self.sim.reset();
        Ok(())
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation<D> {
        &self.sim
    }

    /// The state.
    pub fn state(&self) -> &ParticleState<D> {
        &self.sim.state
    }

    /// The box.
    pub fn simulation_box(&self) -> &SimulationBox<D> {
        &self.sim.bx
    }

    /// Replaces the state's positions (`N*D` numbers, particle after particle), wrapped into
    /// the periodic box, checks the result as a scene's initial state is checked, and restarts
    /// the integrator.
    pub fn set_positions(&mut self, flat: &[f64]) -> Result<()> {
        let mut positions = self.sim.state.positions.clone();
        unflatten_into(&mut positions, flat, "positions")?;
        for x in &mut positions {
            self.sim.bx.wrap(x);
        }
        let mut state = self.sim.state.clone();
        state.positions = positions;
        self.replace_state(state)
    }

    /// Replaces the velocities (`N*D` numbers), as [`Session::set_positions`] does positions.
    pub fn set_velocities(&mut self, flat: &[f64]) -> Result<()> {
        let mut state = self.sim.state.clone();
        unflatten_into(&mut state.velocities, flat, "velocities")?;
        self.replace_state(state)
    }

    /// Replaces the specific energies (`N` numbers; an engine that does not evolve them
    /// recomputes them at its next evaluation).
    pub fn set_specific_energy(&mut self, values: &[f64]) -> Result<()> {
        let n = self.sim.state.len();
        if values.len() != n {
            return Err(CoreError::invalid("specific_energy", format!("{n} values, got {}", values.len())));
        }
        if let Some((i, e)) = values.iter().enumerate().find(|(_, e)| !e.is_finite()) {
            return Err(CoreError::invalid(
                format!("specific_energy of particle {i}"),
                format!("a finite value, got {e}"),
            ));
        }
        self.sim.state.specific_energy = values.to_vec();
        self.sim.reset();
        Ok(())
    }

    /// Checks `state` as a scene's initial state is checked, with its positions wrapped into
    /// the periodic box: between neighbour-list rebuilds the engine holds them unwrapped (up
    /// to a skin outside), which is no error; the state keeps them as they are, so assigning
    /// velocities changes no position bit.
    fn replace_state(&mut self, state: ParticleState<D>) -> Result<()> {
        let mut wrapped = state.clone();
        for x in &mut wrapped.positions {
            self.sim.bx.wrap(x);
        }
        wrapped.validate(&self.sim.bx)?;
        self.sim.state = state;
        self.sim.reset();
        Ok(())
    }

    /// The state as one extended-XYZ frame (what `isomorph run` writes as `final.xyz`).
    pub fn extxyz(&self) -> String {
        extxyz_frame(&self.sim.state, &self.sim.bx)
    }

    /// Positions wrapped into the periodic box, as the extended-XYZ frame has them.
    pub fn wrapped_positions(&self) -> Vec<Vector<D>> {
        self.sim
            .state
            .positions
            .iter()
            .map(|x| {
                let mut x = *x;
                self.sim.bx.wrap(&mut x);
                x
            })
            .collect()
    }

    /// The smooth-particle fields of the current state (Lucy kernel of smoothing length `h`),
    /// on `grid` nodes per axis (default: one per unit length).
    pub fn fields(&self, h: f64, grid: Option<&[usize]>) -> Result<FieldGrid<D>> {
        crate::fields::state_fields(&self.sim.state, &self.sim.bx, h, grid)
    }
}

fn unflatten_into<const D: usize>(target: &mut [Vector<D>], flat: &[f64], what: &str) -> Result<()> {
    let n = target.len();
    if flat.len() != n * D {
        return Err(CoreError::invalid(
            what,
            format!("{n} x {D} numbers (one row per particle), got {} numbers", flat.len()),
        ));
    }
    for (x, row) in target.iter_mut().zip(flat.chunks_exact(D)) {
        *x = Vector::<D>::from_fn(|a, _| row[a]);
    }
    Ok(())
}

/// A session of any dimension.
#[derive(Debug)]
pub enum AnySession {
    /// One dimension.
    One(Session<1>),
    /// Two dimensions.
    Two(Session<2>),
    /// Three dimensions.
    Three(Session<3>),
}

/// Calls `$body` with `$s` bound to the session of whatever dimension `$any` holds.
#[macro_export]
macro_rules! with_session {
    ($any:expr, $s:ident => $body:expr) => {
        match $any {
            $crate::session::AnySession::One($s) => $body,
            $crate::session::AnySession::Two($s) => $body,
            $crate::session::AnySession::Three($s) => $body,
        }
    };
}

/// Field values on a mesh, of any dimension.
#[derive(Clone, Debug, PartialEq)]
pub struct Fields {
    /// Nodes per axis.
    pub counts: Vec<usize>,
    /// The mesh's lower corner.
    pub lower: Vec<f64>,
    /// Node spacing per axis (nodes sit at cell centres).
    pub spacing: Vec<f64>,
    /// Field names, in the order of `values`.
    pub names: Vec<String>,
    /// `values[f][node]`, nodes in row-major order with axis 0 fastest.
    pub values: Vec<Vec<f64>>,
}

impl<const D: usize> From<FieldGrid<D>> for Fields {
    fn from(grid: FieldGrid<D>) -> Self {
        Self {
            counts: grid.counts.to_vec(),
            lower: grid.lower.iter().copied().collect(),
            spacing: grid.spacing.iter().copied().collect(),
            names: grid.names,
            values: grid.values,
        }
    }
}

/// A box of any dimension, as plain lists.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxInfo {
    /// Lower corner.
    pub lower: Vec<f64>,
    /// Edge lengths.
    pub lengths: Vec<f64>,
    /// Boundary kind per axis, in the scene's words.
    pub boundaries: Vec<String>,
}

/// The scene word of a boundary kind.
pub fn boundary_word(b: Boundary) -> String {
    serde_json::to_value(b).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
}

impl<const D: usize> From<&SimulationBox<D>> for BoxInfo {
    fn from(bx: &SimulationBox<D>) -> Self {
        Self {
            lower: bx.lower().iter().copied().collect(),
            lengths: bx.lengths().iter().copied().collect(),
            boundaries: bx.boundaries().iter().map(|&b| boundary_word(b)).collect(),
        }
    }
}

/// Flattens a list of vectors into `N*D` numbers, particle after particle.
pub fn flatten<const D: usize>(vectors: &[Vector<D>]) -> Vec<f64> {
    vectors.iter().flat_map(|x| x.iter().copied()).collect()
}

impl AnySession {
    /// [`Session::new`] in the scene's dimension.
    pub fn new(scene: &Scene, kind: Option<EngineKind>) -> Result<Self> {
        Ok(match scene.dimension {
            1 => Self::One(Session::new(scene, kind)?),
            2 => Self::Two(Session::new(scene, kind)?),
            3 => Self::Three(Session::new(scene, kind)?),
            d => return Err(CoreError::invalid("dimension", format!("1, 2 or 3, got {d}"))),
        })
    }

    /// The dimension.
    pub fn dimension(&self) -> usize {
        match self {
            Self::One(_) => 1,
            Self::Two(_) => 2,
            Self::Three(_) => 3,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        with_session!(self, s => s.state().len())
    }

    /// Whether there are no particles (never, for a valid scene).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Positions, `N*D` numbers, as the engine holds them (unwrapped between list builds).
    pub fn positions(&self) -> Vec<f64> {
        with_session!(self, s => flatten(&s.state().positions))
    }

    /// Positions wrapped into the periodic box, `N*D` numbers.
    pub fn wrapped_positions(&self) -> Vec<f64> {
        with_session!(self, s => flatten(&s.wrapped_positions()))
    }

    /// Velocities, `N*D` numbers.
    pub fn velocities(&self) -> Vec<f64> {
        with_session!(self, s => flatten(&s.state().velocities))
    }

    /// The accelerations of the current state, `N*D` numbers, when the integrator knows them.
    pub fn accelerations(&self) -> Option<Vec<f64>> {
        with_session!(self, s => s.simulation().accelerations().map(flatten))
    }

    /// Masses.
    pub fn masses(&self) -> Vec<f64> {
        with_session!(self, s => s.state().masses.clone())
    }

    /// Per-particle density, as the engine last computed it.
    pub fn density(&self) -> Vec<f64> {
        with_session!(self, s => s.state().density.clone())
    }

    /// Per-particle specific energy, as the engine last computed or integrated it.
    pub fn specific_energy(&self) -> Vec<f64> {
        with_session!(self, s => s.state().specific_energy.clone())
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        with_session!(self, s => s.state().time)
    }

    /// Steps taken since the start.
    pub fn step_count(&self) -> u64 {
        with_session!(self, s => s.state().step)
    }

    /// The box.
    pub fn box_info(&self) -> BoxInfo {
        with_session!(self, s => BoxInfo::from(s.simulation_box()))
    }

    /// What the engine is.
    pub fn description(&self) -> String {
        with_session!(self, s => s.simulation().engine.description.clone())
    }

    /// Which engine.
    pub fn engine(&self) -> EngineKind {
        with_session!(self, s => s.simulation().engine.kind)
    }

    /// The integrator's scene name.
    pub fn integrator(&self) -> &'static str {
        with_session!(self, s => s.simulation().integrator.kind().name())
    }

    /// Whether the engine's total energy is a constant of the motion.
    pub fn conserves_energy(&self) -> bool {
        with_session!(self, s => s.simulation().engine.dynamics.conserves_energy())
    }

    /// The engine's explicit time-step limits at the current state: `(name, formula, value)`.
    pub fn time_step_limits(&self) -> Vec<(String, String, f64)> {
        with_session!(self, s => s
            .simulation()
            .engine
            .dynamics
            .time_step_limits(s.state())
            .into_iter()
            .map(|l| (l.name.to_string(), l.formula.to_string(), l.value))
            .collect())
    }

    /// [`Session::step`].
    pub fn step(&mut self, steps: u64) -> Result<Thermo> {
        with_session!(self, s => s.step(steps))
    }

    /// [`Session::measure`].
    pub fn measure(&mut self) -> Result<Thermo> {
        with_session!(self, s => s.measure())
    }

    /// [`Session::latest`].
    pub fn latest(&self) -> Thermo {
        with_session!(self, s => s.latest())
    }

    /// [`Session::initial`].
    pub fn initial(&self) -> Thermo {
        with_session!(self, s => s.initial())
    }

    /// [`Session::history`].
    pub fn history(&self) -> &[Thermo] {
        with_session!(self, s => s.history())
    }

    /// [`Session::max_relative_energy_drift`].
    pub fn max_relative_energy_drift(&self) -> f64 {
        with_session!(self, s => s.max_relative_energy_drift())
    }

    /// [`Session::warnings`].
    pub fn warnings(&self) -> &[String] {
        with_session!(self, s => s.warnings())
    }

    /// [`Session::dt`].
    pub fn dt(&self) -> f64 {
        with_session!(self, s => s.dt())
    }

    /// [`Session::set_dt`].
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        with_session!(self, s => s.set_dt(dt))
    }

    /// [`Session::set_positions`].
    pub fn set_positions(&mut self, flat: &[f64]) -> Result<()> {
        with_session!(self, s => s.set_positions(flat))
    }

    /// [`Session::set_velocities`].
    pub fn set_velocities(&mut self, flat: &[f64]) -> Result<()> {
        with_session!(self, s => s.set_velocities(flat))
    }

    /// [`Session::set_specific_energy`].
    pub fn set_specific_energy(&mut self, values: &[f64]) -> Result<()> {
        with_session!(self, s => s.set_specific_energy(values))
    }

    /// [`Session::extxyz`].
    pub fn extxyz(&self) -> String {
        with_session!(self, s => s.extxyz())
    }

    /// [`Session::fields`].
    pub fn fields(&self, h: f64, grid: Option<&[usize]>) -> Result<Fields> {
        with_session!(self, s => s.fields(h, grid).map(Fields::from))
    }
}

/// The scene a command-line argument names: a file if one exists at `arg`, else a built-in
/// scene (what `isomorph lyapunov` and `isomorph export-lammps` accept).
pub fn scene_by_name_or_file(arg: &str) -> Result<Scene> {
    let path = Path::new(arg);
    if path.exists() { Scene::read(path) } else { scenes::builtin(arg) }
}

/// The scene `isomorph compare` runs, and whether it measures the Lyapunov exponent: `twin`
/// (`lucy` or `eam`; `eam` when only `eos` is given), its built-in scene unless `scene` is
/// given, `eos` (a name of [`scenes::eos_json`]) put in place of the model's equation of
/// state, then `overrides` (`KEY=VALUE`, as `--set`).
pub fn compare_scene(
    twin: Option<&str>,
    eos: Option<&str>,
    scene: Option<Scene>,
    overrides: &[String],
    lyapunov: bool,
) -> Result<(Scene, bool)> {
    let twin = match (twin, eos) {
        (Some(t), _) => t,
        (None, Some(_)) => "eam",
        (None, None) => {
            return Err(CoreError::invalid(
                "twin",
                "a twin (`lucy` or `eam`) or an equation of state (eos), found neither",
            ));
        }
    };
    if !matches!(twin, "lucy" | "eam") {
        return Err(CoreError::invalid("twin", format!("lucy or eam, got {twin:?}")));
    }
    let mut base = match scene {
        Some(s) => s,
        None => scenes::builtin(twin)?,
    };
    if let Some(name) = eos {
        let path = if matches!(base.model, Model::Eam(_)) { "model.embedding.eos" } else { "model.eos" };
        base = base.with_overrides(&[format!("{path}={}", scenes::eos_json(name)?)])?;
    }
    Ok((base.with_overrides(overrides)?, lyapunov || twin == "eam"))
}

/// The Lucy weight function `w(r)` (and `dw/dr`) of smoothing length `h` in `dimension`
/// dimensions at each of `r`.
pub fn lucy_kernel(r: &[f64], h: f64, dimension: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    use isomorph_core::kernel::{Lucy, WeightFunction};
    let w = Lucy::new(dimension, h)?;
    Ok((r.iter().map(|&x| w.value(x)).collect(), r.iter().map(|&x| w.derivative(x)).collect()))
}

/// Every frame of an extended-XYZ file in `dimension` dimensions, with the box each header
/// describes (if any).
pub fn read_trajectory(path: &Path, dimension: usize) -> Result<Vec<FrameData>> {
    fn read<const D: usize>(path: &Path) -> Result<Vec<FrameData>> {
        isomorph_core::io::read_extxyz_frames::<D>(path)?
            .into_iter()
            .map(|f| {
                let bx = f.simulation_box()?.as_ref().map(BoxInfo::from);
                Ok(FrameData {
                    dimension: D,
                    positions: flatten(&f.state.positions),
                    velocities: flatten(&f.state.velocities),
                    masses: f.state.masses,
                    density: f.state.density,
                    specific_energy: f.state.specific_energy,
                    time: f.state.time,
                    step: f.state.step,
                    simulation_box: bx,
                })
            })
            .collect()
    }
    crate::with_dimension!(dimension, read(path))
}

/// One frame as read back, of any dimension.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameData {
    /// The dimension.
    pub dimension: usize,
    /// Positions, `N*D`.
    pub positions: Vec<f64>,
    /// Velocities, `N*D`.
    pub velocities: Vec<f64>,
    /// Masses.
    pub masses: Vec<f64>,
    /// Density as stored.
    pub density: Vec<f64>,
    /// Specific energy as stored.
    pub specific_energy: Vec<f64>,
    /// Time.
    pub time: f64,
    /// Step.
    pub step: u64,
    /// The box, if the header has a Lattice.
    pub simulation_box: Option<BoxInfo>,
}

/// The fields of one frame of a trajectory (what `isomorph fields` computes), with the
/// frame's index and the number of frames.
pub fn trajectory_fields(trajectory: &Path, options: &crate::fields::FieldsOptions) -> Result<(Fields, usize, usize)> {
    fn of<const D: usize>(trajectory: &Path, options: &crate::fields::FieldsOptions) -> Result<(Fields, usize, usize)> {
        let (grid, k, count) = crate::fields::trajectory_fields::<D>(trajectory, options)?;
        Ok((Fields::from(grid), k, count))
    }
    crate::with_dimension!(options.dimension, of(trajectory, options))
}
