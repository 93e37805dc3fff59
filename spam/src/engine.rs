//! The SPAM engine: smooth-particle density by summation and the symmetric equation of
//! motion `dv_i/dt = -sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) grad_i w_ij`.

use crate::eos::EquationOfState;
use isomorph_core::integrator::{Dynamics, Evaluation, Rates};
use isomorph_core::kernel::WeightFunction;
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::pairs::{ordered_sum, sum_pair_scalars, sum_pair_vectors};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};

/// Smooth-particle applied mechanics for a barotropic fluid.
#[derive(Debug)]
pub struct SpamEngine<const D: usize, E: EquationOfState, K: WeightFunction> {
    eos: E,
    kernel: K,
    neighbourhood: Neighbourhood<D>,
    /// `P_i / rho_i^2`, the per-particle factor of the pair term.
    pressure_over_rho2: Vec<f64>,
    virial: Vec<f64>,
}

impl<const D: usize, E: EquationOfState, K: WeightFunction> SpamEngine<D, E, K> {
    /// An engine for `eos` with `kernel` in `neighbourhood`.
    pub fn new(eos: E, kernel: K, neighbourhood: Neighbourhood<D>) -> Result<Self> {
        eos.validate()?;
        if neighbourhood.list.cutoff() < kernel.support() {
            return Err(CoreError::invalid(
                "neighbour cutoff",
                format!("at least the kernel support {}, got {}", kernel.support(), neighbourhood.list.cutoff()),
            ));
        }
        Ok(Self { eos, kernel, neighbourhood, pressure_over_rho2: Vec::new(), virial: Vec::new() })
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
        let masses = &state.masses;
        let kernel = &self.kernel;
        sum_pair_scalars(
            &self.neighbourhood.list,
            &state.positions,
            |_, j, r2| masses[j] * kernel.value_r2(r2),
            &mut state.density,
        );
        let w0 = kernel.value(0.0);
        for (rho, m) in state.density.iter_mut().zip(masses) {
            *rho += m * w0;
        }
        Ok(())
    }
}

impl<const D: usize, E: EquationOfState, K: WeightFunction> Dynamics<D> for SpamEngine<D, E, K> {
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()> {
        let n = state.len();
        state.density.resize(n, 0.0);
        self.compute_density(state)?;
        self.pressure_over_rho2.resize(n, 0.0);
        for (i, (a, &rho)) in self.pressure_over_rho2.iter_mut().zip(&state.density).enumerate() {
            let p = self.eos.pressure(rho);
            *a = p / (rho * rho);
            if !a.is_finite() {
                return Err(CoreError::Unstable {
                    step: state.step,
                    time: state.time,
                    reason: format!(
                        "particle {i}: density {rho} gives pressure {p} from {}; the state has left the equation of state's range",
                        self.eos.describe()
                    ),
                });
            }
        }
        self.virial.resize(n, 0.0);
        let masses = &state.masses;
        let kernel = &self.kernel;
        let factor = &self.pressure_over_rho2;
        if self.neighbourhood.list.kind() == ListKind::Half {
            // A half list applies one pair scalar to both particles (with opposite signs), so
            // the scalar must be symmetric in i and j: use the pair force
            // m_i m_j (P_i/rho_i^2 + P_j/rho_j^2) (-w'/r) and divide by m_i afterwards. (The
            // acceleration form m_j (...) below is only right for i, not for j, when masses
            // differ.) The virial is brought back to the acceleration units of the full-list
            // path, which `observe` weights by mass.
            sum_pair_vectors(
                &self.neighbourhood.list,
                &state.positions,
                |i, j, r2| -((masses[i] * masses[j]) * (factor[i] + factor[j])) * kernel.derivative_over_r_r2(r2),
                &mut rates.accelerations,
                &mut self.virial,
            );
            for ((a, v), m) in rates.accelerations.iter_mut().zip(self.virial.iter_mut()).zip(masses) {
                *a /= *m;
                *v /= *m;
            }
        } else {
            sum_pair_vectors(
                &self.neighbourhood.list,
                &state.positions,
                |i, j, r2| -(masses[j] * (factor[i] + factor[j])) * kernel.derivative_over_r_r2(r2),
                &mut rates.accelerations,
                &mut self.virial,
            );
        }
        Ok(())
    }

    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation> {
        for (e, &rho) in state.specific_energy.iter_mut().zip(&state.density) {
            *e = self.eos.specific_energy(rho);
        }
        let internal: Vec<f64> = state.specific_energy.iter().zip(&state.masses).map(|(e, m)| m * e).collect();
        // The loop's virial is in accelerations; the mechanical (force) virial weights it
        // by each particle's mass, the virial of the MD twin.
        let virial: Vec<f64> = self.virial.iter().zip(&state.masses).map(|(v, m)| v * m).collect();
        Ok(Evaluation { potential_energy: ordered_sum(&internal), virial: ordered_sum(&virial) })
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
