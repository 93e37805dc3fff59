//! The continuum engine's per-particle thermodynamics, gradient passes and main pair loop.
//!
//! The main pair loop is generic over `const` flags (viscous operator, conduction,
//! artificial viscosity, inert heat), chosen once per evaluation, so a term that is off costs
//! no pair work.

use isomorph_core::eos::{ThermalEos, particle_factor};
use isomorph_core::kernel::WeightFunction;
use isomorph_core::model::{ArtificialViscosity, Viscosity, ViscousOperator};
use isomorph_core::neighbour::NeighbourList;
use isomorph_core::pair_terms::{Matrix, PairSum, sum_pair_terms};
use isomorph_core::state::ParticleState;
use isomorph_core::{Result, Vector};
use std::ops::AddAssign;

use super::physics::ContinuumPhysics;

/// What the main pair loop accumulates per particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Terms<const D: usize> {
    pub(super) acceleration: Vector<D>,
    pub(super) energy_rate: f64,
    pub(super) virial: f64,
}

impl<const D: usize> AddAssign for Terms<D> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        self.acceleration += o.acceleration;
        self.energy_rate += o.energy_rate;
        self.virial += o.virial;
    }
}

impl<const D: usize> PairSum for Terms<D> {
    #[inline(always)]
    fn zero() -> Self {
        Self { acceleration: Vector::<D>::zeros(), energy_rate: 0.0, virial: 0.0 }
    }
}

/// Per-particle work arrays of one evaluation.
#[derive(Debug, Default)]
pub(super) struct Work<const D: usize> {
    pub(super) pressure_over_rho2: Vec<f64>,
    pub(super) temperature: Vec<f64>,
    pub(super) volume: Vec<f64>,
    pub(super) velocity_gradient: Vec<Matrix<D>>,
    pub(super) stress_over_rho2: Vec<Matrix<D>>,
    pub(super) temperature_gradient: Vec<Vector<D>>,
    pub(super) flux_over_rho2: Vec<Vector<D>>,
    /// Filled only when the artificial viscosity is on.
    pub(super) sound_speed: Vec<f64>,
    pub(super) terms: Vec<Terms<D>>,
}

/// The pair loop's coefficients of the optional terms (unused ones are ignored).
#[derive(Clone, Copy, Debug, Default)]
struct PairCoefficients {
    /// `2a`, `2b` of [`Viscosity::one_pass_weights`].
    one_pass: (f64, f64),
    /// `(alpha, beta, hs, epsilon hs^2)` of the artificial viscosity.
    artificial: (f64, f64, f64, f64),
}

/// Which viscous term the pair loop carries (a `const` parameter of it).
const VISCOUS_OFF: u8 = 0;
const VISCOUS_TWO_PASS: u8 = 1;
const VISCOUS_ONE_PASS: u8 = 2;

impl<const D: usize> Work<D> {
    pub(super) fn thermodynamics<E: ThermalEos>(
        &mut self,
        eos: &E,
        state: &ParticleState<D>,
        sound: bool,
    ) -> Result<()> {
        let n = state.len();
        self.pressure_over_rho2.resize(n, 0.0);
        self.temperature.resize(n, 0.0);
        self.volume.resize(n, 0.0);
        let at = (state.step, state.time);
        for i in 0..n {
            let rho = state.density[i];
            let e = state.specific_energy[i];
            let found = || format!("density {rho}, specific energy {e} ({})", eos.describe());
            let p =
                particle_factor(eos.check_state(rho, e), eos.pressure(rho, e) / (rho * rho), "P/rho^2", i, found, at)?;
            self.pressure_over_rho2[i] = p;
            self.temperature[i] = eos.temperature(rho, e);
            self.volume[i] = state.masses[i] / rho;
        }
        if sound {
            self.sound_speed.resize(n, 0.0);
            for (c, (&rho, &e)) in self.sound_speed.iter_mut().zip(state.density.iter().zip(&state.specific_energy)) {
                *c = eos.sound_speed_squared(rho, e).max(0.0).sqrt();
            }
        }
        Ok(())
    }

