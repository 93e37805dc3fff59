//! The embedded-atom engine: two passes over one neighbour list, the densities, then (with
//! every `F_i'` known) the forces.

use super::force_law::{
    DensityFunction, Embedding, KernelDensity, NoPair, TabulatedDensity, TabulatedEmbedding, TabulatedPair,
};
use crate::potential::PairPotential;
use isomorph_core::addons::AddOns;
use isomorph_core::eos::{particle_factor, per_particle};
use isomorph_core::integrator::{Dynamics, Evaluation, Rates, TermClock};
use isomorph_core::kernel::Lucy;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::pairs::{divide_by_masses, ordered_sum, pair_virial, sum_pair_forces, sum_pair_scalars};
use isomorph_core::setfl::Setfl;
use isomorph_core::state::ParticleState;
use isomorph_core::{Result, Vector};

/// Embedded-atom molecular dynamics: embedding `F`, density function `R`, pair term `P`,
/// and the shared Hamiltonian add-ons.
#[derive(Debug)]
pub struct EamEngine<const D: usize, F: Embedding, R: DensityFunction = KernelDensity<Lucy>, P: PairPotential = NoPair>
{
    embedding: F,
    density: R,
    pair: P,
    addons: AddOns<D, Lucy>,
    neighbourhood: Neighbourhood<D>,
    /// `F_i'(rho_i)` of the last evaluation.
    fp: Vec<f64>,
    virial: Vec<f64>,
    energy: Vec<f64>,
    clock: TermClock,
}

impl<const D: usize, F: Embedding, R: DensityFunction, P: PairPotential> EamEngine<D, F, R, P> {
    /// An engine in `neighbourhood`, whose cutoff must cover the density function and pair term.
    pub fn new(embedding: F, density: R, pair: P, neighbourhood: Neighbourhood<D>) -> Result<Self> {
        embedding.validate()?;
        let range = density.range().max(pair.range());
        neighbourhood.require_range(range, "the embedded-atom model's range")?;
        Ok(Self {
            embedding,
            density,
            pair,
            addons: AddOns::none(),
            neighbourhood,
            fp: Vec::new(),
            virial: Vec::new(),
            energy: Vec::new(),
            clock: TermClock::default(),
        })
    }

    /// The engine with Hamiltonian add-ons (the neighbour cutoff must cover their range).
    pub fn with_addons(mut self, addons: AddOns<D, Lucy>) -> Result<Self> {
        self.neighbourhood.require_range(addons.range(), "the add-ons' range")?;
        self.addons = addons;
        Ok(self)
    }

    /// The embedding function.
    pub fn embedding(&self) -> &F {
        &self.embedding
    }

    /// The density function.
    pub fn density_function(&self) -> &R {
        &self.density
    }

    /// The pair term.
    pub fn pair(&self) -> &P {
        &self.pair
    }

    /// The add-ons.
    pub fn addons(&self) -> &AddOns<D, Lucy> {
        &self.addons
    }

    /// The box and neighbour list.
    pub fn neighbourhood(&self) -> &Neighbourhood<D> {
        &self.neighbourhood
    }

    /// A description for reports.
    pub fn describe(&self) -> String {
        let mut text = format!("embedded-atom MD, {}, {}", self.embedding.describe(), self.density.describe());
        if self.pair.range() > 0.0 {
            text.push_str(", ");
            text.push_str(&self.pair.describe());
        }
        let addons = self.addons.describe();
        if !addons.is_empty() {
            text.push_str(", ");
            text.push_str(&addons);
        }
        text
    }

    /// `rho_i = s_i + sum_j f_j(r_ij)` into `state.density`, each checked against the
    /// embedding's domain (an error names the particle).
    pub fn compute_density(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.neighbourhood.prepare(state)?;
        let n = state.len();
        state.density.resize(n, 0.0);
        let masses = &state.masses;
        let density = &self.density;
        sum_pair_scalars(
            &self.neighbourhood.list,
            &state.positions,
            |_, j, r2| density.value_r2(masses[j], r2),
            &mut state.density,
        );
        let at = (state.step, state.time);
        for (i, (rho, m)) in state.density.iter_mut().zip(masses).enumerate() {
            *rho += density.self_term(*m);
            let found = || format!("density {rho} ({})", self.embedding.describe());
            particle_factor(self.embedding.check_density(*rho), *rho, "rho", i, found, at)?;
        }
        Ok(())
    }

    /// The total potential energy of `state` (fresh passes over the list).
    pub fn potential_energy(&mut self, state: &mut ParticleState<D>) -> Result<f64> {
        self.compute_density(state)?;
        Ok(self.energies(state))
    }

