//! Hamiltonian add-ons that both twins share: written once here, called by the SPAM and MD
//! engines alike, so that adding them keeps the isomorphism (THEORY.md 6.10, 7).
//!
//! - [`CorePotential`]: the pair term `phi_core(r) = eps (1 - r^2/sigma^2)^4` for `r < sigma`
//!   (THEORY.md 7.1), against clumping and interpenetration;
//! - [`DensityGradient`]: the many-body "surface" energy `(c/2) sum_i |G_i|^2` with
//!   `G_i = sum_j m_j grad_i w_ij` (THEORY.md 7.2), generalised to unequal masses by
//!   differentiating the energy:
//!
//!   ```text
//!   F_k = -c sum_j H(r_kj) . (m_j G_k - m_k G_j),   H(r) = w''(r) rhat rhat + (w'(r)/r)(I - rhat rhat)
//!   ```
//!
//!   (with equal masses, THEORY.md 7.2's `-c m sum_j H . (G_k - G_j)`). Each pair's force is
//!   antisymmetric in `k`, `j`, so momentum is conserved; it is not central, but the energy is
//!   rotation invariant, so the total torque vanishes and angular momentum is conserved.
//!
//! [`AddOns`] holds either or both and computes their forces (in force units; an engine
//! divides by the mass), energy and virial over the engine's neighbour list. The core
//! potential uses the shared pair loops of [`crate::pairs`]. The gradient force is a
//! non-central pair vector, which those loops (scalar times displacement) cannot express, so
//! its loop is here, with the same row order and thread independence as theirs.

use crate::error::{CoreError, Result};
use crate::kernel::WeightFunction;
use crate::neighbour::{ListKind, NeighbourList};
use crate::pair_terms::{VectorScalar, sum_pair_terms};
use crate::pairs::{ordered_sum, sum_pair_scalars, sum_pair_vectors};
use crate::vector::Vector;
use serde::{Deserialize, Serialize};

/// The `"core"` object of a model: `{"eps": ..., "sigma": ...}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoreSpec {
    /// Energy scale `eps` (>= 0).
    pub eps: f64,
    /// Range `sigma` (> 0), typically about the particle spacing.
    pub sigma: f64,
}

/// The `"gradient"` object of a model: `{"c": ...}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GradientSpec {
    /// The coefficient `c` of `(c/2) sum |G_i|^2` (finite; > 0 for a positive surface tension).
    pub c: f64,
}

/// `phi_core(r) = eps (1 - r^2/sigma^2)^4` for `r < sigma`, zero beyond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CorePotential {
    eps: f64,
    sigma: f64,
    inv_sigma2: f64,
    /// `8 eps / sigma^2`: `-phi'(r)/r = 8 eps/sigma^2 (1 - r^2/sigma^2)^3`.
    force_factor: f64,
}

impl CorePotential {
    /// The potential with energy `eps >= 0` and range `sigma > 0`.
    pub fn new(eps: f64, sigma: f64) -> Result<Self> {
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(CoreError::invalid("model.core.eps", format!("a finite energy >= 0, got {eps}")));
        }
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(CoreError::invalid("model.core.sigma", format!("a finite range > 0, got {sigma}")));
        }
        let inv_sigma2 = 1.0 / (sigma * sigma);
        Ok(Self { eps, sigma, inv_sigma2, force_factor: 8.0 * eps * inv_sigma2 })
    }

    /// From a model's `"core"` object.
    pub fn from_spec(spec: &CoreSpec) -> Result<Self> {
        Self::new(spec.eps, spec.sigma)
    }

    /// `eps`.
    pub fn eps(&self) -> f64 {
        self.eps
    }

    /// `sigma`, the range.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// `phi_core` at squared distance `r2`.
    #[inline(always)]
    pub fn energy_r2(&self, r2: f64) -> f64 {
        let q = (1.0 - r2 * self.inv_sigma2).max(0.0);
        let q2 = q * q;
        self.eps * (q2 * q2)
    }

    /// `-phi_core'(r)/r` at squared distance `r2`: times `r_i - r_j` it is the force on `i`.
    #[inline(always)]
    pub fn force_over_r_r2(&self, r2: f64) -> f64 {
        let q = (1.0 - r2 * self.inv_sigma2).max(0.0);
        self.force_factor * (q * q * q)
    }
}

/// The density-gradient energy `(c/2) sum_i |G_i|^2`, `G_i = sum_j m_j grad_i w_ij`.
#[derive(Clone, Debug, PartialEq)]
pub struct DensityGradient<K> {
    c: f64,
    kernel: K,
}

impl<K: WeightFunction> DensityGradient<K> {
    /// The term with coefficient `c` (finite) for `kernel`, which needs a continuous `w''`.
    pub fn new(c: f64, kernel: K) -> Result<Self> {
        if !c.is_finite() {
            return Err(CoreError::invalid("model.gradient.c", format!("a finite coefficient, got {c}")));
        }
        Ok(Self { c, kernel })
    }

