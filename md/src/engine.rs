//! The MD engine: Newton's equations for a pair potential over a shared neighbour list.

use crate::potential::PairPotential;
use isomorph_core::integrator::{Dynamics, Evaluation, Rates};
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::pairs::{ordered_sum, sum_pair_scalars, sum_pair_vectors};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result, Vector};

/// Molecular dynamics with a pair potential `P`.
#[derive(Debug)]
pub struct MdEngine<const D: usize, P: PairPotential> {
    potential: P,
    neighbourhood: Neighbourhood<D>,
    forces: Vec<Vector<D>>,
    virial: Vec<f64>,
    energy: Vec<f64>,
}

impl<const D: usize, P: PairPotential> MdEngine<D, P> {
    /// An engine for `potential` in `neighbourhood` (whose cutoff must cover the potential).
    pub fn new(potential: P, neighbourhood: Neighbourhood<D>) -> Result<Self> {
        if neighbourhood.list.cutoff() < potential.cutoff() {
            return Err(CoreError::invalid(
                "neighbour cutoff",
                format!("at least the potential's range {}, got {}", potential.cutoff(), neighbourhood.list.cutoff()),
            ));
        }
        Ok(Self { potential, neighbourhood, forces: Vec::new(), virial: Vec::new(), energy: Vec::new() })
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

impl<const D: usize, P: PairPotential> Dynamics<D> for MdEngine<D, P> {
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()> {
        self.neighbourhood.prepare(state)?;
        let n = state.len();
        self.forces.resize(n, Vector::<D>::zeros());
        self.virial.resize(n, 0.0);
        let masses = &state.masses;
        let potential = &self.potential;
        sum_pair_vectors(
            &self.neighbourhood.list,
            &state.positions,
            |i, j, r2| potential.force_over_r_r2(masses[i], masses[j], r2),
            &mut self.forces,
            &mut self.virial,
        );
        for ((a, f), m) in rates.accelerations.iter_mut().zip(&self.forces).zip(masses) {
            *a = *f / *m;
        }
        Ok(())
    }

    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation> {
        self.per_particle_energy(state);
        for ((e, u), m) in state.specific_energy.iter_mut().zip(&self.energy).zip(&state.masses) {
            *e = u / m;
        }
        Ok(Evaluation { potential_energy: ordered_sum(&self.energy), virial: ordered_sum(&self.virial) })
    }

    fn after_drift(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.neighbourhood.apply_walls(state)
    }

    fn end_of_step(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.neighbourhood.end_of_step(state)
    }

    fn neighbour_builds(&self) -> u64 {
        self.neighbourhood.list.builds()
    }

    fn neighbour_entries(&self) -> usize {
        self.neighbourhood.list.len()
    }
}
