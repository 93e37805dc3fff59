//! Time integrators, written once against [`Dynamics`], the one trait an engine implements.
//!
//! An engine says how fast its state changes (accelerations, and the rate of specific
//! energy if it integrates an energy equation); the integrators here advance any engine.
//! Velocity Verlet, leapfrog and RK4 are floating-point schemes; the bit-reversible leapfrog
//! ([`IntegratorKind::ReversibleLeapfrog`], module `reversible`) runs on integers.

mod reversible;

use crate::error::{CoreError, Result};
use crate::neighbourhood::Neighbourhood;
use crate::state::ParticleState;
use crate::vector::Vector;
use rayon::prelude::*;
pub use reversible::IntegerCells;
use reversible::IntegerState;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Rates of change of a state, filled by [`Dynamics::compute_rates`].
#[derive(Clone, Debug, Default)]
pub struct Rates<const D: usize> {
    /// `dv/dt` per particle.
    pub accelerations: Vec<Vector<D>>,
    /// `de/dt` per particle; empty unless the engine evolves specific energy.
    pub energy_rates: Vec<f64>,
}

impl<const D: usize> Rates<D> {
    /// Rates sized for `n` particles.
    pub fn new(n: usize, with_energy: bool) -> Self {
        Self {
            accelerations: vec![Vector::<D>::zeros(); n],
            energy_rates: if with_energy { vec![0.0; n] } else { Vec::new() },
        }
    }
}

/// What an engine computes besides the rates in one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Evaluation {
    /// Potential energy (MD) or internal energy `sum m e` (SPAM).
    pub potential_energy: f64,
    /// The configurational virial `sum_pairs r_ij . F_ij`, for the pressure.
    pub virial: f64,
}

/// One explicit stability limit on the time step.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeStepLimit {
    /// `sound`, `viscous`, `conductive`, `artificial-viscosity`.
    pub name: &'static str,
    /// The formula, for messages.
    pub formula: &'static str,
    /// Its value for the state it was computed for.
    pub value: f64,
}

impl TimeStepLimit {
    /// The tightest of `limits`.
    pub fn tightest(limits: &[TimeStepLimit]) -> Option<&TimeStepLimit> {
        limits.iter().min_by(|a, b| a.value.total_cmp(&b.value))
    }
}

/// The one trait an engine implements so the integrators can advance it.
pub trait Dynamics<const D: usize> {
    /// Computes the rates for `state` (positions, velocities, and specific energy if the
    /// engine evolves it). An engine may write per-particle fields it needs on the way
    /// (SPAM writes the density).
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()>;

    /// Energies, virial and per-particle fields (density, specific energy) of `state`, which
    /// is the state of the last [`compute_rates`](Self::compute_rates) call. Kept apart from
    /// the rates so that work only observables need is done only when they are sampled.
    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation>;

    /// Whether `state.specific_energy` is an evolved variable (an energy equation) rather than
    /// a function of the configuration.
    fn evolves_specific_energy(&self) -> bool {
        false
    }

    /// Whether the rates depend on the velocities or the specific energies (viscosity, an
    /// energy equation), not on the positions alone. Velocity Verlet then evaluates them at
    /// a predicted end-of-step velocity and energy, which keeps it second order; with
    /// position-only rates it is the plain (symplectic) scheme.
    fn rates_depend_on_velocity(&self) -> bool {
        self.evolves_specific_energy()
    }

    /// The explicit stability limits on the time step at `state` (whose fields are those of
    /// the last evaluation), each with its name and formula; empty if the engine knows none.
    /// The run loop refuses a `dt` above one of them at the start of a stage, and warns when
    /// `dt` comes to exceed one later.
    fn time_step_limits(&self, _state: &ParticleState<D>) -> Vec<TimeStepLimit> {
        Vec::new()
    }

    /// Whether the total energy of [`observe`](Dynamics::observe) is a constant of the
    /// motion (false while a drag is on): runs check its drift only then.
    fn conserves_energy(&self) -> bool {
        true
    }

