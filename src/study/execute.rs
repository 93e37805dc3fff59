//! One run of a study: its scene built through the registry and stepped by the one run loop,
//! with observers for what it measures. A run that fails (blows up, is refused) is a result
//! with its reason, not an error of the study.

use super::counted::Counted;
use super::lattice::{displacement_spectrum, mode_omega2, viscous_decay};
use super::probe::{Expected, Fit, Probe, row_count};
use super::spec::{Experiment, Study};
use super::spectrum::{Variable, extreme_eigenvalues};
use super::terms::{TermTimes, ineffective_terms};
use crate::compare::{CompareOptions, compare_twins};
use crate::lyapunov::{LyapunovOptions, lyapunov};
use crate::registry::build_engine;
use isomorph_core::eos::EquationOfState;
use isomorph_core::geometry::SimulationBox;
use isomorph_core::integrator::IntegratorKind;
use isomorph_core::model::{Model, ThermalEosSpec};
use isomorph_core::observables::{Thermo, temperature};
use isomorph_core::run::{Engine, Flow, LoopConfig, LoopReport, Observer, Simulation, StepInfo, run_loop};
use isomorph_core::scene::Scene;
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::Ordering;
use std::time::Instant;

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum Outcome {
    /// Every step was taken.
    Completed,
    /// The run's own checks stopped it: energy drift, non-finite numbers, particles lost.
    Unstable {
        /// The step at which it was stopped.
        step: u64,
        /// The simulated time then.
        time: f64,
        /// What was detected.
        reason: String,
    },
    /// The run could not start or failed otherwise (a refused `dt`, an integrator the engine
    /// cannot run, a measurement that could not be made).
    Failed {
        /// Why.
        reason: String,
    },
}

impl Outcome {
    /// `completed`, `unstable` or `failed`.
    pub fn status(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Unstable { .. } => "unstable",
            Outcome::Failed { .. } => "failed",
        }
    }

    /// Whether the run completed.
    pub fn is_stable(&self) -> bool {
        *self == Outcome::Completed
    }

    fn from_error(e: CoreError) -> Self {
        match e {
            CoreError::Unstable { step, time, reason } => Outcome::Unstable { step, time, reason },
            other => Outcome::Failed { reason: other.to_string() },
        }
    }
}

/// One run's record.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// Its index in the study.
    pub index: usize,
    /// The bisection group it belongs to, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub group: Option<usize>,
    /// Whether it is a reference run.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub reference: bool,
    /// `axis name -> value`.
    pub values: BTreeMap<String, serde_json::Value>,
    /// The `--set` overrides that made its scene from the study's base.
    pub overrides: Vec<String>,
    /// How it ended.
    pub outcome: Outcome,
    /// Warnings (time-step limits exceeded during the run) and notices (terms without effect).
    pub warnings: Vec<String>,
    /// Numbers measured (missing where not measured or not measurable).
    pub metrics: BTreeMap<String, f64>,
    /// Seconds in each term of the engine's rates.
    pub terms: TermTimes,
}

/// What a reference run leaves for the runs it is the reference of.
#[derive(Clone, Debug, Default)]
pub struct ReferenceState {
    positions: Vec<f64>,
    velocities: Vec<f64>,
    lengths: Vec<f64>,
    periodic: Vec<bool>,
    total_energy: Option<f64>,
    probe_rate: Option<f64>,
    /// The simulated time it reached.
    time: f64,
}

/// What one execution produced.
#[derive(Debug)]
pub struct Executed {
    /// The outcome.
    pub outcome: Outcome,
    /// The metrics.
    pub metrics: BTreeMap<String, f64>,
    /// Warnings and notices.
    pub warnings: Vec<String>,
    /// Term times.
    pub terms: TermTimes,
    /// The final state, for a reference.
    pub reference: ReferenceState,
}