    /// Per-particle embedding energies into `state.specific_energy` (as `F_i/m_i`), and the
    /// total potential energy; `state.density` must be current.
    fn energies(&mut self, state: &mut ParticleState<D>) -> f64 {
        let n = state.len();
        self.energy.resize(n, 0.0);
        for (((u, e), &rho), &m) in
            self.energy.iter_mut().zip(state.specific_energy.iter_mut()).zip(&state.density).zip(&state.masses)
        {
            *u = self.embedding.energy(m, rho);
            *e = *u / m;
        }
        let mut total = ordered_sum(&self.energy);
        if self.pair.range() > 0.0 {
            let masses = &state.masses;
            let pair = &self.pair;
            sum_pair_scalars(
                &self.neighbourhood.list,
                &state.positions,
                |i, j, r2| 0.5 * pair.energy_r2(masses[i], masses[j], r2),
                &mut self.energy,
            );
            total += ordered_sum(&self.energy);
        }
        if !self.addons.is_empty() {
            total += self.addons.energy(&self.neighbourhood.list, &state.positions, &state.masses);
        }
        total
    }
}

/// The pair force over distance of `i` and `j` (embedding and pair parts), as the step's
/// forces and the sampled virial both sum it; `fp` holds each particle's `F'(rho)`.
fn force_scalar<'a, R: DensityFunction, P: PairPotential>(
    density: &'a R,
    pair: &'a P,
    fp: &'a [f64],
    masses: &'a [f64],
) -> impl Fn(usize, usize, f64) -> f64 + Sync + 'a {
    move |i, j, r2| {
        density.force_over_r_r2(fp[i], fp[j], masses[i], masses[j], r2) + pair.force_over_r_r2(masses[i], masses[j], r2)
    }
}

impl<const D: usize, F: Embedding, R: DensityFunction, P: PairPotential> EamEngine<D, F, R, P> {
    /// Each particle's F'(rho) from its density: an error naming the first particle where it
    /// is not finite.
    fn embedding_derivatives(&mut self, state: &ParticleState<D>) -> Result<()> {
        let at = (state.step, state.time);
        let (embedding, masses) = (&self.embedding, &state.masses);
        per_particle(&state.density, &mut self.fp, |i, rho| {
            let found = || format!("density {rho} ({})", embedding.describe());
            particle_factor(Ok(()), embedding.derivative(masses[i], rho), "F'", i, found, at)
        })
    }
}

impl<const D: usize, F: Embedding, R: DensityFunction, P: PairPotential> Dynamics<D> for EamEngine<D, F, R, P> {
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()> {
        let start = std::time::Instant::now();
        self.compute_density(state)?;
        let start = self.clock.lap("density", start);
        let n = state.len();
        self.embedding_derivatives(state)?;
        let start = self.clock.lap("embedding", start);
        // The forces go straight into the accelerations, then a = F/m in place: no force
        // array of its own.
        rates.accelerations.resize(n, Vector::<D>::zeros());
        let masses = &state.masses;
        sum_pair_forces(
            &self.neighbourhood.list,
            &state.positions,
            force_scalar(&self.density, &self.pair, &self.fp, masses),
            &mut rates.accelerations,
        );
        let start = self.clock.lap("pair forces", start);
        if !self.addons.is_empty() {
            self.addons.compute(&self.neighbourhood.list, &state.positions, masses);
            for (f, g) in rates.accelerations.iter_mut().zip(self.addons.forces()) {
                *f += *g;
            }
            self.clock.lap("add-ons", start);
        }
        divide_by_masses(&mut rates.accelerations, masses);
        Ok(())
    }

    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation> {
        let potential_energy = self.energies(state);
        // The virial's pair force needs F' of this state's densities: computed again, since
        // a resumed run observes before its first step computes any rates.
        self.embedding_derivatives(state)?;
        self.virial.resize(state.len(), 0.0);
        pair_virial(
            &self.neighbourhood.list,
            &state.positions,
            force_scalar(&self.density, &self.pair, &self.fp, &state.masses),
            &mut self.virial,
        );
        let mut virial = ordered_sum(&self.virial);
        if !self.addons.is_empty() {
            virial += self.addons.virial();
        }
        Ok(Evaluation { potential_energy, virial })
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

/// The EAM engine driven by a setfl file.
pub type SetflEngine<const D: usize> = EamEngine<D, TabulatedEmbedding, TabulatedDensity, TabulatedPair>;

/// An EAM engine from a setfl file's tables, in `neighbourhood`.
pub fn setfl_engine<const D: usize>(
    setfl: &Setfl,
    source: &str,
    neighbourhood: Neighbourhood<D>,
) -> Result<SetflEngine<D>> {
    EamEngine::new(
        TabulatedEmbedding::from_setfl(setfl, source)?,
        TabulatedDensity::from_setfl(setfl)?,
        TabulatedPair::from_setfl(setfl)?,
        neighbourhood,
    )
}