    /// The box and neighbour list the engine holds, if it holds one. With it, the provided
    /// methods below apply walls, wrap and rebuild; an engine without one overrides them.
    fn neighbourhood(&self) -> Option<&Neighbourhood<D>> {
        None
    }

    /// Mutable access to the engine's neighbourhood.
    fn neighbourhood_mut(&mut self) -> Option<&mut Neighbourhood<D>> {
        None
    }

    /// Called right after every position update, before the rates of the new positions are
    /// computed: where walls act, so the forces are evaluated where the particles really
    /// are.
    fn after_drift(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        match self.neighbourhood() {
            Some(hood) => hood.apply_walls(state),
            None => Ok(()),
        }
    }

    /// Called after each completed step: walls, then wrapping and rebuilding the list.
    fn end_of_step(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        match self.neighbourhood_mut() {
            Some(hood) => hood.end_of_step(state),
            None => Ok(()),
        }
    }

    /// How many times the engine has built its neighbour list (for benchmarks).
    fn neighbour_builds(&self) -> u64 {
        self.neighbourhood().map_or(0, |h| h.list.builds())
    }

    /// Entries in the engine's neighbour list (for benchmarks).
    fn neighbour_entries(&self) -> usize {
        self.neighbourhood().map_or(0, |h| h.list.len())
    }

    /// Heap bytes of the engine's neighbour list (for benchmarks).
    fn neighbour_list_bytes(&self) -> usize {
        self.neighbourhood().map_or(0, |h| h.list.heap_bytes())
    }

    /// Wall-clock seconds spent in each active term of the rates (density pass, pressure,
    /// viscosity, conduction, add-ons, wall images...) since the engine was built, in the
    /// order the engine evaluates them; empty if the engine does not time its terms. What a
    /// run spends outside them is integration and list upkeep.
    fn term_seconds(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
}

/// Accumulates the seconds of named terms, for [`Dynamics::term_seconds`].
#[derive(Clone, Debug, Default)]
pub struct TermClock {
    terms: Vec<(&'static str, f64)>,
}

impl TermClock {
    /// Adds the time since `start` to `term` and returns now, the next term's start.
    pub fn lap(&mut self, term: &'static str, start: Instant) -> Instant {
        let now = Instant::now();
        let seconds = now.duration_since(start).as_secs_f64();
        match self.terms.iter_mut().find(|(name, _)| *name == term) {
            Some((_, total)) => *total += seconds,
            None => self.terms.push((term, seconds)),
        }
        now
    }

    /// The seconds of each term, in the order they were first timed.
    pub fn seconds(&self) -> Vec<(&'static str, f64)> {
        self.terms.clone()
    }
}

/// Which integrator a scene asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Velocity Verlet (kick-drift-kick), second order, symplectic.
    VelocityVerlet,
    /// Leapfrog with half-step velocities, second order, symplectic.
    Leapfrog,
    /// Classic fourth-order Runge-Kutta, as Hoover uses.
    Rk4,
    /// Leapfrog on integer positions and velocities (Levesque and Verlet 1993): exactly
    /// time-reversible in the bits; second order. Rates of the positions only.
    ReversibleLeapfrog,
}

impl IntegratorKind {
    /// The scene spelling.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::VelocityVerlet => "velocity-verlet",
            IntegratorKind::Leapfrog => "leapfrog",
            IntegratorKind::Rk4 => "rk4",
            IntegratorKind::ReversibleLeapfrog => "reversible-leapfrog",
        }
    }

    /// Every kind, in the order the scene docs list them.
    pub const ALL: [IntegratorKind; 4] = [
        IntegratorKind::VelocityVerlet,
        IntegratorKind::Leapfrog,
        IntegratorKind::Rk4,
        IntegratorKind::ReversibleLeapfrog,
    ];

    /// Parses the scene spelling.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "velocity-verlet" | "verlet" | "vv" => Ok(Self::VelocityVerlet),
            "leapfrog" => Ok(Self::Leapfrog),
            "rk4" | "runge-kutta" => Ok(Self::Rk4),
            "reversible-leapfrog" | "reversible" | "bit-reversible" => Ok(Self::ReversibleLeapfrog),
            other => Err(CoreError::invalid(
                "integrator",
                format!("one of velocity-verlet, leapfrog, rk4, reversible-leapfrog; got {other:?}"),
            )),
        }
    }

    /// A fresh integrator of this kind.
    pub fn build<const D: usize>(self) -> Integrator<D> {
        Integrator::new(self)
    }
}