/// Runs `scene` as `study` says, against `reference` if given.
pub fn execute(study: &Study, scene: &Scene, reference: Option<&ReferenceState>) -> Executed {
    let mut executed = Executed {
        outcome: Outcome::Completed,
        metrics: BTreeMap::new(),
        warnings: ineffective_terms(&scene.model),
        terms: TermTimes::default(),
        reference: ReferenceState::default(),
    };
    let result = crate::with_dimension!(scene.dimension, execute_d(study, scene, reference, &mut executed));
    if let Err(e) = result {
        executed.outcome = Outcome::from_error(e);
    }
    executed
}

/// The integrator's linear stability bound for an oscillation, `omega dt <= c` (THEORY.md 10.1).
fn oscillation_constant(kind: IntegratorKind) -> f64 {
    match kind {
        IntegratorKind::Rk4 => 2.0 * std::f64::consts::SQRT_2,
        _ => 2.0,
    }
}

/// The integrator's linear stability bound for a decay, `lambda dt <= z` (THEORY.md 10.1; the
/// predicted-velocity scheme for velocity Verlet and leapfrog).
fn decay_constant(kind: IntegratorKind) -> f64 {
    match kind {
        IntegratorKind::Rk4 => 2.785,
        _ => 1.0,
    }
}

fn spacing<const D: usize>(bx: &SimulationBox<D>, n: usize) -> f64 {
    (bx.volume() / n.max(1) as f64).powf(1.0 / D as f64)
}

/// The adiabatic sound speed of the initial state: the engine's own (its sound limit), else
/// the model's `dP/drho` at the mean mass density plus the kinetic part `((D + 2)/D) kT/m`.
fn sound_speed<const D: usize>(scene: &Scene, sim: &Simulation<D>) -> Option<f64> {
    let h = scene.model.h()?;
    let limits = sim.engine.dynamics.time_step_limits(&sim.state);
    if let Some(l) = limits.iter().find(|l| l.name == "sound") {
        return Some(0.25 * h / l.value);
    }
    let state = &sim.state;
    let mass: f64 = state.masses.iter().sum();
    let m = mass / state.len() as f64;
    // The smooth-particle density where the engine computes one (it differs from the mass
    // per volume by the lattice sums, THEORY.md 2.2), else the mass per volume.
    let summed = state.density.iter().sum::<f64>() / state.len() as f64;
    let rho = if summed > 0.0 { summed } else { mass / sim.bx.volume() };
    let step = 1e-6 * rho;
    let slope = |p: &dyn Fn(f64) -> f64| (p(rho + step) - p(rho - step)) / (2.0 * step);
    let dp = match &scene.model {
        Model::Lucy(_) => rho,
        Model::Barotropic(b) => {
            let eos = b.eos.build(&scene.base_dir).ok()?;
            slope(&|r| eos.pressure(r))
        }
        Model::Eam(e) => {
            let eos = e.embedding.as_ref()?.eos().build(&scene.base_dir).ok()?;
            slope(&|r| eos.pressure(r))
        }
        Model::Continuum(_) => return None,
    };
    let kinetic = (D as f64 + 2.0) / D as f64 * temperature(state) / m;
    Some((dp + kinetic).max(0.0).sqrt())
}

/// Observes a study run: the probe after every step (stopping it once it is large enough),
/// and nearest-neighbour samples for the pairing measure.
struct RunObserver<const D: usize> {
    probe: Option<Probe<D>>,
    pairing: Option<(f64, Vec<u64>)>,
    pair_samples: Vec<(f64, f64)>,
    spacing: f64,
}

impl<const D: usize> Observer<D> for RunObserver<D> {
    fn begin(&mut self, sims: &mut [Simulation<D>], _first: &[Thermo]) -> Result<()> {
        if let (Some(probe), Some(sim)) = (self.probe.as_mut(), sims.first()) {
            probe.sample(&sim.state, &sim.bx);
        }
        Ok(())
    }

    fn after_step(&mut self, sims: &mut [Simulation<D>], info: &StepInfo<'_>) -> Result<Flow> {
        let Some(sim) = sims.first() else { return Ok(Flow::Continue) };
        let mut flow = Flow::Continue;
        if let Some(probe) = self.probe.as_mut() {
            let a = probe.sample(&sim.state, &sim.bx);
            if probe.spec().stop_above.is_some_and(|s| a.abs() > s) {
                flow = Flow::Stop;
            }
        }
        if let Some((distance, steps)) = &self.pairing
            && steps.contains(&info.k)
        {
            self.pair_samples.push(paired_fraction(sim, *distance * self.spacing, self.spacing)?);
        }
        Ok(flow)
    }
}

