//! The one run loop. Every command (`run`, `compare`, `lyapunov`, `bench`, `validate`) steps
//! its engines here and attaches what it needs as [`Observer`]s: frames, twin separation,
//! Benettin renormalisation, probes, timing.
//!
//! The loop owns what every run must do the same way:
//! - the first evaluation of each simulation (fields, energies, and a continuum model's
//!   initial specific energy, on the real state);
//! - the **time-step policy**: a `dt` above one of an engine's explicit stability limits at
//!   the start of a loop is an error naming the limit; a `dt` that comes to exceed one later
//!   is a warning, once per simulation;
//! - thermodynamic samples at fixed steps, with a check that the numbers stay finite;
//! - the **energy drift**, one definition: `|E - E_0| / scale`, `E_0` the total energy at the
//!   loop's start and `scale = max(|E_0|, K_0 + |U_0|)` (so a total near zero does not make
//!   a tiny drift look large), checked against a limit only for dynamics that conserve energy.
//!
//! Several simulations step in lockstep (the twins of `compare`, the two trajectories of a
//! Lyapunov measurement), each with its own engine, integrator and state.

pub mod checkpoint;
mod outputs;

pub use checkpoint::{CarryBits, LoopProgress, StateBits, ThermoBits};
pub use outputs::{FrameWriter, Output, TrajectoryFile, TrajectoryFormat};

use crate::error::{CoreError, Result};
use crate::geometry::SimulationBox;
use crate::integrator::{Dynamics, Evaluation, Integrator, IntegratorKind, TimeStepLimit};
use crate::observables::Thermo;
use crate::scene::EngineKind;
use crate::state::ParticleState;
use crate::vector::Vector;
use rayon::prelude::*;

/// An engine behind the one trait the integrators use, with a description for reports.
pub struct Engine<const D: usize> {
    /// The dynamics.
    pub dynamics: Box<dyn Dynamics<D> + Send>,
    /// What it is, for reports.
    pub description: String,
    /// Which engine.
    pub kind: EngineKind,
}

impl<const D: usize> std::fmt::Debug for Engine<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine").field("description", &self.description).field("kind", &self.kind).finish()
    }
}

/// One simulation: an engine, its integrator, its state and box.
#[derive(Debug)]
pub struct Simulation<const D: usize> {
    /// The engine.
    pub engine: Engine<D>,
    /// The integrator, with what it carries between steps.
    pub integrator: Integrator<D>,
    /// The state.
    pub state: ParticleState<D>,
    /// The box.
    pub bx: SimulationBox<D>,
}

impl<const D: usize> Simulation<D> {
    /// A simulation of `state` in `bx` with `engine`, integrated by `integrator`.
    pub fn new(engine: Engine<D>, integrator: IntegratorKind, state: ParticleState<D>, bx: SimulationBox<D>) -> Self {
        Self { engine, integrator: Integrator::new(integrator), state, bx }
    }

    /// One step of `dt`.
    pub fn step(&mut self, dt: f64) -> Result<()> {
        self.integrator.step(self.engine.dynamics.as_mut(), &mut self.state, dt)
    }

    /// Evaluates the engine at the current state: fresh fields, energies and the
    /// thermodynamic sample.
    pub fn measure(&mut self) -> Result<(Thermo, Evaluation)> {
        let eval = self.integrator.evaluate(self.engine.dynamics.as_mut(), &mut self.state)?;
        Ok((Thermo::measure(&self.state, eval.potential_energy, eval.virial, self.bx.volume()), eval))
    }

    /// The accelerations of the current state, when the integrator knows them.
    pub fn accelerations(&self) -> Option<&[crate::Vector<D>]> {
        self.integrator.current_rates().map(|r| r.accelerations.as_slice())
    }

    /// Forgets what the integrator carried; call after changing the state by hand.
    pub fn reset(&mut self) {
        self.integrator.reset();
    }
}

/// How to run a loop.
#[derive(Clone, Debug)]
pub struct LoopConfig {
    /// Time step.
    pub dt: f64,
    /// Steps to take.
    pub steps: u64,
    /// Steps between thermodynamic samples, counted on `state.step` (the last step is always
    /// sampled); `None`: no samples after the first, unless an observer asks for one.
    pub thermo_every: Option<u64>,
    /// The relative energy drift that stops the run with an error, checked at every sample
    /// of a simulation whose dynamics conserve energy; `None`: not checked.
    pub max_relative_energy_drift: Option<f64>,
    /// Apply the time-step policy (refuse `dt` above a stability limit at the start, warn
    /// when it is exceeded later).
    pub check_time_step: bool,
    /// Sample the loop's last step (the final energies of a run).
    pub sample_last: bool,
}