/// What an [`Integrator`] carries from one step to the next, for a checkpoint: the rates it
/// reuses (velocity Verlet's last evaluation was at predicted velocities, so they cannot be
/// recomputed from the state) and leapfrog's staggered velocities and energies.
#[derive(Clone, Debug, Default)]
pub struct IntegratorCarry<const D: usize> {
    /// The rates held (`accelerations`, `energy_rates`).
    pub rates: Rates<D>,
    /// Whether the held rates are those of the current state's step.
    pub primed: bool,
    /// Whether the engine's last evaluation was at the current state.
    pub rates_current: bool,
    /// Leapfrog's velocities half a step ahead.
    pub half_velocities: Vec<Vector<D>>,
    /// Leapfrog's specific energies half a step ahead.
    pub half_energies: Vec<f64>,
    /// The reversible leapfrog's integers, once it has started.
    pub integers: Option<IntegerCells<D>>,
}

/// A time integrator with whatever it carries between steps.
#[derive(Clone, Debug)]
pub struct Integrator<const D: usize> {
    kind: IntegratorKind,
    rates: Rates<D>,
    /// Rates at the current state are known (velocity Verlet and leapfrog reuse them).
    primed: bool,
    /// Leapfrog's velocities at the half step ahead of the positions.
    half_velocities: Vec<Vector<D>>,
    half_energies: Vec<f64>,
    scratch: Option<Box<Rk4Scratch<D>>>,
    /// The reversible leapfrog's integer state.
    integers: Option<Box<IntegerState<D>>>,
    /// The engine's last rate evaluation was at the current state.
    rates_current: bool,
}

#[derive(Clone, Debug)]
struct Rk4Scratch<const D: usize> {
    stage: ParticleState<D>,
    k: [Rates<D>; 4],
}

impl<const D: usize> Integrator<D> {
    /// A fresh integrator.
    pub fn new(kind: IntegratorKind) -> Self {
        Self {
            kind,
            rates: Rates::default(),
            primed: false,
            half_velocities: Vec::new(),
            half_energies: Vec::new(),
            scratch: None,
            integers: None,
            rates_current: false,
        }
    }

    /// The kind.
    pub fn kind(&self) -> IntegratorKind {
        self.kind
    }

    /// What the integrator carries between steps (for a checkpoint).
    pub fn carry(&self) -> IntegratorCarry<D> {
        IntegratorCarry {
            rates: self.rates.clone(),
            primed: self.primed,
            rates_current: self.rates_current,
            half_velocities: self.half_velocities.clone(),
            half_energies: self.half_energies.clone(),
            integers: self.integers.as_ref().map(|g| g.cells()),
        }
    }

    /// Takes up what [`carry`](Self::carry) gave, so that the next step is the one the
    /// checkpointed integrator would have taken.
    pub fn restore_carry(&mut self, dynamics: &(impl Dynamics<D> + ?Sized), carry: IntegratorCarry<D>) -> Result<()> {
        self.integers = match carry.integers {
            Some(cells) => Some(Box::new(IntegerState::from_cells(dynamics, cells)?)),
            None => None,
        };
        self.rates = carry.rates;
        self.primed = carry.primed;
        self.rates_current = carry.rates_current;
        self.half_velocities = carry.half_velocities;
        self.half_energies = carry.half_energies;
        Ok(())
    }