/// The fraction of particles with a neighbour closer than `distance`, and the mean
/// nearest-neighbour distance in spacings.
fn paired_fraction<const D: usize>(sim: &Simulation<D>, distance: f64, spacing: f64) -> Result<(f64, f64)> {
    let hood = sim
        .engine
        .dynamics
        .neighbourhood()
        .ok_or_else(|| CoreError::invalid("measures.pairing", "an engine with a neighbour list"))?;
    let state = &sim.state;
    let (mut paired, mut sum) = (0usize, 0.0);
    for i in 0..state.len() {
        let nearest = hood
            .list
            .neighbours_of(i)
            .map(|(j, _)| sim.bx.displacement(&state.positions[i], &state.positions[j]).norm())
            .fold(f64::INFINITY, f64::min);
        if nearest < distance {
            paired += 1;
        }
        if nearest.is_finite() {
            sum += nearest;
        }
    }
    let n = state.len() as f64;
    Ok((paired as f64 / n, sum / n / spacing))
}

fn put(metrics: &mut BTreeMap<String, f64>, key: &str, value: f64) {
    if value.is_finite() {
        metrics.insert(key.to_string(), value);
    }
}

/// The smooth-particle density of the initial state against the mass per volume it
/// estimates (talk 2.3: "for h ~ 3 lattice spacings, error ~ 0.2%"): the mean summed
/// density (`initial_density`) and its relative error (`density_sum_error`), for engines
/// that sum one.
fn density_sum_error<const D: usize>(sim: &Simulation<D>, metrics: &mut BTreeMap<String, f64>) {
    let state = &sim.state;
    let summed = state.density.iter().sum::<f64>() / state.len().max(1) as f64;
    if summed > 0.0 {
        let mass_per_volume = state.masses.iter().sum::<f64>() / sim.bx.volume();
        put(metrics, "initial_density", summed);
        put(metrics, "density_sum_error", (summed / mass_per_volume - 1.0).abs());
    }
}

fn flatten<const D: usize>(v: &[isomorph_core::Vector<D>]) -> Vec<f64> {
    v.iter().flat_map(|x| x.iter().copied().collect::<Vec<f64>>()).collect()
}

/// The named prediction for the probe, when it can be made before the run.
fn expected_before<const D: usize>(
    expected: &Expected,
    scene: &Scene,
    sim: &Simulation<D>,
    lattice: &ParticleState<D>,
    probe: &Probe<D>,
) -> Result<Option<f64>> {
    let name = match expected {
        Expected::Value(v) => return Ok(Some(*v)),
        Expected::Named(name) => name.as_str(),
    };
    let rows = |a: usize| row_count(&lattice.positions, a);
    let k = probe.spec().pattern.wave_vector(&sim.bx, rows);
    let mean_density = sim.state.density.iter().sum::<f64>() / sim.state.len() as f64;
    Ok(match name {
        "shear-decay" => {
            let Model::Continuum(m) = &scene.model else {
                return Err(CoreError::invalid("expected", "shear-decay needs a continuum model with viscosity"));
            };
            let eta = m.viscosity.map_or(0.0, |v| v.shear);
            let k = k.ok_or_else(|| CoreError::invalid("expected", "shear-decay needs a wave pattern"))?;
            Some(eta / mean_density * k.norm_squared())
        }
        "sound-speed" => Some(
            sound_speed(scene, sim)
                .ok_or_else(|| CoreError::invalid("expected", "sound-speed needs a model with a sound speed"))?,
        ),
        "lattice-growth" => Some(displacement_spectrum(scene, lattice, &sim.bx)?.growth),
        "lattice-mode-growth" => {
            let k =
                k.ok_or_else(|| CoreError::invalid("expected", "lattice-mode-growth needs a wave or row pattern"))?;
            let omega2 = mode_omega2(scene, lattice, &sim.bx, &k, probe.spec().component.unwrap_or(0))?;
            Some((-omega2).max(0.0).sqrt())
        }
        "lattice-decay" => {
            let k = k.ok_or_else(|| CoreError::invalid("expected", "lattice-decay needs a wave or row pattern"))?;
            Some(viscous_decay(scene, lattice, &sim.bx, &k, probe.spec().component.unwrap_or(0))?)
        }
        _ => None,
    })
}

