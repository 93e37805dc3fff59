//! The continuum engine's per-particle thermodynamics, gradient passes and main pair loop.
//!
//! The main pair loop is generic over `const` flags (viscous operator, conduction,
//! artificial viscosity, inert heat), chosen once per evaluation, so a term that is off costs
//! no pair work.

use isomorph_core::eos::{ThermalEos, particle_factor};
use isomorph_core::kernel::WeightFunction;
use isomorph_core::model::{ArtificialViscosity, Viscosity, ViscousOperator};
use isomorph_core::neighbour::{ListKind, NeighbourList};
use isomorph_core::pair_terms::{Matrix, PairSum, PairTerm, sum_pair_term, sum_pair_terms};
use isomorph_core::state::ParticleState;
use isomorph_core::{Result, Vector};
use std::ops::AddAssign;

use super::physics::{ContinuumPhysics, PressureForce};

/// What the main pair loop accumulates per particle: only what the integrator needs (the
/// virial, an observable, has a pass of its own, [`Work::run_pair_virial`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Terms<const D: usize> {
    pub(super) acceleration: Vector<D>,
    pub(super) energy_rate: f64,
}

impl<const D: usize> AddAssign for Terms<D> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        self.acceleration += o.acceleration;
        self.energy_rate += o.energy_rate;
    }
}

impl<const D: usize> PairSum for Terms<D> {
    #[inline(always)]
    fn zero() -> Self {
        Self { acceleration: Vector::<D>::zeros(), energy_rate: 0.0 }
    }
}

/// The velocity and temperature gradients one fused pass gathers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct TransportGradients<const D: usize> {
    velocity: Matrix<D>,
    temperature: Vector<D>,
}

impl<const D: usize> AddAssign for TransportGradients<D> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        self.velocity += o.velocity;
        self.temperature += o.temperature;
    }
}

impl<const D: usize> PairSum for TransportGradients<D> {
    #[inline(always)]
    fn zero() -> Self {
        Self { velocity: Matrix::<D>::zeros(), temperature: Vector::<D>::zeros() }
    }
}

/// `(m_j/rho_j) (v_j - v_i) (x) grad_i w_ij`, one entry of `(grad v)_i`.
#[inline(always)]
fn velocity_gradient_term<const D: usize>(
    v: &[Vector<D>],
    vol: &[f64],
    i: usize,
    j: usize,
    d: &Vector<D>,
    w_over_r: f64,
) -> Matrix<D> {
    let g = *d * w_over_r;
    ((v[j] - v[i]) * vol[j]) * g.transpose()
}

/// `(m_j/rho_j) (T_j - T_i) grad_i w_ij`, one entry of `(grad T)_i`.
#[inline(always)]
fn temperature_gradient_term<const D: usize>(
    t: &[f64],
    vol: &[f64],
    i: usize,
    j: usize,
    d: &Vector<D>,
    w_over_r: f64,
) -> Vector<D> {
    *d * ((vol[j] * (t[j] - t[i])) * w_over_r)
}

/// How many rows of a pair sum over `list` (of `total` particles) to run when only the first
/// `wanted` are used: with wall images, the reals' rows alone (an image's density, gradients
/// and terms are its source's, mirrored, or unused). A full list's rows are independent, so
/// skipping the images' leaves every real row's bits as they were; a half list scatters each
/// pair into both rows, so it runs them all.
#[inline]
pub(super) fn summed_rows<const D: usize>(list: &NeighbourList<D>, wanted: usize, total: usize) -> usize {
    if list.kind() == ListKind::Full { wanted.min(total) } else { total }
}

/// Per-particle work arrays of one evaluation.
#[derive(Debug, Default)]
pub(super) struct Work<const D: usize> {
    pub(super) pressure_over_rho2: Vec<f64>,
    /// Filled only for the difference form of the pressure force: `P_i`, and the inverse of
    /// the gradient-correction matrix `B_i = sum_j V_j (x_j - x_i) (x) grad_i w_ij`.
    pub(super) pressure: Vec<f64>,
    pub(super) gradient_correction: Vec<Matrix<D>>,
    pub(super) temperature: Vec<f64>,
    pub(super) volume: Vec<f64>,
    pub(super) velocity_gradient: Vec<Matrix<D>>,
    pub(super) stress_over_rho2: Vec<Matrix<D>>,
    pub(super) temperature_gradient: Vec<Vector<D>>,
    pub(super) flux_over_rho2: Vec<Vector<D>>,
    /// The fused gradient pass's output (both two-pass operators on).
    transport: Vec<TransportGradients<D>>,
    /// Filled only when the artificial viscosity is on.
    pub(super) sound_speed: Vec<f64>,
    pub(super) terms: Vec<Terms<D>>,
    /// The per-particle virial `(1/2) sum_j d_ij . a_ij` of the last evaluation's pair terms
    /// (for a full list with wall images, the reals' rows only).
    pub(super) virial: Vec<f64>,
    /// The velocities the last evaluation's pair terms read, kept for its virial when the
    /// acceleration depends on them (the one-pass and the artificial viscosity).
    rate_velocities: Vec<Vector<D>>,
    /// The main pair loop's per-particle inputs side by side, for the half-list pairs of
    /// Hoover's symmetric form with an energy equation (see [`Node`]).
    nodes: Vec<Node<D>>,
    /// Tests: sum every pair term end by end through a closure, as before the half-list
    /// pairs were evaluated once for both ends (the reference those must match bit for bit).
    #[cfg(test)]
    per_end: bool,
}

/// What the main pair loop reads of the particles (a state's, or a copy's with wall images).
#[derive(Clone, Copy, Debug)]
pub(super) struct Cloud<'s, const D: usize> {
    pub(super) positions: &'s [Vector<D>],
    pub(super) velocities: &'s [Vector<D>],
    pub(super) masses: &'s [f64],
    pub(super) density: &'s [f64],
}