    /// `c`.
    pub fn c(&self) -> f64 {
        self.c
    }

    /// The kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }
}

/// The add-ons of one model, with the scratch their evaluation needs.
#[derive(Clone, Debug)]
pub struct AddOns<const D: usize, K> {
    core: Option<CorePotential>,
    gradient: Option<DensityGradient<K>>,
    forces: Vec<Vector<D>>,
    virial: Vec<f64>,
    scratch_forces: Vec<Vector<D>>,
    scratch_virial: Vec<f64>,
    g: Vec<Vector<D>>,
    energy: Vec<f64>,
}

impl<const D: usize, K: WeightFunction> Default for AddOns<D, K> {
    fn default() -> Self {
        Self::none()
    }
}

impl<const D: usize, K: WeightFunction> AddOns<D, K> {
    /// No add-ons.
    pub fn none() -> Self {
        Self::new(None, None)
    }

    /// The given add-ons.
    pub fn new(core: Option<CorePotential>, gradient: Option<DensityGradient<K>>) -> Self {
        Self {
            core,
            gradient,
            forces: Vec::new(),
            virial: Vec::new(),
            scratch_forces: Vec::new(),
            scratch_virial: Vec::new(),
            g: Vec::new(),
            energy: Vec::new(),
        }
    }

    /// From a model's optional `"core"` and `"gradient"` objects; the gradient uses `kernel`.
    pub fn from_specs(core: Option<&CoreSpec>, gradient: Option<&GradientSpec>, kernel: &K) -> Result<Self> {
        let core = core.map(CorePotential::from_spec).transpose()?;
        let gradient = gradient.map(|g| DensityGradient::new(g.c, kernel.clone())).transpose()?;
        Ok(Self::new(core, gradient))
    }

    /// Whether there is nothing to add.
    pub fn is_empty(&self) -> bool {
        self.core.is_none() && self.gradient.is_none()
    }

    /// The core potential, if any.
    pub fn core(&self) -> Option<&CorePotential> {
        self.core.as_ref()
    }

    /// The gradient term, if any.
    pub fn gradient(&self) -> Option<&DensityGradient<K>> {
        self.gradient.as_ref()
    }

    /// The interaction range the neighbour list must cover (0 with no add-ons).
    pub fn range(&self) -> f64 {
        let core = self.core.map_or(0.0, |c| c.sigma());
        let gradient = self.gradient.as_ref().map_or(0.0, |g| g.kernel.h());
        core.max(gradient)
    }