fn execute_d<const D: usize>(
    study: &Study,
    scene: &Scene,
    reference: Option<&ReferenceState>,
    out: &mut Executed,
) -> Result<()> {
    let (state, bx) = scene.initial_state::<D>()?;
    let n = state.len();
    let lattice = state.clone();
    let space = spacing(&bx, n);
    let metrics = &mut out.metrics;
    put(metrics, "n_particles", n as f64);
    put(metrics, "dt", scene.dt);
    put(metrics, "steps", scene.steps as f64);
    put(metrics, "initial_temperature", temperature(&state));
    if let Experiment::Twins { lyapunov } = &study.spec.experiment {
        return twins(scene, *lyapunov, out);
    }
    let engine = build_engine::<D>(scene, scene.engine, &bx)?;
    let description = engine.description.clone();
    let (counted, counter) = Counted::wrap(engine.dynamics);
    let engine = Engine { dynamics: Box::new(counted), description, kind: engine.kind };
    let mut sim = Simulation::new(engine, scene.integrator, state, bx.clone());
    sim.measure()?;
    density_sum_error(&sim, metrics);
    let (seeds, probe_spec) = match &study.spec.experiment {
        Experiment::Run { seed, probe } => (seed.as_slice(), probe.as_ref()),
        _ => (&[][..], None),
    };
    for seed in seeds {
        seed.apply(&mut sim.state, &lattice.positions, &bx)?;
    }
    if !seeds.is_empty() {
        sim.reset();
        sim.measure()?;
    }
    predictions(study, scene, &sim, &lattice, space, metrics)?;
    let mut probe = probe_spec.map(|p| Probe::new(p, &lattice.positions, &bx)).transpose()?;
    let mut expected = None;
    if let (Some(p), Some(spec)) = (probe.as_ref(), probe_spec)
        && let Some(e) = &spec.expected
    {
        expected = expected_before(e, scene, &sim, &lattice, p)?;
    }
    let limit = study.spec.max_relative_energy_drift.unwrap_or(scene.output.max_relative_energy_drift);
    let config = LoopConfig {
        dt: scene.dt,
        steps: scene.steps,
        thermo_every: Some(study.spec.sample_every.unwrap_or(scene.output.thermo_every)),
        max_relative_energy_drift: Some(limit),
        check_time_step: study.spec.time_step_policy,
        sample_last: true,
    };
    let pairing = study.spec.measures.pairing.map(|p| {
        let first = ((p.after * scene.steps as f64).ceil() as u64).max(1);
        let span = scene.steps.saturating_sub(first);
        let steps = (0..p.samples).map(|k| first + span * (k + 1) / p.samples).collect();
        (p.distance, steps)
    });
    let mut observer = RunObserver { probe: probe.take(), pairing, pair_samples: Vec::new(), spacing: space };
    let before = counter.load(Ordering::Relaxed);
    let start_step = sim.state.step;
    let clock = Instant::now();
    let mut sims = [sim];
    let looped = match &study.spec.experiment {
        Experiment::Reversal => reversal(&mut sims, &config, metrics, space),
        _ => run_loop(&mut sims, &config, &mut [&mut observer], &mut |_| {}),
    };
    let seconds = clock.elapsed().as_secs_f64();
    let [sim] = sims;
    let evaluations = counter.load(Ordering::Relaxed) - before;
    let steps_done = sim.state.step - start_step;
    let time = steps_done as f64 * scene.dt;
    let metrics = &mut out.metrics;
    put(metrics, "steps_completed", steps_done as f64);
    put(metrics, "physical_time", time);
    put(metrics, "seconds", seconds);
    put(metrics, "evaluations", evaluations as f64);
    put(metrics, "particle_evaluations", n as f64 * evaluations as f64);
    let entries = sim.engine.dynamics.neighbour_entries() as f64;
    put(metrics, "neighbour_entries_per_particle", entries / n as f64);
    if time > 0.0 {
        put(metrics, "evaluations_per_time", evaluations as f64 / time);
        put(metrics, "particle_evaluations_per_time", (n as f64) * evaluations as f64 / time);
        // Pair work: list entries per evaluation (a proxy that counts the skin too).
        put(metrics, "pair_evaluations_per_time", entries * evaluations as f64 / time);
        put(metrics, "seconds_per_time", seconds / time);
    }
    if seconds > 0.0 {
        put(metrics, "atom_steps_per_second", n as f64 * steps_done as f64 / seconds);
    }
    out.terms.add(&sim.engine.dynamics.term_seconds());
    out.terms.finish(seconds);
    // The probe's fit is a result even of a run that blew up (a growth is fitted before it).
    if let Some(p) = &observer.probe {
        probe_metrics(p, expected, scene, metrics);
    }
    if !observer.pair_samples.is_empty() {
        let k = observer.pair_samples.len() as f64;
        put(metrics, "paired_fraction", observer.pair_samples.iter().map(|s| s.0).sum::<f64>() / k);
        put(metrics, "nearest_neighbour", observer.pair_samples.iter().map(|s| s.1).sum::<f64>() / k);
    }
    let report = looped?;
    finish_run(&sim, &report, reference, space, out);
    if let Some(measure) = study.spec.measures.lyapunov {
        let ly_scene = scene.with_overrides(&[format!("steps={}", measure.steps)])?;
        let options = LyapunovOptions { renormalise_every: measure.every, ..Default::default() };
        let ly = lyapunov(&ly_scene, &options, &mut |_| {})?;
        put(&mut out.metrics, "lyapunov_exponent", ly.lyapunov_exponent);
        put(&mut out.metrics, "lyapunov_uncertainty", ly.uncertainty);
    }
    Ok(())
}