impl<'s, const D: usize> Cloud<'s, D> {
    pub(super) fn of(state: &'s ParticleState<D>) -> Self {
        Self {
            positions: &state.positions,
            velocities: &state.velocities,
            masses: &state.masses,
            density: &state.density,
        }
    }
}

/// One particle's inputs to a half-list pair of the symmetric form, side by side: a
/// neighbour's values come in one or two cache lines and one bounds check instead of one of
/// each per array. The same values as the separate arrays, so the same bits.
#[derive(Clone, Copy, Debug)]
struct Node<const D: usize> {
    v: Vector<D>,
    m: f64,
    /// `P/rho^2`.
    p: f64,
    /// `tau/rho^2` (zero when the two-pass viscosity is off).
    s: Matrix<D>,
    /// `Q/rho^2` (zero when the two-pass conduction is off).
    q: Vector<D>,
}

/// The pair loop's coefficients of the optional terms (unused ones are ignored).
#[derive(Clone, Copy, Debug, Default)]
struct PairCoefficients {
    /// `2a`, `2b` of [`Viscosity::one_pass_weights`].
    one_pass: (f64, f64),
    /// `(alpha, beta, hs, epsilon hs^2)` of the artificial viscosity.
    artificial: (f64, f64, f64, f64),
    /// `2 kappa` of the one-pass conduction.
    one_pass_conduction: f64,
}

/// Which viscous term the pair loop carries (a `const` parameter of it).
const VISCOUS_OFF: u8 = 0;
const VISCOUS_TWO_PASS: u8 = 1;
const VISCOUS_ONE_PASS: u8 = 2;

/// Which conduction term the pair loop carries (a `const` parameter of it).
const HEAT_OFF: u8 = 0;
const HEAT_TWO_PASS: u8 = 1;
const HEAT_ONE_PASS: u8 = 2;

impl<const D: usize> Work<D> {
    pub(super) fn thermodynamics<E: ThermalEos>(
        &mut self,
        eos: &E,
        state: &ParticleState<D>,
        sound: bool,
        pressure: PressureForce,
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
        if pressure == PressureForce::Difference {
            self.pressure.resize(n, 0.0);
            for ((p, &f), &rho) in self.pressure.iter_mut().zip(&self.pressure_over_rho2).zip(&state.density) {
                *p = f * rho * rho;
            }
        }
        if sound {
            self.sound_speed.resize(n, 0.0);
            for (c, (&rho, &e)) in self.sound_speed.iter_mut().zip(state.density.iter().zip(&state.specific_energy)) {
                *c = eos.sound_speed_squared(rho, e).max(0.0).sqrt();
            }
        }
        Ok(())
    }