impl LoopConfig {
    /// A loop of `steps` steps of `dt` with the policy on and no samples or drift limit.
    pub fn new(dt: f64, steps: u64) -> Self {
        Self {
            dt,
            steps,
            thermo_every: None,
            max_relative_energy_drift: None,
            check_time_step: true,
            sample_last: true,
        }
    }
}

/// What an observer says after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop the loop after this step (not an error).
    Stop,
}

/// Where the loop is, as observers see it after a step.
#[derive(Clone, Copy, Debug)]
pub struct StepInfo<'a> {
    /// Steps taken in this loop.
    pub k: u64,
    /// Whether this is the loop's last step.
    pub last: bool,
    /// The fresh thermodynamic sample of each simulation, if this step was sampled.
    pub samples: Option<&'a [Thermo]>,
}

/// Something attached to the loop.
pub trait Observer<const D: usize> {
    /// Once, after each simulation's first evaluation (`first`: their samples).
    fn begin(&mut self, _sims: &mut [Simulation<D>], _first: &[Thermo]) -> Result<()> {
        Ok(())
    }

    /// Whether the state reached at `step` (its `state.step`) must be sampled (a frame is due).
    fn wants_sample(&self, _step: u64) -> bool {
        false
    }

    /// After every step.
    fn after_step(&mut self, _sims: &mut [Simulation<D>], _info: &StepInfo<'_>) -> Result<Flow> {
        Ok(Flow::Continue)
    }
}

/// An observer made of a closure, called after every step with the first simulation.
pub struct EachStep<F>(pub F);

impl<F> std::fmt::Debug for EachStep<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("EachStep")
    }
}