    /// A short description for reports (empty with no add-ons).
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(c) = &self.core {
            parts.push(format!("core potential eps (1 - r^2/sigma^2)^4, eps = {}, sigma = {}", c.eps, c.sigma));
        }
        if let Some(g) = &self.gradient {
            parts.push(format!("density-gradient energy (c/2) sum |G_i|^2, c = {}", g.c));
        }
        parts.join(", ")
    }

    /// Computes the add-ons' forces (force units, not accelerations) and virial at
    /// `positions`; read them with [`forces`](Self::forces) and [`virial`](Self::virial).
    /// `list` must be valid for `positions` and cover [`range`](Self::range).
    pub fn compute(&mut self, list: &NeighbourList<D>, positions: &[Vector<D>], masses: &[f64]) {
        let n = positions.len();
        self.forces.clear();
        self.forces.resize(n, Vector::<D>::zeros());
        self.virial.clear();
        self.virial.resize(n, 0.0);
        if let Some(core) = self.core {
            self.scratch_forces.resize(n, Vector::<D>::zeros());
            self.scratch_virial.resize(n, 0.0);
            sum_pair_vectors(
                list,
                positions,
                |_, _, r2| core.force_over_r_r2(r2),
                &mut self.scratch_forces,
                &mut self.scratch_virial,
            );
            for (f, s) in self.forces.iter_mut().zip(&self.scratch_forces) {
                *f += *s;
            }
            for (v, s) in self.virial.iter_mut().zip(&self.scratch_virial) {
                *v += *s;
            }
        }
        if let Some(gradient) = &self.gradient {
            compute_gradients(gradient, list, positions, masses, &mut self.g, &mut self.scratch_virial);
            self.scratch_forces.resize(n, Vector::<D>::zeros());
            self.scratch_virial.resize(n, 0.0);
            let c = gradient.c;
            let kernel = &gradient.kernel;
            let g = &self.g;
            sum_pair_general(
                list,
                positions,
                |i, j, d, r2| {
                    // -c H(d) . u with u = m_j G_i - m_i G_j and
                    // H u = (w'/r) u + (w'' - w'/r) (d . u) d / r^2.
                    let u = g[i] * masses[j] - g[j] * masses[i];
                    let wp_over_r = kernel.derivative_over_r_r2(r2);
                    let mut out = u * wp_over_r;
                    if r2 > 0.0 {
                        let wpp = kernel.second_derivative(r2.sqrt());
                        out += d * ((wpp - wp_over_r) * d.dot(&u) / r2);
                    }
                    out * -c
                },
                &mut self.scratch_forces,
                &mut self.scratch_virial,
            );
            for (f, s) in self.forces.iter_mut().zip(&self.scratch_forces) {
                *f += *s;
            }
            for (v, s) in self.virial.iter_mut().zip(&self.scratch_virial) {
                *v += *s;
            }
        }
    }

    /// The forces of the last [`compute`](Self::compute).
    pub fn forces(&self) -> &[Vector<D>] {
        &self.forces
    }

    /// The virial `sum_pairs r_ij . F_ij` of the last [`compute`](Self::compute).
    pub fn virial(&self) -> f64 {
        ordered_sum(&self.virial)
    }

    /// The `G_i` of the last [`compute`](Self::compute) or [`energy`](Self::energy) (empty
    /// without a gradient term).
    pub fn gradients(&self) -> &[Vector<D>] {
        &self.g
    }

    /// The add-ons' energy at `positions` (a fresh pass; `list` valid for `positions`).
    pub fn energy(&mut self, list: &NeighbourList<D>, positions: &[Vector<D>], masses: &[f64]) -> f64 {
        self.energy_of_first(list, positions, masses, positions.len())
    }

    /// The energy of the first `count` particles: each particle's share (half of each of
    /// its pair terms, its own gradient term), summed over those only. With mirror images
    /// after the real particles, this is the real half of the mirrored system's energy.
    pub fn energy_of_first(
        &mut self,
        list: &NeighbourList<D>,
        positions: &[Vector<D>],
        masses: &[f64],
        count: usize,
    ) -> f64 {
        let n = positions.len();
        let count = count.min(n);
        let mut total = 0.0;
        if let Some(core) = self.core {
            self.energy.resize(n, 0.0);
            sum_pair_scalars(list, positions, |_, _, r2| 0.5 * core.energy_r2(r2), &mut self.energy);
            total += ordered_sum(&self.energy[..count]);
        }
        if let Some(gradient) = &self.gradient {
            compute_gradients(gradient, list, positions, masses, &mut self.g, &mut self.scratch_virial);
            self.energy.resize(n, 0.0);
            for (e, g) in self.energy.iter_mut().zip(&self.g) {
                *e = 0.5 * gradient.c * g.norm_squared();
            }
            total += ordered_sum(&self.energy[..count]);
        }
        total
    }
}

/// `G_i = sum_j m_j w'(r_ij) (r_i - r_j)/r_ij` into `g`.
fn compute_gradients<const D: usize, K: WeightFunction>(
    gradient: &DensityGradient<K>,
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    masses: &[f64],
    g: &mut Vec<Vector<D>>,
    scratch: &mut Vec<f64>,
) {
    let n = positions.len();
    g.resize(n, Vector::<D>::zeros());
    scratch.resize(n, 0.0);
    let kernel = &gradient.kernel;
    match list.kind() {
        ListKind::Full => {
            sum_pair_vectors(list, positions, |_, j, r2| masses[j] * kernel.derivative_over_r_r2(r2), g, scratch);
        }
        // The half-list scalar loop applies one scalar to both particles of a pair, which
        // `m_j w'/r` is not when masses differ; the general loop evaluates both ways.
        ListKind::Half => sum_pair_general(
            list,
            positions,
            |_, j, d, r2| *d * (masses[j] * kernel.derivative_over_r_r2(r2)),
            g,
            scratch,
        ),
    }
}

/// `out[i] = sum_j v(i, j, x_i - x_j, r^2)` for a pair vector `v` that need not be along the
/// displacement, and `virial[i] = sum_j (x_i - x_j) . v / 2`: the shared general pair loop
/// ([`crate::pair_terms::sum_pair_terms`]) summing the vector and its virial together. For a
/// half list each pair is evaluated both ways, so `v` needs no symmetry.
fn sum_pair_general<const D: usize, S>(
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    vector: S,
    out: &mut [Vector<D>],
    virial: &mut [f64],
) where
    S: Fn(usize, usize, &Vector<D>, f64) -> Vector<D> + Sync,
{
    let mut sums = vec![VectorScalar { vector: Vector::<D>::zeros(), scalar: 0.0 }; positions.len()];
    sum_pair_terms(
        list,
        positions,
        |i, j, d, r2| {
            let f = vector(i, j, d, r2);
            VectorScalar { vector: f, scalar: 0.5 * d.dot(&f) }
        },
        &mut sums,
    );
    for ((o, v), s) in out.iter_mut().zip(virial.iter_mut()).zip(&sums) {
        *o = s.vector;
        *v = s.scalar;
    }
}