    /// `(grad v)_i` for the first `rows` particles (see [`summed_rows`]; the rest, wall
    /// images, get their sources' mirrored gradients afterwards).
    pub(super) fn velocity_gradient<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        rows: usize,
    ) {
        let n = state.len();
        self.velocity_gradient.resize(n, Matrix::<D>::zeros());
        self.stress_over_rho2.resize(n, Matrix::<D>::zeros());
        let (v, vol) = (&state.velocities, &self.volume);
        sum_pair_terms(
            list,
            &state.positions,
            |i, j, d, r2| velocity_gradient_term(v, vol, i, j, d, kernel.derivative_over_r_r2(r2)),
            &mut self.velocity_gradient[..summed_rows(list, rows, n)],
        );
    }

    /// `(grad v)_i` and `(grad T)_i` in one pass over the list (both two-pass operators on):
    /// each is summed in the same order with the same arithmetic as by
    /// [`velocity_gradient`](Self::velocity_gradient) and
    /// [`temperature_gradient`](Self::temperature_gradient), so the bits are theirs, for one
    /// gather of the neighbours and one `w'/r` per entry instead of two.
    pub(super) fn transport_gradients<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        rows: usize,
    ) {
        let n = state.len();
        self.velocity_gradient.resize(n, Matrix::<D>::zeros());
        self.stress_over_rho2.resize(n, Matrix::<D>::zeros());
        self.temperature_gradient.resize(n, Vector::<D>::zeros());
        self.flux_over_rho2.resize(n, Vector::<D>::zeros());
        self.transport.resize(n, TransportGradients::zero());
        let transport = Transport { kernel, v: &state.velocities, t: &self.temperature, vol: &self.volume };
        let rows = summed_rows(list, rows, n);
        #[cfg(test)]
        if self.per_end {
            let term = |i, j, d: &Vector<D>, r2| transport.term(i, j, d, r2);
            sum_pair_terms(list, &state.positions, term, &mut self.transport[..rows]);
        } else {
            sum_pair_term(list, &state.positions, &transport, &mut self.transport[..rows]);
        }
        #[cfg(not(test))]
        sum_pair_term(list, &state.positions, &transport, &mut self.transport[..rows]);
        for ((l, g), both) in
            self.velocity_gradient.iter_mut().zip(self.temperature_gradient.iter_mut()).zip(&self.transport[..rows])
        {
            *l = both.velocity;
            *g = both.temperature;
        }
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

    /// `(grad T)_i` for the first `rows` particles (as [`velocity_gradient`](Self::velocity_gradient)).
    pub(super) fn temperature_gradient<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        rows: usize,
    ) {
        let n = state.len();
        self.temperature_gradient.resize(n, Vector::<D>::zeros());
        self.flux_over_rho2.resize(n, Vector::<D>::zeros());
        let (t, vol) = (&self.temperature, &self.volume);
        sum_pair_terms(
            list,
            &state.positions,
            |i, j, d, r2| temperature_gradient_term(t, vol, i, j, d, kernel.derivative_over_r_r2(r2)),
            &mut self.temperature_gradient[..summed_rows(list, rows, n)],
        );
    }

    pub(super) fn heat_flux_from_gradient(&mut self, state: &ParticleState<D>, kappa: f64) {
        self.flux_over_rho2.resize(state.len(), Vector::<D>::zeros());
        for ((q, grad), &rho) in self.flux_over_rho2.iter_mut().zip(&self.temperature_gradient).zip(&state.density) {
            *q = *grad * (-kappa / (rho * rho));
        }
    }

    /// `B_i^-1` with `B_i = sum_j V_j (x_j - x_i) (x) grad_i w_ij` for the first `reals`
    /// particles (the identity for the rest, wall images, whose rows are not used): the SPH
    /// gradient times `B_i^-1` is exact for linear fields on any arrangement (Randles and
    /// Libersky 1996; Bonet and Lok 1999). Where `B_i` is nearly singular (a particle with
    /// neighbours on one line, or none) it is left uncorrected.
    pub(super) fn gradient_correction<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        reals: usize,
    ) {
        let n = state.len();
        self.gradient_correction.resize(n, Matrix::<D>::zeros());
        let vol = &self.volume;
        sum_pair_terms(
            list,
            &state.positions,
            |_, j, d, r2| (*d * (-vol[j])) * (*d * kernel.derivative_over_r_r2(r2)).transpose(),
            &mut self.gradient_correction[..summed_rows(list, reals, n)],
        );
        for (i, b) in self.gradient_correction.iter_mut().enumerate() {
            *b = if i < reals {
                well_conditioned_inverse(b).unwrap_or_else(Matrix::<D>::identity)
            } else {
                Matrix::<D>::identity()
            };
        }
    }

    /// The main pair loop, monomorphised per combination of terms: the accelerations and
    /// energy rates of `cloud` into `terms`, or (`virial`) the per-particle virial of the last
    /// such pass into `virial` (see [`run_pair_virial`](Self::run_pair_virial)).
    #[allow(clippy::too_many_arguments)]
    fn pair_terms<
        const VISCOUS: u8,
        const HEAT: u8,
        const ARTIFICIAL: bool,
        const INERT: bool,
        const DIFFERENCE: bool,
        K: WeightFunction,
    >(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        cloud: Cloud<'_, D>,
        coefficients: PairCoefficients,
        rows: usize,
        virial: bool,
    ) {
        let n = cloud.positions.len();
        let rows = summed_rows(list, rows, n);
        let (a2, b2) = coefficients.one_pass;
        let (alpha, beta, hs, eps_hs2) = coefficients.artificial;
        // Only the one-pass viscosity and the artificial viscosity put v_i - v_j into the
        // acceleration: the virial pass reads the velocities the rates were evaluated at (the
        // integrator has moved the state's on since).
        let velocity_forces = VISCOUS == VISCOUS_ONE_PASS || ARTIFICIAL;
        if !virial {
            let packed =
                list.kind() == ListKind::Half && Pair::<D, K>::symmetric::<VISCOUS, HEAT, ARTIFICIAL, DIFFERENCE>();
            self.nodes.clear();
            if packed && !INERT {
                let (s, q) = (&self.stress_over_rho2, &self.flux_over_rho2);
                self.nodes.extend((0..n).map(|k| Node {
                    v: cloud.velocities[k],
                    m: cloud.masses[k],
                    p: self.pressure_over_rho2[k],
                    s: if VISCOUS == VISCOUS_TWO_PASS { s[k] } else { Matrix::<D>::zeros() },
                    q: if HEAT == HEAT_TWO_PASS { q[k] } else { Vector::<D>::zeros() },
                }));
            }
            if velocity_forces {
                self.rate_velocities.clear();
                self.rate_velocities.extend_from_slice(cloud.velocities);
            }
        }
        let v = if virial && velocity_forces { &self.rate_velocities[..] } else { cloud.velocities };
        let pair = Pair {
            kernel,
            nodes: &self.nodes,
            m: cloud.masses,
            v,
            rho: cloud.density,
            p: &self.pressure_over_rho2,
            s: &self.stress_over_rho2,
            q: &self.flux_over_rho2,
            c: &self.sound_speed,
            pressure: &self.pressure,
            correction: &self.gradient_correction,
            temperature: &self.temperature,
            a2,
            b2,
            alpha,
            beta,
            hs,
            eps_hs2,
            kappa2: coefficients.one_pass_conduction,
        };
        // A type rather than a closure: the compiler left a closure's body as a call per
        // entry (about a third of the loop's time went to the call).
        let flagged = Flagged::<'_, '_, D, K, VISCOUS, HEAT, ARTIFICIAL, INERT, DIFFERENCE>(&pair);
        if virial {
            self.virial.resize(n, 0.0);
            let of = VirialOf(&flagged);
            #[cfg(test)]
            if self.per_end {
                let term = |i, j, d: &Vector<D>, r2| of.term(i, j, d, r2);
                sum_pair_terms(list, cloud.positions, term, &mut self.virial[..rows]);
                return;
            }
            sum_pair_term(list, cloud.positions, &of, &mut self.virial[..rows]);
            return;
        }
        #[cfg(test)]
        if self.per_end {
            let term = |i, j, d: &Vector<D>, r2| flagged.term(i, j, d, r2);
            sum_pair_terms(list, cloud.positions, term, &mut self.terms[..rows]);
            return;
        }
        sum_pair_term(list, cloud.positions, &flagged, &mut self.terms[..rows]);
    }
}

/// The virial `(1/2) d . a_ij` of each end of a main pair term (`d = x_i - x_j`, `a_ij` the
/// term's acceleration), as [`PairTerm`]: summed in the rows' order, the bits the main loop
/// gave when it summed the virial beside the accelerations (each end's acceleration is the
/// same arithmetic on the same values, and the dot is the one it took). What only the
/// energy rate needs is left for the compiler to drop.
struct VirialOf<'f, P>(&'f P);