impl<const D: usize, F> Observer<D> for EachStep<F>
where
    F: FnMut(&mut Simulation<D>, &StepInfo<'_>) -> Result<Flow>,
{
    fn after_step(&mut self, sims: &mut [Simulation<D>], info: &StepInfo<'_>) -> Result<Flow> {
        match sims.first_mut() {
            Some(sim) => (self.0)(sim, info),
            None => Ok(Flow::Continue),
        }
    }
}

/// Runs `steps` steps of one simulation with the time-step policy on and no samples, calling
/// `each` after every step (the shape of a verification problem's loop).
pub fn run_single<const D: usize>(
    sim: &mut Simulation<D>,
    dt: f64,
    steps: u64,
    each: impl FnMut(&mut Simulation<D>, &StepInfo<'_>) -> Result<Flow>,
) -> Result<LoopReport> {
    let mut observer = EachStep(each);
    let config = LoopConfig { sample_last: false, ..LoopConfig::new(dt, steps) };
    run_loop(std::slice::from_mut(sim), &config, &mut [&mut observer], &mut |_| {})
}

/// What a loop produced besides the states it advanced.
#[derive(Clone, Debug, Default)]
pub struct LoopReport {
    /// Each simulation's thermodynamic samples, the first at the loop's start.
    pub thermo: Vec<Vec<Thermo>>,
    /// Each simulation's largest relative energy drift (0 where energy is not conserved).
    pub max_relative_energy_drift: Vec<f64>,
    /// Each simulation's warnings (a time step that came to exceed a stability limit).
    pub warnings: Vec<Vec<String>>,
    /// Steps taken.
    pub steps: u64,
    /// Wall-clock seconds spent stepping (the first evaluation excluded).
    pub seconds: f64,
}

/// The relative drift of `total` from `first` (module docs).
pub fn relative_energy_drift(first: &Thermo, total: f64) -> f64 {
    (total - first.total).abs() / drift_scale(first)
}

fn drift_scale(first: &Thermo) -> f64 {
    first.total.abs().max(first.kinetic + first.potential.abs()).max(f64::MIN_POSITIVE)
}

/// Runs `config.steps` steps of every simulation in `sims`, in lockstep, with `observers`;
/// `progress` is told the first simulation's `state.step` after each step.
pub fn run_loop<const D: usize>(
    sims: &mut [Simulation<D>],
    config: &LoopConfig,
    observers: &mut [&mut dyn Observer<D>],
    progress: &mut dyn FnMut(u64),
) -> Result<LoopReport> {
    run_loop_resumed(sims, config, None, observers, progress)
}

/// [`run_loop`], continuing a loop that stopped part way (`resumed`: one [`LoopProgress`]
/// per simulation, whose carries the caller has restored): `config.steps` are the steps
/// still to take; the samples, drift and warnings go on from the progress; the energy drift
/// keeps the loop's first sample as its reference; the time-step policy only warns (the
/// loop's start was checked when it first started). The report holds the whole loop.
pub fn run_loop_resumed<const D: usize>(
    sims: &mut [Simulation<D>],
    config: &LoopConfig,
    resumed: Option<&[LoopProgress]>,
    observers: &mut [&mut dyn Observer<D>],
    progress: &mut dyn FnMut(u64),
) -> Result<LoopReport> {
    if let Some(list) = resumed
        && (list.len() != sims.len() || list.iter().any(|p| p.thermo.is_empty()))
    {
        return Err(CoreError::invalid("checkpoint", "one loop progress with its first sample per simulation"));
    }
    let mut first = Vec::with_capacity(sims.len());
    let mut now = Vec::with_capacity(sims.len());
    for (i, sim) in sims.iter_mut().enumerate() {
        let (thermo, _) = sim.measure()?;
        check_finite(&thermo, &sim.state)?;
        match resumed {
            Some(list) => first.push(Thermo::from(&list[i].thermo[0])),
            None => {
                if config.check_time_step {
                    refuse_time_step(sim, config.dt)?;
                }
                first.push(thermo);
            }
        }
        now.push(thermo);
    }
    for o in observers.iter_mut() {
        o.begin(sims, &now)?;
    }
    let conserves: Vec<bool> = sims.iter().map(|s| s.engine.dynamics.conserves_energy()).collect();
    let mut report = match resumed {
        Some(list) => LoopReport {
            thermo: list.iter().map(|p| p.thermo.iter().map(Thermo::from).collect()).collect(),
            max_relative_energy_drift: list.iter().map(|p| f64::from_bits(p.max_relative_energy_drift)).collect(),
            warnings: list.iter().map(|p| p.warnings.clone()).collect(),
            steps: 0,
            seconds: 0.0,
        },
        None => LoopReport {
            thermo: first.iter().map(|t| vec![*t]).collect(),
            max_relative_energy_drift: vec![0.0; sims.len()],
            warnings: vec![Vec::new(); sims.len()],
            steps: 0,
            seconds: 0.0,
        },
    };
    let start = std::time::Instant::now();
    let mut samples = Vec::with_capacity(sims.len());
    for k in 1..=config.steps {
        for sim in sims.iter_mut() {
            let (before, time) = (sim.state.step, sim.state.time);
            sim.step(config.dt).map_err(|e| during_step(e, before, time + config.dt))?;
            check_rates(sim)?;
        }
        report.steps = k;
        let last = k == config.steps;
        let step = sims.first().map_or(k, |s| s.state.step);
        let sampled = (last && config.sample_last)
            || config.thermo_every.is_some_and(|every| step.is_multiple_of(every))
            || observers.iter().any(|o| o.wants_sample(step));
        samples.clear();
        if sampled {
            for (i, sim) in sims.iter_mut().enumerate() {
                let (thermo, _) = sim.measure()?;
                check_finite(&thermo, &sim.state)?;
                if conserves[i]
                    && let Some(limit) = config.max_relative_energy_drift
                {
                    let drift = relative_energy_drift(&first[i], thermo.total);
                    report.max_relative_energy_drift[i] = report.max_relative_energy_drift[i].max(drift);
                    if drift > limit {
                        return Err(CoreError::Unstable {
                            step: sim.state.step,
                            time: sim.state.time,
                            reason: format!(
                                "the total energy moved from {} to {} ({:.3e} of its scale, limit {limit}); reduce dt (now {}) or raise output.max_relative_energy_drift",
                                first[i].total, thermo.total, drift, config.dt
                            ),
                        });
                    }
                }
                report.thermo[i].push(thermo);
                if config.check_time_step && report.warnings[i].is_empty() {
                    let limits = sim.engine.dynamics.time_step_limits(&sim.state);
                    if let Some(limit) = TimeStepLimit::tightest(&limits)
                        && config.dt > limit.value
                    {
                        report.warnings[i].push(format!(
                            "at step {} (t = {:.6}) dt = {} exceeds the {} stability limit {} = {:.6} of the current state; the run may go unstable (reduce dt)",
                            sim.state.step, sim.state.time, config.dt, limit.name, limit.formula, limit.value
                        ));
                    }
                }
                samples.push(thermo);
            }
        }
        let info = StepInfo { k, last, samples: sampled.then_some(samples.as_slice()) };
        let mut stop = false;
        for o in observers.iter_mut() {
            stop |= o.after_step(sims, &info)? == Flow::Stop;
        }
        progress(step);
        if stop {
            break;
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// The time-step policy at a loop's start: `dt` above one of the engine's limits is an error.
fn refuse_time_step<const D: usize>(sim: &Simulation<D>, dt: f64) -> Result<()> {
    for limit in sim.engine.dynamics.time_step_limits(&sim.state) {
        if dt > limit.value {
            let at = if sim.state.step == 0 {
                "the initial state".to_string()
            } else {
                format!("the state at step {}", sim.state.step)
            };
            return Err(CoreError::invalid(
                "dt",
                format!(
                    "at most the {} stability limit {} = {:.6} for {at}; got {dt}",
                    limit.name, limit.formula, limit.value
                ),
            ));
        }
    }
    Ok(())
}

/// An error inside step `before + 1` names that step (walls and the finiteness of positions
/// are checked before the step counter moves on).
fn during_step(error: CoreError, before: u64, time: f64) -> CoreError {
    match error {
        CoreError::Unstable { step, reason, .. } if step == before => {
            CoreError::Unstable { step: before + 1, time, reason }
        }
        other => other,
    }
}

/// Exponent bits all set: an infinity or a NaN.
const EXPONENT: u64 = 0x7ff0_0000_0000_0000;

/// Whether some component of `values` is not finite: one pass over their exponent bits, in
/// parallel pieces (a serial pass was 4% of a step, all of it on one thread), each a loop
/// the compiler vectorises.
fn any_not_finite<const D: usize>(values: &[Vector<D>]) -> bool {
    values.par_chunks(crate::ELEMENT_PIECE).any(|piece| {
        let mut flag = 0u64;
        for v in piece {
            for a in 0..D {
                flag |= u64::from(v[a].to_bits() & EXPONENT == EXPONENT);
            }
        }
        flag != 0
    })
}

/// [`any_not_finite`] for scalars.
fn any_scalar_not_finite(values: &[f64]) -> bool {
    values.par_chunks(crate::ELEMENT_PIECE).any(|piece| {
        let mut flag = 0u64;
        for x in piece {
            flag |= u64::from(x.to_bits() & EXPONENT == EXPONENT);
        }
        flag != 0
    })
}

/// The blow-up check of every step: the rates the integrator holds and the velocities are
/// finite (an overflow or a NaN anywhere shows in the exponent bits). Only a run that blew up
/// searches for the first particle to name.
fn check_rates<const D: usize>(sim: &Simulation<D>) -> Result<()> {
    let state = &sim.state;
    let mut what = None;
    if any_not_finite(&state.velocities) {
        what = Some(("velocity", state.velocities.iter().position(|v| v.iter().any(|c| !c.is_finite()))));
    } else if let Some(rates) = sim.integrator.current_rates() {
        if any_not_finite(&rates.accelerations) {
            what = Some(("acceleration", rates.accelerations.iter().position(|a| a.iter().any(|c| !c.is_finite()))));
        } else if any_scalar_not_finite(&rates.energy_rates) {
            what = Some(("energy rate", rates.energy_rates.iter().position(|r| !r.is_finite())));
        }
    }
    let Some((name, particle)) = what else { return Ok(()) };
    Err(CoreError::Unstable {
        step: state.step,
        time: state.time,
        reason: format!(
            "the {name} of particle {} is no longer finite: the run blew up during this step (reduce dt, or look at the initial state)",
            particle.unwrap_or(0)
        ),
    })
}

fn check_finite<const D: usize>(thermo: &Thermo, state: &ParticleState<D>) -> Result<()> {
    if thermo.total.is_finite() && thermo.pressure.is_finite() {
        return Ok(());
    }
    Err(CoreError::Unstable {
        step: state.step,
        time: state.time,
        reason: format!(
            "the energy is no longer finite (kinetic {}, potential {}); the time step is probably too large",
            thermo.kinetic, thermo.potential
        ),
    })
}