    /// Forgets what was carried between steps; call after changing the state or the engine.
    pub fn reset(&mut self) {
        self.primed = false;
        self.rates_current = false;
        // Leapfrog's staggered velocities are re-derived from the state's at the next step
        // (an `evaluate` in between marks the rates known, not the staggered velocities).
        self.half_velocities.clear();
        self.half_energies.clear();
        self.integers = None;
    }

    /// Makes the state what the integrator will step from with `dt`: for the reversible
    /// leapfrog, positions and velocities put on its integer grid (so the state then holds
    /// exactly the integers it carries, and a run can be compared with its start bit for bit);
    /// for the others, the rates of the state, if not known. An engine the integrator cannot
    /// run is an error here.
    pub fn synchronise(
        &mut self,
        dynamics: &mut (impl Dynamics<D> + ?Sized),
        state: &mut ParticleState<D>,
        dt: f64,
    ) -> Result<()> {
        self.ensure_sizes(state.len(), dynamics.evolves_specific_energy());
        if self.kind == IntegratorKind::ReversibleLeapfrog {
            if !self.integers.as_ref().is_some_and(|g| g.fits(state.len(), dt)) {
                self.integers = Some(Box::new(IntegerState::start(dynamics, state, &mut self.rates, dt)?));
                self.rates_current = true;
            }
            return Ok(());
        }
        if !self.rates_current {
            self.evaluate(dynamics, state)?;
        }
        Ok(())
    }

    /// Observes the engine at the current state: energies and fresh per-particle fields.
    /// Velocity Verlet and leapfrog end each step with the rates of the new state, so this
    /// costs only the observation; after RK4 (whose last evaluation is at a stage) the
    /// rates are evaluated again first.
    pub fn evaluate(
        &mut self,
        dynamics: &mut (impl Dynamics<D> + ?Sized),
        state: &mut ParticleState<D>,
    ) -> Result<Evaluation> {
        self.ensure_sizes(state.len(), dynamics.evolves_specific_energy());
        if self.kind == IntegratorKind::ReversibleLeapfrog
            && let Some(refused) = reversible::refusal(dynamics)
        {
            return Err(refused);
        }
        if !self.rates_current {
            dynamics.compute_rates(state, &mut self.rates)?;
            self.rates_current = true;
            if matches!(self.kind, IntegratorKind::VelocityVerlet | IntegratorKind::Leapfrog) {
                self.primed = true;
            }
        }
        dynamics.observe(state)
    }

    /// The rates at the current state, if known (after [`evaluate`](Self::evaluate) or a
    /// velocity-Verlet or leapfrog step).
    pub fn current_rates(&self) -> Option<&Rates<D>> {
        self.rates_current.then_some(&self.rates)
    }

    fn ensure_sizes(&mut self, n: usize, with_energy: bool) {
        if self.rates.accelerations.len() != n || self.rates.energy_rates.is_empty() == with_energy {
            self.rates = Rates::new(n, with_energy);
            self.primed = false;
            self.rates_current = false;
        }
    }

    /// Advances `state` by one step of `dt`.
    pub fn step(
        &mut self,
        dynamics: &mut (impl Dynamics<D> + ?Sized),
        state: &mut ParticleState<D>,
        dt: f64,
    ) -> Result<()> {
        let with_energy = dynamics.evolves_specific_energy();
        self.ensure_sizes(state.len(), with_energy);
        match self.kind {
            IntegratorKind::VelocityVerlet => self.velocity_verlet(dynamics, state, dt)?,
            IntegratorKind::Leapfrog => self.leapfrog(dynamics, state, dt)?,
            IntegratorKind::Rk4 => self.rk4(dynamics, state, dt)?,
            IntegratorKind::ReversibleLeapfrog => {
                self.synchronise(dynamics, state, dt)?;
                if let Some(integers) = self.integers.as_deref_mut() {
                    integers.step(dynamics, state, &mut self.rates)?;
                }
                self.rates_current = true;
            }
        }
        state.time += dt;
        state.step += 1;
        dynamics.end_of_step(state)?;
        if let Some(integers) = self.integers.as_deref_mut() {
            integers.follow_wrap(state);
        }
        Ok(())
    }