impl<const D: usize, P: PairTerm<D, Value = Terms<D>>> PairTerm<D> for VirialOf<'_, P> {
    type Value = f64;

    #[inline(always)]
    fn term(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> f64 {
        0.5 * d.dot(&self.0.term(i, j, d, r2).acceleration)
    }

    #[inline(always)]
    fn both(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> (f64, f64) {
        let (to_i, to_j) = self.0.both(i, j, d, r2);
        (0.5 * d.dot(&to_i.acceleration), 0.5 * (-d).dot(&to_j.acceleration))
    }

    #[inline(always)]
    fn radial(&self, r2: f64) -> f64 {
        self.0.radial(r2)
    }

    #[inline(always)]
    fn both_radial(&self, i: usize, j: usize, d: &Vector<D>, r2: f64, radial: f64) -> (f64, f64) {
        let (to_i, to_j) = self.0.both_radial(i, j, d, r2, radial);
        (0.5 * d.dot(&to_i.acceleration), 0.5 * (-d).dot(&to_j.acceleration))
    }
}

/// What the fused gradient pass reads.
struct Transport<'a, const D: usize, K> {
    kernel: &'a K,
    v: &'a [Vector<D>],
    t: &'a [f64],
    vol: &'a [f64],
}

impl<const D: usize, K: WeightFunction> Transport<'_, D, K> {
    #[inline(always)]
    fn with_kernel(&self, i: usize, j: usize, d: &Vector<D>, w_over_r: f64) -> TransportGradients<D> {
        TransportGradients {
            velocity: velocity_gradient_term(self.v, self.vol, i, j, d, w_over_r),
            temperature: temperature_gradient_term(self.t, self.vol, i, j, d, w_over_r),
        }
    }
}

