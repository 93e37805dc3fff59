//! An engine that counts its rate evaluations: the deterministic cost of a run (the same on
//! any machine and thread count, unlike its wall-clock time).

use isomorph_core::Result;
use isomorph_core::integrator::{Dynamics, Evaluation, Rates, TimeStepLimit};
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::state::ParticleState;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// `inner` with every call passed through, and `compute_rates` counted.
pub struct Counted<const D: usize> {
    inner: Box<dyn Dynamics<D> + Send>,
    evaluations: Arc<AtomicU64>,
}

impl<const D: usize> std::fmt::Debug for Counted<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Counted").field("evaluations", &self.evaluations.load(Ordering::Relaxed)).finish()
    }
}

impl<const D: usize> Counted<D> {
    /// Wraps `inner`; the returned counter follows its evaluations.
    pub fn wrap(inner: Box<dyn Dynamics<D> + Send>) -> (Self, Arc<AtomicU64>) {
        let evaluations = Arc::new(AtomicU64::new(0));
        (Self { inner, evaluations: Arc::clone(&evaluations) }, evaluations)
    }
}

impl<const D: usize> Dynamics<D> for Counted<D> {
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        self.inner.compute_rates(state, rates)
    }

    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation> {
        self.inner.observe(state)
    }

    fn evolves_specific_energy(&self) -> bool {
        self.inner.evolves_specific_energy()
    }

    fn rates_depend_on_velocity(&self) -> bool {
        self.inner.rates_depend_on_velocity()
    }

    fn time_step_limits(&self, state: &ParticleState<D>) -> Vec<TimeStepLimit> {
        self.inner.time_step_limits(state)
    }

    fn conserves_energy(&self) -> bool {
        self.inner.conserves_energy()
    }

    fn neighbourhood(&self) -> Option<&Neighbourhood<D>> {
        self.inner.neighbourhood()
    }

    fn neighbourhood_mut(&mut self) -> Option<&mut Neighbourhood<D>> {
        self.inner.neighbourhood_mut()
    }

    fn after_drift(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.inner.after_drift(state)
    }

    fn end_of_step(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.inner.end_of_step(state)
    }

    fn neighbour_builds(&self) -> u64 {
        self.inner.neighbour_builds()
    }

    fn neighbour_entries(&self) -> usize {
        self.inner.neighbour_entries()
    }

    fn term_seconds(&self) -> Vec<(&'static str, f64)> {
        self.inner.term_seconds()
    }
}