    fn velocity_verlet(
        &mut self,
        dynamics: &mut (impl Dynamics<D> + ?Sized),
        state: &mut ParticleState<D>,
        dt: f64,
    ) -> Result<()> {
        if !self.primed {
            dynamics.compute_rates(state, &mut self.rates)?;
            self.primed = true;
        }
        let half = 0.5 * dt;
        kick(&mut state.velocities, &self.rates.accelerations, half);
        kick_scalar(&mut state.specific_energy, &self.rates.energy_rates, half);
        drift(&mut state.positions, &state.velocities, dt);
        dynamics.after_drift(state)?;
        if dynamics.rates_depend_on_velocity() {
            // Rates that depend on v (or e) evaluated at the half-step v are first-order
            // wrong; at the predicted v(t+dt) = v(t+dt/2) + a(t) dt/2 the error is O(dt^2).
            self.half_velocities.clone_from(&state.velocities);
            self.half_energies.clone_from(&state.specific_energy);
            kick(&mut state.velocities, &self.rates.accelerations, half);
            kick_scalar(&mut state.specific_energy, &self.rates.energy_rates, half);
            dynamics.compute_rates(state, &mut self.rates)?;
            state.velocities.clone_from(&self.half_velocities);
            state.specific_energy.clone_from(&self.half_energies);
        } else {
            dynamics.compute_rates(state, &mut self.rates)?;
        }
        kick(&mut state.velocities, &self.rates.accelerations, half);
        kick_scalar(&mut state.specific_energy, &self.rates.energy_rates, half);
        self.rates_current = true;
        Ok(())
    }

    fn leapfrog(
        &mut self,
        dynamics: &mut (impl Dynamics<D> + ?Sized),
        state: &mut ParticleState<D>,
        dt: f64,
    ) -> Result<()> {
        if !self.primed || self.half_velocities.len() != state.len() {
            if !self.primed {
                dynamics.compute_rates(state, &mut self.rates)?;
                self.primed = true;
            }
            // Start the staggered velocities half a step ahead: v(dt/2) = v(0) + a(0) dt/2.
            self.half_velocities.clone_from(&state.velocities);
            kick(&mut self.half_velocities, &self.rates.accelerations, 0.5 * dt);
            self.half_energies.clone_from(&state.specific_energy);
            kick_scalar(&mut self.half_energies, &self.rates.energy_rates, 0.5 * dt);
        }
        // Drift with the staggered velocities held in the state, so that walls acting after
        // the drift reverse the velocities the drift used.
        std::mem::swap(&mut state.velocities, &mut self.half_velocities);
        drift(&mut state.positions, &state.velocities, dt);
        dynamics.after_drift(state)?;
        std::mem::swap(&mut state.velocities, &mut self.half_velocities);
        if !self.rates.energy_rates.is_empty() {
            // The energy equation needs velocities at the new time; the synchronous
            // estimate v(t) = v(t - dt/2) + a(t - dt) dt/2 is second-order accurate.
            state.velocities.clone_from(&self.half_velocities);
            kick(&mut state.velocities, &self.rates.accelerations, 0.5 * dt);
            state.specific_energy.clone_from(&self.half_energies);
            kick_scalar(&mut state.specific_energy, &self.rates.energy_rates, 0.5 * dt);
        }
        dynamics.compute_rates(state, &mut self.rates)?;
        // v(t) = v(t - dt/2) + a(t) dt/2 reports the synchronous velocity; the staggered
        // one advances by a full kick.
        for ((v, vh), a) in
            state.velocities.iter_mut().zip(self.half_velocities.iter_mut()).zip(&self.rates.accelerations)
        {
            *v = *vh + *a * (0.5 * dt);
            *vh += *a * dt;
        }
        for ((e, eh), r) in
            state.specific_energy.iter_mut().zip(self.half_energies.iter_mut()).zip(&self.rates.energy_rates)
        {
            *e = *eh + *r * (0.5 * dt);
            *eh += *r * dt;
        }
        self.rates_current = true;
        Ok(())
    }