impl<const D: usize, K: WeightFunction> PairTerm<D> for Transport<'_, D, K> {
    type Value = TransportGradients<D>;

    #[inline(always)]
    fn term(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> TransportGradients<D> {
        self.with_kernel(i, j, d, self.kernel.derivative_over_r_r2(r2))
    }

    /// One `w'/r` for both ends.
    #[inline(always)]
    fn both(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> (TransportGradients<D>, TransportGradients<D>) {
        self.both_radial(i, j, d, r2, self.radial(r2))
    }

    #[inline(always)]
    fn radial(&self, r2: f64) -> f64 {
        self.kernel.derivative_over_r_r2(r2)
    }

    #[inline(always)]
    fn both_radial(
        &self,
        i: usize,
        j: usize,
        d: &Vector<D>,
        _r2: f64,
        w_over_r: f64,
    ) -> (TransportGradients<D>, TransportGradients<D>) {
        (self.with_kernel(i, j, d, w_over_r), self.with_kernel(j, i, &(-d), w_over_r))
    }
}

/// The main pair term with its `const` flags, as a [`PairTerm`].
struct Flagged<
    'p,
    'a,
    const D: usize,
    K,
    const VISCOUS: u8,
    const HEAT: u8,
    const ARTIFICIAL: bool,
    const INERT: bool,
    const DIFFERENCE: bool,
>(&'p Pair<'a, D, K>);

impl<
    const D: usize,
    K: WeightFunction,
    const VISCOUS: u8,
    const HEAT: u8,
    const ARTIFICIAL: bool,
    const INERT: bool,
    const DIFFERENCE: bool,
> PairTerm<D> for Flagged<'_, '_, D, K, VISCOUS, HEAT, ARTIFICIAL, INERT, DIFFERENCE>
{
    type Value = Terms<D>;

    #[inline(always)]
    fn term(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> Terms<D> {
        let w_over_r = self.0.kernel.derivative_over_r_r2(r2);
        self.0.term::<VISCOUS, HEAT, ARTIFICIAL, INERT, DIFFERENCE>(i, j, d, r2, w_over_r)
    }

    /// One `w'/r` for both ends; for Hoover's symmetric form with the two-pass terms (or
    /// none) the pair's common factors too, each end's value still the bits of
    /// [`term`](PairTerm::term) (see [`Pair::both_symmetric`]).
    #[inline(always)]
    fn both(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> (Terms<D>, Terms<D>) {
        self.both_radial(i, j, d, r2, self.radial(r2))
    }

    #[inline(always)]
    fn radial(&self, r2: f64) -> f64 {
        self.0.kernel.derivative_over_r_r2(r2)
    }

    #[inline(always)]
    fn both_radial(&self, i: usize, j: usize, d: &Vector<D>, r2: f64, w_over_r: f64) -> (Terms<D>, Terms<D>) {
        if Pair::<D, K>::symmetric::<VISCOUS, HEAT, ARTIFICIAL, DIFFERENCE>() {
            return self.0.both_symmetric::<VISCOUS, HEAT, INERT>(i, j, d, w_over_r);
        }
        (
            self.0.term::<VISCOUS, HEAT, ARTIFICIAL, INERT, DIFFERENCE>(i, j, d, r2, w_over_r),
            self.0.term::<VISCOUS, HEAT, ARTIFICIAL, INERT, DIFFERENCE>(j, i, &(-d), r2, w_over_r),
        )
    }
}

/// What the main pair loop reads: the state, the per-particle work arrays and the terms'
/// coefficients.
struct Pair<'a, const D: usize, K> {
    kernel: &'a K,
    /// Filled for the half-list pairs of [`Pair::both_symmetric`] with an energy equation.
    nodes: &'a [Node<D>],
    m: &'a [f64],
    v: &'a [Vector<D>],
    rho: &'a [f64],
    p: &'a [f64],
    s: &'a [Matrix<D>],
    q: &'a [Vector<D>],
    c: &'a [f64],
    pressure: &'a [f64],
    correction: &'a [Matrix<D>],
    temperature: &'a [f64],
    a2: f64,
    b2: f64,
    alpha: f64,
    beta: f64,
    hs: f64,
    eps_hs2: f64,
    kappa2: f64,
}

impl<const D: usize, K: WeightFunction> Pair<'_, D, K> {
    /// The contribution of `j` to `i`'s terms (`d = x_i - x_j`, `r2 = |d|^2`, `w_over_r` the
    /// kernel's `w'(r)/r` at `r2`).
    #[inline(always)]
    fn term<const VISCOUS: u8, const HEAT: u8, const ARTIFICIAL: bool, const INERT: bool, const DIFFERENCE: bool>(
        &self,
        i: usize,
        j: usize,
        d: &Vector<D>,
        r2: f64,
        w_over_r: f64,
    ) -> Terms<D> {
        let Self { m, v, rho, p, s, q, c, pressure, correction, temperature, .. } = *self;
        let (a2, b2, alpha, beta, hs, eps_hs2, kappa2) =
            (self.a2, self.b2, self.alpha, self.beta, self.hs, self.eps_hs2, self.kappa2);
        let g = *d * w_over_r;
        let mj = m[j];
        let pp = p[i] + p[j];
        let mut acceleration = if DIFFERENCE {
            // THEORY.md 8.12: zero for a uniform pressure on any arrangement.
            (correction[i] * g) * (-(mj * (pressure[j] - pressure[i]) / (rho[i] * rho[j])))
        } else {
            g * (-(mj * pp))
        };
        if INERT {
            // No energy equation: the density fixes e (the offsets are constant).
            return Terms { acceleration, energy_rate: 0.0 };
        }
        let dv = v[i] - v[j];
        // The difference form's work is p_i d(rho_i)/dt (each particle's own pressure
        // on its own summation density), Hoover's the pair's mean.
        let mut energy_rate = if DIFFERENCE { (mj * p[i]) * dv.dot(&g) } else { 0.5 * (mj * pp) * dv.dot(&g) };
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
        if HEAT == HEAT_TWO_PASS {
            energy_rate -= mj * (q[i] + q[j]).dot(&g);
        }
        if HEAT == HEAT_ONE_PASS {
            // THEORY.md 8.14: 2 kappa m_j (w'/r)(T_i - T_j)/(rho_i rho_j), antisymmetric
            // in m_i de_i, so the heat a pair exchanges is conserved.
            energy_rate += kappa2 * mj * w_over_r * (temperature[i] - temperature[j]) / (rho[i] * rho[j]);
        }
        Terms { acceleration, energy_rate }
    }
}

impl<const D: usize, K: WeightFunction> Pair<'_, D, K> {
    /// Whether the terms are those [`both_symmetric`](Self::both_symmetric) evaluates.
    #[inline(always)]
    const fn symmetric<const VISCOUS: u8, const HEAT: u8, const ARTIFICIAL: bool, const DIFFERENCE: bool>() -> bool {
        !DIFFERENCE && !ARTIFICIAL && VISCOUS != VISCOUS_ONE_PASS && HEAT != HEAT_ONE_PASS
    }

    /// `(term(i, j, d), term(j, i, -d))` of Hoover's symmetric form with the two-pass
    /// viscous stress and heat flux (each on or off), sharing what the two ends have in
    /// common. The `j` end is `term`'s arithmetic on `-d`, with only exactly equal values
    /// shared: `g`, `v_i - v_j` and `d` negate exactly, `p_i + p_j` and `S_i + S_j` commute,
    /// and a product of two negated values (as `dv.g` from `j`'s end) is the same bits; the
    /// sums over negated values (`S g`, `q.g`, the virial's dot) are recomputed, since
    /// `-(a + b)` and `(-a) + (-b)` can differ in the sign of a zero.
    #[inline(always)]
    fn both_symmetric<const VISCOUS: u8, const HEAT: u8, const INERT: bool>(
        &self,
        i: usize,
        j: usize,
        d: &Vector<D>,
        w_over_r: f64,
    ) -> (Terms<D>, Terms<D>) {
        let dn = -d;
        let g = *d * w_over_r;
        let gn = dn * w_over_r;
        if INERT {
            let Self { m, p, .. } = *self;
            let (mi, mj) = (m[i], m[j]);
            let pp = p[i] + p[j];
            let acc_i = g * (-(mj * pp));
            let acc_j = gn * (-(mi * pp));
            return (Terms { acceleration: acc_i, energy_rate: 0.0 }, Terms { acceleration: acc_j, energy_rate: 0.0 });
        }
        let (a, b) = (&self.nodes[i], &self.nodes[j]);
        let (mi, mj) = (a.m, b.m);
        let pp = a.p + b.p;
        let mut acc_i = g * (-(mj * pp));
        let mut acc_j = gn * (-(mi * pp));
        let dv = a.v - b.v;
        let dvn = -dv;
        let dvg = dv.dot(&g);
        let mut er_i = 0.5 * (mj * pp) * dvg;
        let mut er_j = 0.5 * (mi * pp) * dvg;
        if VISCOUS == VISCOUS_TWO_PASS {
            let stress = a.s + b.s;
            let sg = stress * g;
            let sgn = stress * gn;
            acc_i += sg * mj;
            acc_j += sgn * mi;
            er_i -= 0.5 * mj * dv.dot(&sg);
            er_j -= 0.5 * mi * dvn.dot(&sgn);
        }
        if HEAT == HEAT_TWO_PASS {
            let flux = a.q + b.q;
            er_i -= mj * flux.dot(&g);
            er_j -= mi * flux.dot(&gn);
        }
        (Terms { acceleration: acc_i, energy_rate: er_i }, Terms { acceleration: acc_j, energy_rate: er_j })
    }
}