/// The metrics of a completed run: energy, temperature, the reference comparison; and what it
/// leaves as a reference.
fn finish_run<const D: usize>(
    sim: &Simulation<D>,
    report: &LoopReport,
    reference: Option<&ReferenceState>,
    space: f64,
    out: &mut Executed,
) {
    let metrics = &mut out.metrics;
    let thermo = report.thermo.first().map(Vec::as_slice).unwrap_or_default();
    let conserves = sim.engine.dynamics.conserves_energy();
    if let (Some(first), Some(last)) = (thermo.first(), thermo.last()) {
        put(metrics, "final_temperature", last.temperature);
        if conserves {
            put(metrics, "energy_drift", report.max_relative_energy_drift.first().copied().unwrap_or(f64::NAN));
            put(metrics, "final_energy_error", isomorph_core::run::relative_energy_drift(first, last.total));
        }
        out.reference.total_energy = Some(last.total);
        if let Some(e) = reference.and_then(|r| r.total_energy) {
            let scale = first.total.abs().max(first.kinetic + first.potential.abs());
            put(metrics, "reference_energy_error", (last.total - e).abs() / scale);
        }
    }
    out.warnings.extend(report.warnings.iter().flatten().cloned());
    let state = &sim.state;
    out.reference.positions = flatten(&state.positions);
    out.reference.velocities = flatten(&state.velocities);
    out.reference.lengths = sim.bx.lengths().iter().copied().collect();
    out.reference.periodic = (0..D).map(|a| sim.bx.is_periodic(a)).collect();
    out.reference.probe_rate = metrics.get("probe_rate").copied();
    out.reference.time = state.time;
    let Some(r) = reference else { return };
    if (state.time - r.time).abs() > 1e-9 * r.time.abs().max(1e-300) {
        // `steps = round(duration/dt)` does not always reach the duration exactly: comparing
        // states at different times would measure the flow, not the error.
        metrics.remove("reference_energy_error");
        out.warnings.push(format!(
            "no reference error: this run reached t = {} and its reference t = {} (duration/dt is not a whole number of steps)",
            state.time, r.time
        ));
        return;
    }
    if let (Some(rate), Some(reference_rate)) = (metrics.get("probe_rate").copied(), r.probe_rate) {
        put(metrics, "reference_probe_error", ((rate - reference_rate) / reference_rate).abs());
    }
    if r.positions.len() != state.len() * D {
        // A reference of another size is compared by its scalars only.
        return;
    }
    let (mut dx2, mut dv2, mut v2) = (0.0, 0.0, 0.0);
    for i in 0..state.len() {
        for a in 0..D {
            let k = i * D + a;
            let mut dx = state.positions[i][a] - r.positions[k];
            if r.periodic[a] {
                dx -= r.lengths[a] * (dx / r.lengths[a]).round();
            }
            dx2 += dx * dx;
            let dv = state.velocities[i][a] - r.velocities[k];
            dv2 += dv * dv;
            v2 += r.velocities[k] * r.velocities[k];
        }
    }
    let count = state.len() as f64;
    put(metrics, "reference_error", (dx2 / count).sqrt() / space);
    if v2 > 0.0 {
        put(metrics, "reference_velocity_error", (dv2 / v2).sqrt());
    }
}