    fn rk4(&mut self, dynamics: &mut (impl Dynamics<D> + ?Sized), state: &mut ParticleState<D>, dt: f64) -> Result<()> {
        let n = state.len();
        let with_energy = dynamics.evolves_specific_energy();
        let scratch = self.scratch.get_or_insert_with(|| {
            Box::new(Rk4Scratch { stage: state.clone(), k: std::array::from_fn(|_| Rates::new(n, with_energy)) })
        });
        if scratch.k[0].accelerations.len() != n || scratch.k[0].energy_rates.is_empty() == with_energy {
            scratch.k = std::array::from_fn(|_| Rates::new(n, with_energy));
        }
        let Rk4Scratch { stage, k } = &mut **scratch;
        // Stage velocities are the k's of the positions, so keep each stage's velocities.
        let mut stage_velocities: [Vec<Vector<D>>; 4] = Default::default();
        stage.clone_from(state);
        for s in 0..4 {
            if s > 0 {
                let factor = if s == 3 { dt } else { 0.5 * dt };
                for i in 0..n {
                    stage.positions[i] = state.positions[i] + stage_velocities[s - 1][i] * factor;
                    stage.velocities[i] = state.velocities[i] + k[s - 1].accelerations[i] * factor;
                }
                if with_energy {
                    for i in 0..n {
                        stage.specific_energy[i] = state.specific_energy[i] + k[s - 1].energy_rates[i] * factor;
                    }
                }
            }
            stage_velocities[s].clone_from(&stage.velocities);
            dynamics.compute_rates(stage, &mut k[s])?;
        }
        let sixth = dt / 6.0;
        for i in 0..n {
            state.positions[i] += (stage_velocities[0][i]
                + stage_velocities[1][i] * 2.0
                + stage_velocities[2][i] * 2.0
                + stage_velocities[3][i])
                * sixth;
            state.velocities[i] += (k[0].accelerations[i]
                + k[1].accelerations[i] * 2.0
                + k[2].accelerations[i] * 2.0
                + k[3].accelerations[i])
                * sixth;
        }
        dynamics.after_drift(state)?;
        if with_energy {
            for i in 0..n {
                state.specific_energy[i] += (k[0].energy_rates[i]
                    + 2.0 * k[1].energy_rates[i]
                    + 2.0 * k[2].energy_rates[i]
                    + k[3].energy_rates[i])
                    * sixth;
            }
        }
        self.rates_current = false;
        Ok(())
    }
}

/// `v += a dt`, in parallel pieces (element-wise: the same bits on any number of threads).
fn kick<const D: usize>(v: &mut [Vector<D>], a: &[Vector<D>], dt: f64) {
    v.par_chunks_mut(crate::ELEMENT_PIECE).zip(a.par_chunks(crate::ELEMENT_PIECE)).for_each(|(v, a)| {
        for (v, a) in v.iter_mut().zip(a) {
            *v += *a * dt;
        }
    });
}

/// `e += rate dt`, as [`kick`].
fn kick_scalar(e: &mut [f64], rate: &[f64], dt: f64) {
    e.par_chunks_mut(crate::ELEMENT_PIECE).zip(rate.par_chunks(crate::ELEMENT_PIECE)).for_each(|(e, r)| {
        for (e, r) in e.iter_mut().zip(r) {
            *e += *r * dt;
        }
    });
}

/// `x += v dt`, as [`kick`].
fn drift<const D: usize>(x: &mut [Vector<D>], v: &[Vector<D>], dt: f64) {
    x.par_chunks_mut(crate::ELEMENT_PIECE).zip(v.par_chunks(crate::ELEMENT_PIECE)).for_each(|(x, v)| {
        for (x, v) in x.iter_mut().zip(v) {
            *x += *v * dt;
        }
    });
}