/// The inverse of `b` by Gauss-Jordan elimination with partial pivoting, or `None` if a pivot
/// falls below `1e-3` of the mean diagonal (nearly singular: neighbours on one line, or none).
fn well_conditioned_inverse<const D: usize>(b: &Matrix<D>) -> Option<Matrix<D>> {
    let scale = b.trace() / D as f64;
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let (mut a, mut inverse) = (*b, Matrix::<D>::identity());
    for col in 0..D {
        let pivot = (col..D).max_by(|&r, &s| a[(r, col)].abs().total_cmp(&a[(s, col)].abs()))?;
        if a[(pivot, col)].abs() < 1e-3 * scale {
            return None;
        }
        a.swap_rows(col, pivot);
        inverse.swap_rows(col, pivot);
        let p = 1.0 / a[(col, col)];
        for k in 0..D {
            a[(col, k)] *= p;
            inverse[(col, k)] *= p;
        }
        for row in 0..D {
            if row != col {
                let f = a[(row, col)];
                for k in 0..D {
                    a[(row, k)] -= f * a[(col, k)];
                    inverse[(row, k)] -= f * inverse[(col, k)];
                }
            }
        }
    }
    Some(inverse)
}

impl<const D: usize> Work<D> {
    /// The accelerations and energy rates of `state`'s first `rows` particles into `terms`
    /// (sized by the caller), the main loop picked once, outside the pair loop.
    pub(super) fn run_pair_terms<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        state: &ParticleState<D>,
        physics: &ContinuumPhysics<D>,
        inert: bool,
        rows: usize,
    ) {
        self.dispatch(kernel, list, Cloud::of(state), physics, inert, rows, false);
    }

    /// The per-particle virial of the last [`run_pair_terms`](Self::run_pair_terms) into
    /// `virial`: the same loop over the same list, positions and work arrays (so the same
    /// accelerations, bit for bit, and the bits of the virial the loop once summed beside
    /// them), with the velocities that pass read where the acceleration depends on them.
    /// `cloud` must hold the positions, masses and densities that pass read.
    pub(super) fn run_pair_virial<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        cloud: Cloud<'_, D>,
        physics: &ContinuumPhysics<D>,
        inert: bool,
        rows: usize,
    ) {
        self.dispatch(kernel, list, cloud, physics, inert, rows, true);
    }

    /// Picks the monomorphised main loop once, outside the pair loop.
    #[allow(clippy::too_many_arguments)]
    fn dispatch<K: WeightFunction>(
        &mut self,
        kernel: &K,
        list: &NeighbourList<D>,
        cloud: Cloud<'_, D>,
        physics: &ContinuumPhysics<D>,
        inert: bool,
        rows: usize,
        virial: bool,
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
        let heat = match physics.conductivity {
            None => HEAT_OFF,
            Some(kappa) if physics.conduction_operator == ViscousOperator::OnePass => {
                coefficients.one_pass_conduction = 2.0 * kappa;
                HEAT_ONE_PASS
            }
            Some(_) => HEAT_TWO_PASS,
        };
        let args = (kernel, list, cloud, heat, coefficients, physics, rows, virial);
        match (viscous, physics.pressure) {
            (VISCOUS_TWO_PASS, PressureForce::Symmetric) => {
                self.pair_terms_heat::<VISCOUS_TWO_PASS, false, K>(args, false)
            }
            (VISCOUS_TWO_PASS, PressureForce::Difference) => {
                self.pair_terms_heat::<VISCOUS_TWO_PASS, true, K>(args, false)
            }
            (VISCOUS_ONE_PASS, PressureForce::Symmetric) => {
                self.pair_terms_heat::<VISCOUS_ONE_PASS, false, K>(args, false)
            }
            (VISCOUS_ONE_PASS, PressureForce::Difference) => {
                self.pair_terms_heat::<VISCOUS_ONE_PASS, true, K>(args, false)
            }
            (_, PressureForce::Symmetric) => self.pair_terms_heat::<VISCOUS_OFF, false, K>(args, inert),
            (_, PressureForce::Difference) => self.pair_terms_heat::<VISCOUS_OFF, true, K>(args, inert),
        }
    }

    #[allow(clippy::type_complexity)]
    fn pair_terms_heat<const VISCOUS: u8, const DIFFERENCE: bool, K: WeightFunction>(
        &mut self,
        (kernel, list, cloud, heat, coefficients, physics, rows, virial): (
            &K,
            &NeighbourList<D>,
            Cloud<'_, D>,
            u8,
            PairCoefficients,
            &ContinuumPhysics<D>,
            usize,
            bool,
        ),
        inert: bool,
    ) {
        let c = coefficients;
        let artificial = physics.artificial_viscosity.is_some();
        let (k, l, x, r, w) = (kernel, list, cloud, rows, virial);
        match (heat, artificial) {
            (HEAT_OFF, false) if inert => {
                self.pair_terms::<VISCOUS, HEAT_OFF, false, true, DIFFERENCE, K>(k, l, x, c, r, w)
            }
            (HEAT_OFF, false) => self.pair_terms::<VISCOUS, HEAT_OFF, false, false, DIFFERENCE, K>(k, l, x, c, r, w),
            (HEAT_OFF, true) => self.pair_terms::<VISCOUS, HEAT_OFF, true, false, DIFFERENCE, K>(k, l, x, c, r, w),
            (HEAT_TWO_PASS, false) => {
                self.pair_terms::<VISCOUS, HEAT_TWO_PASS, false, false, DIFFERENCE, K>(k, l, x, c, r, w)
            }
            (HEAT_TWO_PASS, true) => {
                self.pair_terms::<VISCOUS, HEAT_TWO_PASS, true, false, DIFFERENCE, K>(k, l, x, c, r, w)
            }
            (_, false) => self.pair_terms::<VISCOUS, HEAT_ONE_PASS, false, false, DIFFERENCE, K>(k, l, x, c, r, w),
            (_, true) => self.pair_terms::<VISCOUS, HEAT_ONE_PASS, true, false, DIFFERENCE, K>(k, l, x, c, r, w),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isomorph_core::geometry::SimulationBox;
    use isomorph_core::kernel::Lucy;
    use isomorph_core::pairs::density_sum;
    use isomorph_core::rng::Rng;

    /// A disordered periodic cloud with velocities and temperatures that vary from particle to
    /// particle, its full list, densities and volumes.
    fn cloud<const D: usize>(seed: u64) -> (ParticleState<D>, NeighbourList<D>, Work<D>, Lucy) {
        let mut rng = Rng::new(seed);
        let side = if D == 2 { 14.0 } else { 7.0 };
        let n = if D == 2 { 200 } else { 343 };
        let bx = SimulationBox::<D>::periodic(Vector::<D>::from_element(side)).expect("box");
        let positions = (0..n).map(|_| Vector::<D>::from_fn(|_, _| side * rng.uniform())).collect();
        let mut state = ParticleState::new(positions, vec![1.0; n]).expect("state");
        for v in state.velocities.iter_mut() {
            *v = Vector::<D>::from_fn(|_, _| rng.uniform() - 0.5);
        }
        let kernel = Lucy::new(D, 2.5).expect("kernel");
        let mut list = NeighbourList::<D>::new(2.5, 0.0, ListKind::Full, None).expect("list");
        list.ensure(&state.positions, &bx).expect("build");
        density_sum(&list, &state.positions, &state.masses, &kernel, &mut state.density);
        let mut work = Work::<D>::default();
        work.temperature = (0..n).map(|_| 0.5 + rng.uniform()).collect();
        work.volume = state.masses.iter().zip(&state.density).map(|(m, rho)| m / rho).collect();
        work.pressure_over_rho2 = state.density.iter().map(|rho| 0.3 / rho).collect();
        (state, list, work, kernel)
    }

    /// The bits of every particle's pair terms (acceleration, energy rate).
    fn terms_bits<const D: usize>(t: &[Terms<D>]) -> Vec<u64> {
        t.iter()
            .flat_map(|t| {
                let mut b: Vec<u64> = t.acceleration.iter().map(|v| v.to_bits()).collect();
                b.push(t.energy_rate.to_bits());
                b
            })
            .collect()
    }

    fn scalar_bits(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    fn bits<const D: usize>(m: &[Matrix<D>]) -> Vec<u64> {
        m.iter().flat_map(|x| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()).collect()
    }

    fn vector_bits<const D: usize>(m: &[Vector<D>]) -> Vec<u64> {
        m.iter().flat_map(|x| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()).collect()
    }

    /// The fused gradient pass gives the separate passes' bits, and a sum over the first rows
    /// alone (the reals, with wall images after them) gives those rows' bits of the whole sum.
    fn fused_and_partial_sums_keep_the_bits<const D: usize>() {
        let (state, list, mut work, kernel) = cloud::<D>(11 + D as u64);
        let n = state.len();
        work.velocity_gradient(&kernel, &list, &state, n);
        work.temperature_gradient(&kernel, &list, &state, n);
        let (l, g) = (work.velocity_gradient.clone(), work.temperature_gradient.clone());
        assert!(l.iter().all(|m| m.norm() > 0.0) && g.iter().all(|v| v.norm() > 0.0), "gradients all nonzero");
        let mut fused =
            Work::<D> { temperature: work.temperature.clone(), volume: work.volume.clone(), ..Default::default() };
        fused.transport_gradients(&kernel, &list, &state, n);
        assert_eq!(bits(&fused.velocity_gradient), bits(&l), "{D}D velocity gradients");
        assert_eq!(vector_bits(&fused.temperature_gradient), vector_bits(&g), "{D}D temperature gradients");

        let rows = n / 3;
        let mut partial =
            Work::<D> { temperature: work.temperature.clone(), volume: work.volume.clone(), ..Default::default() };
        partial.transport_gradients(&kernel, &list, &state, rows);
        assert_eq!(bits(&partial.velocity_gradient[..rows]), bits(&l[..rows]), "{D}D first rows");
        assert_eq!(vector_bits(&partial.temperature_gradient[..rows]), vector_bits(&g[..rows]), "{D}D first rows");

        let physics = ContinuumPhysics::<D> {
            viscosity: Some(Viscosity::two_pass(0.1, 0.05)),
            conductivity: Some(0.2),
            ..Default::default()
        };
        work.viscous_stress_from_gradient(&state, physics.viscosity.expect("viscosity"));
        work.heat_flux_from_gradient(&state, 0.2);
        work.terms = vec![Terms::zero(); n];
        work.run_pair_terms(&kernel, &list, &state, &physics, false, n);
        work.run_pair_virial(&kernel, &list, Cloud::of(&state), &physics, false, n);
        let (whole, whole_virial) = (work.terms.clone(), work.virial.clone());
        work.terms = vec![Terms::zero(); n];
        work.run_pair_terms(&kernel, &list, &state, &physics, false, rows);
        work.virial = vec![0.0; n];
        work.run_pair_virial(&kernel, &list, Cloud::of(&state), &physics, false, rows);
        assert_eq!(terms_bits(&work.terms[..rows]), terms_bits(&whole[..rows]), "{D}D pair terms, first rows");
        assert_eq!(scalar_bits(&work.virial[..rows]), scalar_bits(&whole_virial[..rows]), "{D}D virial, first rows");
        assert!(work.virial[rows..].iter().all(|&w| w == 0.0), "{D}D virial rows past the first are not summed");
        assert!(work.terms[rows..].iter().all(|t| *t == Terms::zero()), "{D}D rows past the first are not summed");
        assert!(whole[rows..].iter().all(|t| t.acceleration.norm() > 0.0), "{D}D the whole sum reaches them");
    }

    #[test]
    fn fused_and_partial_sums_keep_the_bits_in_two_and_three_dimensions() {
        fused_and_partial_sums_keep_the_bits::<2>();
        fused_and_partial_sums_keep_the_bits::<3>();
    }

    /// On a half list, each pair evaluated once for both ends (the fused gradients and the
    /// main pair terms, every combination of terms) gives the bits of evaluating it end by
    /// end, as before.
    fn pairs_once_keep_the_bits<const D: usize>() {
        let (mut state, full, mut work, kernel) = cloud::<D>(21 + D as u64);
        let n = state.len();
        let side = if D == 2 { 14.0 } else { 7.0 };
        let bx = SimulationBox::<D>::periodic(Vector::<D>::from_element(side)).expect("box");
        let mut list = NeighbourList::<D>::new(2.5, 0.2, ListKind::Half, None).expect("list");
        list.ensure(&state.positions, &bx).expect("build");
        // Unequal masses, so that a mass taken from the wrong end would show.
        let mut rng = Rng::new(5);
        state.masses = (0..n).map(|_| 0.5 + rng.uniform()).collect();
        density_sum(&full, &state.positions, &state.masses, &kernel, &mut state.density);
        work.volume = state.masses.iter().zip(&state.density).map(|(m, rho)| m / rho).collect();
        work.pressure_over_rho2 = state.density.iter().map(|rho| 0.3 / rho).collect();
        state.specific_energy = vec![1.0; n];
        work.pressure = state.density.iter().map(|rho| 0.3 * rho).collect();
        work.gradient_correction = vec![Matrix::<D>::identity(); n];
        work.sound_speed = (0..n).map(|_| 0.5 + rng.uniform()).collect();
        let two = Some(Viscosity::two_pass(0.1, 0.05));
        let one = Some(Viscosity { operator: ViscousOperator::OnePass, ..Viscosity::two_pass(0.1, 0.05) });
        let artificial = Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 });
        let cases = [
            (two, Some(0.2), ViscousOperator::TwoPass, None, PressureForce::Symmetric, false),
            (two, None, ViscousOperator::TwoPass, None, PressureForce::Symmetric, false),
            (None, Some(0.2), ViscousOperator::TwoPass, None, PressureForce::Symmetric, false),
            (None, None, ViscousOperator::TwoPass, None, PressureForce::Symmetric, false),
            (None, None, ViscousOperator::TwoPass, None, PressureForce::Symmetric, true),
            (one, Some(0.2), ViscousOperator::OnePass, None, PressureForce::Symmetric, false),
            (two, Some(0.2), ViscousOperator::TwoPass, artificial, PressureForce::Symmetric, false),
            (two, Some(0.2), ViscousOperator::TwoPass, None, PressureForce::Difference, false),
        ];
        for (k, (viscosity, conductivity, conduction_operator, artificial_viscosity, pressure, inert)) in
            cases.into_iter().enumerate()
        {
            let physics = ContinuumPhysics::<D> {
                viscosity,
                conductivity,
                conduction_operator,
                artificial_viscosity,
                pressure,
                ..Default::default()
            };
            let mut out = Vec::new();
            for per_end in [true, false] {
                work.per_end = per_end;
                work.transport_gradients(&kernel, &list, &state, n);
                let gradients = (bits(&work.velocity_gradient), vector_bits(&work.temperature_gradient));
                if let Some(v) = viscosity {
                    work.viscous_stress_from_gradient(&state, v);
                }
                if let Some(kappa) = conductivity {
                    work.heat_flux_from_gradient(&state, kappa);
                }
                work.terms = vec![Terms::zero(); n];
                work.run_pair_terms(&kernel, &list, &state, &physics, inert, n);
                work.run_pair_virial(&kernel, &list, Cloud::of(&state), &physics, inert, n);
                let virial = scalar_bits(&work.virial);
                // The virial pass reads the velocities the rates pass read, whatever the
                // state's are by then.
                let mut moved = state.clone();
                moved.velocities.iter_mut().for_each(|v| *v *= 3.0);
                work.run_pair_virial(&kernel, &list, Cloud::of(&moved), &physics, inert, n);
                assert_eq!(scalar_bits(&work.virial), virial, "{D}D case {k}: the virial of the rates' velocities");
                out.push((gradients, terms_bits(&work.terms), virial));
            }
            assert!(out[0].1.iter().any(|&b| b != 0), "{D}D case {k}: terms nonzero");
            assert!(out[0].2.iter().any(|&b| b != 0), "{D}D case {k}: virial nonzero");
            assert_eq!(out[0].0, out[1].0, "{D}D case {k}: gradients");
            assert_eq!(out[0].1, out[1].1, "{D}D case {k}: pair terms");
            // End by end, each end's (1/2) d . a_ij in the rows' order: as the pair loop
            // summed the virial beside the accelerations.
            assert_eq!(out[0].2, out[1].2, "{D}D case {k}: virial");
        }
    }

    #[test]
    fn pairs_evaluated_once_keep_the_bits_in_two_and_three_dimensions() {
        pairs_once_keep_the_bits::<2>();
        pairs_once_keep_the_bits::<3>();
    }

    #[test]
    fn a_half_list_sums_every_row() {
        let list = NeighbourList::<2>::new(2.0, 0.1, ListKind::Half, None).expect("list");
        assert_eq!(summed_rows(&list, 10, 30), 30);
        let list = NeighbourList::<2>::new(2.0, 0.1, ListKind::Full, None).expect("list");
        assert_eq!(summed_rows(&list, 10, 30), 10);
    }
}