    pub(super) fn velocity_gradient<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
    ) {
        let n = state.len();
        self.velocity_gradient.resize(n, Matrix::<D>::zeros());
        self.stress_over_rho2.resize(n, Matrix::<D>::zeros());
        let (v, vol) = (&state.velocities, &self.volume);
        sum_pair_terms(
            list,
            &state.positions,
            |i, j, d, r2| {
                let g = *d * kernel.derivative_over_r_r2(r2);
                ((v[j] - v[i]) * vol[j]) * g.transpose()
            },
            &mut self.velocity_gradient,
        );
    }

    pub(super) fn viscous_stress_from_gradient(&mut self, state: &ParticleState<D>, viscosity: Viscosity) {
        self.stress_over_rho2.resize(state.len(), Matrix::<D>::zeros());
        let traceless = 2.0 / D as f64;
        for ((s, l), &rho) in self.stress_over_rho2.iter_mut().zip(&self.velocity_gradient).zip(&state.density) {
            let div = l.trace();
            let tau = (l + l.transpose() - Matrix::<D>::identity() * (traceless * div)) * viscosity.shear
                + Matrix::<D>::identity() * (viscosity.bulk * div);
            *s = tau / (rho * rho);
        }
    }

    pub(super) fn temperature_gradient<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
    ) {
        let n = state.len();
        self.temperature_gradient.resize(n, Vector::<D>::zeros());
        self.flux_over_rho2.resize(n, Vector::<D>::zeros());
        let (t, vol) = (&self.temperature, &self.volume);
        sum_pair_terms(
            list,
            &state.positions,
            |i, j, d, r2| *d * ((vol[j] * (t[j] - t[i])) * kernel.derivative_over_r_r2(r2)),
            &mut self.temperature_gradient,
        );
    }

    pub(super) fn heat_flux_from_gradient(&mut self, state: &ParticleState<D>, kappa: f64) {
        self.flux_over_rho2.resize(state.len(), Vector::<D>::zeros());
        for ((q, grad), &rho) in self.flux_over_rho2.iter_mut().zip(&self.temperature_gradient).zip(&state.density) {
            *q = *grad * (-kappa / (rho * rho));
        }
    }

    /// The main pair loop, monomorphised per combination of terms.
    fn pair_terms<const VISCOUS: u8, const HEAT: bool, const ARTIFICIAL: bool, const INERT: bool, K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        coefficients: PairCoefficients,
    ) {
        let (m, v, rho) = (&state.masses, &state.velocities, &state.density);
        let (p, s, q) = (&self.pressure_over_rho2, &self.stress_over_rho2, &self.flux_over_rho2);
        let c = &self.sound_speed;
        let (a2, b2) = coefficients.one_pass;
        let (alpha, beta, hs, eps_hs2) = coefficients.artificial;
        sum_pair_terms(
            list,
            &state.positions,
            |i, j, d, r2| {
                let w_over_r = kernel.derivative_over_r_r2(r2);
                let g = *d * w_over_r;
                let mj = m[j];
                let pp = p[i] + p[j];
                let mut acceleration = g * (-(mj * pp));
                if INERT {
                    // No energy equation: the density fixes e (the offsets are constant).
                    return Terms { acceleration, energy_rate: 0.0, virial: 0.5 * d.dot(&acceleration) };
                }
                let dv = v[i] - v[j];
                let mut energy_rate = 0.5 * (mj * pp) * dv.dot(&g);
                if VISCOUS == VISCOUS_TWO_PASS {
                    let sg = (s[i] + s[j]) * g;
                    acceleration += sg * mj;
                    energy_rate -= 0.5 * mj * dv.dot(&sg);
                }
                if VISCOUS == VISCOUS_ONE_PASS {
                    // K_ij = (2/(rho_i rho_j)) (w'/r) [a I + b e e] (<= 0): the pair's
                    // kinetic-energy loss m_i m_j v_ij.K.v_ij is shared equally as heat.
                    let weight = mj * w_over_r / (rho[i] * rho[j]);
                    let along = if r2 > 0.0 { dv.dot(d) / r2 } else { 0.0 };
                    acceleration += (dv * a2 + *d * (b2 * along)) * weight;
                    energy_rate -= 0.5 * weight * (a2 * dv.dot(&dv) + b2 * along * dv.dot(d));
                }
                if ARTIFICIAL {
                    let approach = dv.dot(d);
                    if approach < 0.0 {
                        let mu = hs * approach / (r2 + eps_hs2);
                        let pi = (-alpha * 0.5 * (c[i] + c[j]) * mu + beta * mu * mu) / (0.5 * (rho[i] + rho[j]));
                        acceleration -= g * (mj * pi);
                        energy_rate += 0.5 * mj * pi * dv.dot(&g);
                    }
                }
                if HEAT {
                    energy_rate -= mj * (q[i] + q[j]).dot(&g);
                }
                Terms { acceleration, energy_rate, virial: 0.5 * d.dot(&acceleration) }
            },
            &mut self.terms,
        );
    }
}

impl<const D: usize> Work<D> {
    /// Picks the monomorphised main loop once, outside the pair loop.
    pub(super) fn run_pair_terms<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        physics: &ContinuumPhysics<D>,
        inert: bool,
    ) {
        let mut coefficients = PairCoefficients::default();
        let viscous = match physics.viscosity {
            None => VISCOUS_OFF,
            Some(v) if v.operator == ViscousOperator::TwoPass => VISCOUS_TWO_PASS,
            Some(v) => {
                let (a, b) = v.one_pass_weights(D);
                coefficients.one_pass = (2.0 * a, 2.0 * b);
                VISCOUS_ONE_PASS
            }
        };
        if let Some(av) = physics.artificial_viscosity {
            let hs = ArtificialViscosity::smoothing_length(kernel.h());
            coefficients.artificial = (av.alpha, av.beta, hs, av.epsilon * hs * hs);
        }
        let heat = physics.conductivity.is_some();
        match viscous {
            VISCOUS_TWO_PASS => {
                self.pair_terms_heat::<VISCOUS_TWO_PASS, K>(kernel, list, state, heat, coefficients, physics, false)
            }
            VISCOUS_ONE_PASS => {
                self.pair_terms_heat::<VISCOUS_ONE_PASS, K>(kernel, list, state, heat, coefficients, physics, false)
            }
            _ => self.pair_terms_heat::<VISCOUS_OFF, K>(kernel, list, state, heat, coefficients, physics, inert),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn pair_terms_heat<const VISCOUS: u8, K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        heat: bool,
        coefficients: PairCoefficients,
        physics: &ContinuumPhysics<D>,
        inert: bool,
    ) {
        match (heat, physics.artificial_viscosity.is_some()) {
            (false, false) if inert => {
                self.pair_terms::<VISCOUS, false, false, true, K>(kernel, list, state, coefficients)
            }
            (false, false) => self.pair_terms::<VISCOUS, false, false, false, K>(kernel, list, state, coefficients),
            (true, false) => self.pair_terms::<VISCOUS, true, false, false, K>(kernel, list, state, coefficients),
            (false, true) => self.pair_terms::<VISCOUS, false, true, false, K>(kernel, list, state, coefficients),
            (true, true) => self.pair_terms::<VISCOUS, true, true, false, K>(kernel, list, state, coefficients),
        }
    }
}