fn probe_metrics<const D: usize>(
    probe: &Probe<D>,
    expected: Option<f64>,
    scene: &Scene,
    metrics: &mut BTreeMap<String, f64>,
) {
    if let (Some(first), Some(last)) = (probe.samples.first(), probe.samples.last()) {
        put(metrics, "probe_initial", first.1);
        put(metrics, "probe_final", last.1);
    }
    let Ok((rate, omega)) = probe.fit() else { return };
    put(metrics, "probe_rate", rate);
    if let Some(w) = omega {
        put(metrics, "probe_frequency", w);
    }
    let mut expected = expected;
    if let (Some(Expected::Named(name)), Some(w)) = (&probe.spec().expected, omega)
        && name == "heat-sound-growth"
        && let Model::Continuum(m) = &scene.model
        && let ThermalEosSpec::IdealGas { gamma } = m.eos
    {
        // THEORY.md 10.1: velocity Verlet (and leapfrog) anti-damp heat-carrying sound.
        expected = Some((gamma - 1.0) / (4.0 * gamma) * w * (w * scene.dt).powi(3));
    }
    if probe.spec().fit == Fit::Frequency
        && let Some(k) = probe.wave_number()
    {
        put(metrics, "probe_wave_number", k);
    }
    if let Some(e) = expected {
        put(metrics, "probe_expected", e);
        put(metrics, "probe_abs_error", (rate - e).abs());
        if e != 0.0 {
            put(metrics, "probe_error", ((rate - e) / e).abs());
        }
    }
}

/// The predictions made at the initial state: the time-step limits the engine reports, the
/// sound limit, and the spectra the spec asks for.
fn predictions<const D: usize>(
    study: &Study,
    scene: &Scene,
    sim: &Simulation<D>,
    lattice: &ParticleState<D>,
    space: f64,
    metrics: &mut BTreeMap<String, f64>,
) -> Result<()> {
    for limit in sim.engine.dynamics.time_step_limits(&sim.state) {
        put(metrics, &format!("limit_{}", limit.name.replace('-', "_")), limit.value);
    }
    let h = scene.model.h();
    if let (Some(c), Some(h)) = (sound_speed(scene, sim), h) {
        put(metrics, "sound_speed", c);
        put(metrics, "sound_limit", 0.25 * h / c);
    }
    let measures = &study.spec.measures;
    if measures.spectrum || measures.decay_spectrum {
        let mut fresh = build_engine::<D>(scene, scene.engine, &sim.bx)?;
        if measures.spectrum {
            let (min, max) =
                extreme_eigenvalues(fresh.dynamics.as_mut(), &sim.state, Variable::Position, 80, space, 11)?;
            let omega_max = (-min).max(0.0).sqrt();
            put(metrics, "omega_max", omega_max);
            put(metrics, "unstable_growth", max.max(0.0).sqrt());
            put(metrics, "oscillation_bound", oscillation_constant(scene.integrator) / omega_max);
        }
        if measures.decay_spectrum {
            let speed = sim.state.velocities.iter().map(|v| v.norm()).fold(1e-3, f64::max);
            let (min, _) = extreme_eigenvalues(fresh.dynamics.as_mut(), &sim.state, Variable::Velocity, 80, speed, 13)?;
            let lambda_max = (-min).max(0.0);
            put(metrics, "lambda_max", lambda_max);
            if lambda_max > 0.0 {
                put(metrics, "decay_bound", decay_constant(scene.integrator) / lambda_max);
            }
        }
    }
    if measures.lattice {
        let spectrum = displacement_spectrum(scene, lattice, &sim.bx)?;
        put(metrics, "lattice_omega_max", spectrum.omega_max);
        put(metrics, "lattice_min_omega2", spectrum.min_omega2);
        put(metrics, "lattice_growth", spectrum.growth);
        put(metrics, "lattice_density", spectrum.density);
        if spectrum.omega_max > 0.0 {
            put(metrics, "lattice_oscillation_bound", oscillation_constant(scene.integrator) / spectrum.omega_max);
        }
    }
    Ok(())
}

