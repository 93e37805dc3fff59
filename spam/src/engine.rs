//! The SPAM engine: smooth-particle density by summation and the symmetric equation of
//! motion `dv_i/dt = -sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) grad_i w_ij`.

use isomorph_core::Result;
use isomorph_core::addons::AddOns;
use isomorph_core::eos::{EquationOfState, particle_factor, per_particle};
use isomorph_core::integrator::{Dynamics, Evaluation, Rates, TermClock};
use isomorph_core::kernel::WeightFunction;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::pairs::{density_sum, divide_by_masses, ordered_sum, pair_virial, sum_pair_forces};
use isomorph_core::state::ParticleState;

/// Smooth-particle applied mechanics for a barotropic fluid, optionally with the shared
/// Hamiltonian [`AddOns`] (core potential, density-gradient energy): their forces are added
/// to the accelerations divided by each particle's mass, their energy to the internal energy.
#[derive(Debug)]
pub struct SpamEngine<const D: usize, E: EquationOfState, K: WeightFunction> {
    eos: E,
    kernel: K,
    neighbourhood: Neighbourhood<D>,
    addons: AddOns<D, K>,
    /// `P_i / rho_i^2`, the per-particle factor of the pair term.
    pressure_over_rho2: Vec<f64>,
    virial: Vec<f64>,
    clock: TermClock,
}

impl<const D: usize, E: EquationOfState, K: WeightFunction> SpamEngine<D, E, K> {
    /// An engine for `eos` with `kernel` in `neighbourhood`.
    pub fn new(eos: E, kernel: K, neighbourhood: Neighbourhood<D>) -> Result<Self> {
        eos.validate()?;
        neighbourhood.require_range(kernel.h(), "the kernel support")?;
        Ok(Self {
            eos,
            kernel,
            neighbourhood,
            addons: AddOns::none(),
            pressure_over_rho2: Vec::new(),
            virial: Vec::new(),
            clock: TermClock::default(),
        })
    }

    /// The engine with Hamiltonian add-ons (the neighbour cutoff must cover their range).
    pub fn with_addons(mut self, addons: AddOns<D, K>) -> Result<Self> {
        self.neighbourhood.require_range(addons.range(), "the add-ons' range")?;
        self.addons = addons;
        Ok(self)
    }

    /// The Hamiltonian add-ons.
    pub fn addons(&self) -> &AddOns<D, K> {
        &self.addons
    }

    /// A description for reports.
    pub fn describe(&self) -> String {
        let mut text = format!("SPAM, {}, kernel support h = {}", self.eos.describe(), self.kernel.h());
        let addons = self.addons.describe();
        if !addons.is_empty() {
            text.push_str(", ");
            text.push_str(&addons);
        }
        text
    }

    /// The equation of state.
    pub fn eos(&self) -> &E {
        &self.eos
    }

    /// The kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    /// The box and neighbour list.
    pub fn neighbourhood(&self) -> &Neighbourhood<D> {
        &self.neighbourhood
    }

    /// `rho_i = sum_j m_j w(r_ij)`, self term included, written to `state.density`.
    pub fn compute_density(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.neighbourhood.prepare(state)?;
        density_sum(&self.neighbourhood.list, &state.positions, &state.masses, &self.kernel, &mut state.density);
        Ok(())
    }
}

/// The pair force over distance m_i m_j (P_i/rho_i^2 + P_j/rho_j^2)(-w'/r), then a = F/m_i:
/// the seed's m_J du_J/dt = -sum m_J m_K [(P/rho^2)_J + (P/rho^2)_K] grad w. The scalar is
/// symmetric in i and j, as a half list needs, and it is the same arithmetic as the MD pair
/// force m_i m_j (-w'/r) when P/rho^2 = 1/2, which is what keeps the Lucy twin bitwise. The
/// step's forces and the sampled virial both sum it; `factor` holds each particle's P/rho^2.
fn pressure_force_scalar<'a, K: WeightFunction>(
    kernel: &'a K,
    factor: &'a [f64],
    masses: &'a [f64],
) -> impl Fn(usize, usize, f64) -> f64 + Sync + 'a {
    move |i, j, r2| -((masses[i] * masses[j]) * (factor[i] + factor[j])) * kernel.derivative_over_r_r2(r2)
}

impl<const D: usize, E: EquationOfState, K: WeightFunction> SpamEngine<D, E, K> {
    /// Each particle's P/rho^2 from its density: an error naming the first particle whose
    /// density the equation of state does not cover.
    fn pressure_factors(&mut self, state: &ParticleState<D>) -> Result<()> {
        let at = (state.step, state.time);
        let eos = &self.eos;
        per_particle(&state.density, &mut self.pressure_over_rho2, |i, rho| {
            let found = || format!("density {rho} ({})", eos.describe());
            particle_factor(eos.check_density(rho), eos.pressure_over_rho2(rho), "P/rho^2", i, found, at)
        })
    }
}

impl<const D: usize, E: EquationOfState, K: WeightFunction> Dynamics<D> for SpamEngine<D, E, K> {
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()> {
        let start = std::time::Instant::now();
        let n = state.len();
        state.density.resize(n, 0.0);
        self.compute_density(state)?;
        let start = self.clock.lap("density", start);
        self.pressure_factors(state)?;
        let start = self.clock.lap("equation of state", start);
        let masses = &state.masses;
        sum_pair_forces(
            &self.neighbourhood.list,
            &state.positions,
            pressure_force_scalar(&self.kernel, &self.pressure_over_rho2, masses),
            &mut rates.accelerations,
        );
        divide_by_masses(&mut rates.accelerations, masses);
        let start = self.clock.lap("pressure forces", start);
        if !self.addons.is_empty() {
            self.addons.compute(&self.neighbourhood.list, &state.positions, masses);
            for ((a, f), m) in rates.accelerations.iter_mut().zip(self.addons.forces()).zip(masses) {
                *a += *f / *m;
            }
            self.clock.lap("add-ons", start);
        }
        Ok(())
    }

    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation> {
        // The virial's pair force needs P/rho^2 of this state's densities: computed again,
        // since a resumed run observes before its first step computes any rates.
        self.pressure_factors(state)?;
        for (e, &rho) in state.specific_energy.iter_mut().zip(&state.density) {
            *e = self.eos.specific_energy(rho);
        }
        let internal: Vec<f64> = state.specific_energy.iter().zip(&state.masses).map(|(e, m)| m * e).collect();
        self.virial.resize(state.len(), 0.0);
        pair_virial(
            &self.neighbourhood.list,
            &state.positions,
            pressure_force_scalar(&self.kernel, &self.pressure_over_rho2, &state.masses),
            &mut self.virial,
        );
        let virial = &self.virial;
        let mut evaluation = Evaluation { potential_energy: ordered_sum(&internal), virial: ordered_sum(virial) };
        if !self.addons.is_empty() {
            evaluation.potential_energy +=
                self.addons.energy(&self.neighbourhood.list, &state.positions, &state.masses);
            evaluation.virial += self.addons.virial();
        }
        Ok(evaluation)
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
