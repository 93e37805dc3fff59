//! The MD engine: Newton's equations for a pair potential over a shared neighbour list.

use crate::potential::PairPotential;
use isomorph_core::integrator::{Dynamics, Evaluation, Rates, TermClock};
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::pairs::{divide_by_masses, ordered_sum, pair_virial, sum_pair_forces, sum_pair_scalars};
use isomorph_core::state::ParticleState;
use isomorph_core::{Result, Vector};

/// Molecular dynamics with a pair potential `P`.
#[derive(Debug)]
pub struct MdEngine<const D: usize, P: PairPotential> {
    potential: P,
    neighbourhood: Neighbourhood<D>,
    /// Each particle's pair energy, then (in `observe`) its virial: one buffer for both, since
    /// the energies are summed and stored per unit mass before the virial is computed.
    energy: Vec<f64>,
    clock: TermClock,
}

impl<const D: usize, P: PairPotential> MdEngine<D, P> {
    /// An engine for `potential` in `neighbourhood` (whose cutoff must cover the potential).
    pub fn new(potential: P, neighbourhood: Neighbourhood<D>) -> Result<Self> {
        neighbourhood.require_range(potential.range(), "the potential's range")?;
        Ok(Self { potential, neighbourhood, energy: Vec::new(), clock: TermClock::default() })
    }

    /// The potential.
    pub fn potential(&self) -> &P {
        &self.potential
    }

    /// The box and neighbour list.
    pub fn neighbourhood(&self) -> &Neighbourhood<D> {
        &self.neighbourhood
    }

    /// Total potential energy of `state` (a fresh pass over the list).
    pub fn potential_energy(&mut self, state: &ParticleState<D>) -> Result<f64> {
        self.neighbourhood.prepare(state)?;
        self.per_particle_energy(state);
        Ok(ordered_sum(&self.energy))
    }

    fn per_particle_energy(&mut self, state: &ParticleState<D>) {
        let n = state.len();
        self.energy.resize(n, 0.0);
        let masses = &state.masses;
        let potential = &self.potential;
        sum_pair_scalars(
            &self.neighbourhood.list,
            &state.positions,
            |i, j, r2| 0.5 * potential.energy_r2(masses[i], masses[j], r2),
            &mut self.energy,
        );
    }
}

/// The pair force over distance of `i` and `j`, as the step's forces and the sampled virial
/// both sum it.
fn force_scalar<'a, P: PairPotential>(
    potential: &'a P,
    masses: &'a [f64],
) -> impl Fn(usize, usize, f64) -> f64 + Sync + 'a {
    move |i, j, r2| potential.force_over_r_r2(masses[i], masses[j], r2)
}

impl<const D: usize, P: PairPotential> Dynamics<D> for MdEngine<D, P> {
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()> {
        let start = std::time::Instant::now();
        self.neighbourhood.prepare(state)?;
        let start = self.clock.lap("neighbour list", start);
        let n = state.len();
        let masses = &state.masses;
        // The forces go straight into the accelerations, then a = F/m in place: no force
        // array of its own (16 B per particle in 2D).
        rates.accelerations.resize(n, Vector::<D>::zeros());
        sum_pair_forces(
            &self.neighbourhood.list,
            &state.positions,
            force_scalar(&self.potential, masses),
            &mut rates.accelerations,
        );
        divide_by_masses(&mut rates.accelerations, masses);
        self.clock.lap("pair forces", start);
        Ok(())
    }

    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation> {
        self.per_particle_energy(state);
        for ((e, u), m) in state.specific_energy.iter_mut().zip(&self.energy).zip(&state.masses) {
            *e = u / m;
        }
        let potential_energy = ordered_sum(&self.energy);
        pair_virial(
            &self.neighbourhood.list,
            &state.positions,
            force_scalar(&self.potential, &state.masses),
            &mut self.energy,
        );
        Ok(Evaluation { potential_energy, virial: ordered_sum(&self.energy) })
    }

    fn neighbourhood(&self) -> Option<&Neighbourhood<D>> {
        Some(&self.neighbourhood)
    }

    fn neighbourhood_mut(&mut self) -> Option<&mut Neighbourhood<D>> {
        Some(&mut self.neighbourhood)
    }

    fn term_seconds(&self) -> Vec<(&'static str, f64)> {
        self.clock.seconds()
    }
}