/// `steps` forward, the velocities reversed, `steps` back: how far from the start the state
/// returned, in spacings, and whether it returned bit for bit.
fn reversal<const D: usize>(
    sims: &mut [Simulation<D>; 1],
    config: &LoopConfig,
    metrics: &mut BTreeMap<String, f64>,
    space: f64,
) -> Result<LoopReport> {
    let [sim] = sims;
    sim.integrator.synchronise(sim.engine.dynamics.as_mut(), &mut sim.state, config.dt)?;
    let start = sim.state.clone();
    let forward = run_loop(std::slice::from_mut(sim), config, &mut [], &mut |_| {})?;
    for v in &mut sim.state.velocities {
        *v = -*v;
    }
    sim.reset();
    let back = run_loop(std::slice::from_mut(sim), config, &mut [], &mut |_| {})?;
    let state = &sim.state;
    let exact =
        state.positions == start.positions && state.velocities.iter().zip(&start.velocities).all(|(v, v0)| *v == -*v0);
    let (mut worst, mut phase) = (0.0f64, 0.0);
    for i in 0..state.len() {
        let dx = sim.bx.displacement(&state.positions[i], &start.positions[i]);
        let dv = state.velocities[i] + start.velocities[i];
        worst = worst.max(dx.norm());
        phase += dx.norm_squared() + dv.norm_squared();
    }
    put(metrics, "returned_exactly", if exact { 1.0 } else { 0.0 });
    put(metrics, "return_error", worst / space);
    put(metrics, "return_phase_error", phase.sqrt());
    put(metrics, "reversal_time", forward.steps as f64 * config.dt);
    let mut report = back;
    report.thermo = forward.thermo;
    report.max_relative_energy_drift = forward.max_relative_energy_drift;
    report.warnings = forward.warnings;
    Ok(report)
}

/// The twins of `isomorph compare`.
fn twins(scene: &Scene, lyapunov: bool, out: &mut Executed) -> Result<()> {
    let clock = Instant::now();
    let report = compare_twins(scene, &CompareOptions { lyapunov }, &mut |_| {})?;
    let m = &mut out.metrics;
    put(m, "seconds", clock.elapsed().as_secs_f64());
    put(m, "physical_time", report.steps as f64 * report.dt);
    put(m, "identical_steps", report.identical_steps as f64);
    put(m, "force_difference_t0", report.force_max_relative_difference_t0);
    put(m, "max_position_difference", report.max_position_difference);
    put(m, "agreement_time_1e_8", report.agreement_time_1e_8);
    if let Some(rate) = report.separation_growth_rate {
        put(m, "separation_growth_rate", rate);
    }
    if let (Some(l), Some(u)) = (report.lyapunov_exponent, report.lyapunov_uncertainty) {
        put(m, "lyapunov_exponent", l);
        put(m, "lyapunov_uncertainty", u);
    }
    put(m, "md_energy_drift", report.md_relative_energy_drift);
    put(m, "spam_energy_drift", report.spam_relative_energy_drift);
    put(m, "energy_offset_error", report.energy_offset_relative_error);
    Ok(())
}
