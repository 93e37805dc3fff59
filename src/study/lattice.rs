//! Linear theory of a perfect lattice by lattice sums (THEORY.md 16.1 and 8.4-8.6),
//! independent of the engines' code: for a barotropic fluid (`Phi = sum m e(rho_i)`, equal
//! masses) a displacement mode `U exp(i k.x)` has `omega^2` the eigenvalues of
//!
//! ```text
//! Omega(k) = 2 m p A(k) + rho^2 (dp/drho) G(k) G(k)^T + (1/m) A_core(k),    p = P/rho^2
//! A(k) = sum_j (1 - cos k.d_j) H(d_j),   H = w'' e e + (w'/r)(I - e e)
//! G(k) = -sum_j V_j sin(k.d_j) (w'/r) d_j
//! ```
//!
//! (the core potential's pair Hessian in `A_core`), and a velocity mode of the viscous
//! operators decays at the rate matrix `-(2/rho) sum_j V_j (w'/r)(1 - cos k.d_j)[a I + b e e]`
//! (one-pass, 8.6) or `(1/rho)[eta |G|^2 I + (eta (1 - 2/D) + eta_V) G G^T]` (two-pass, 8.5).
//! The wave vectors are those of the periodic box, `2 pi n_a/L_a`, over a range that covers
//! the Brillouin zone.

use super::probe::row_count;
use super::spectrum::symmetric_eigenvalues;
use isomorph_core::geometry::SimulationBox;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::model::{CoreSpec, Model, ThermalEosSpec, ViscousOperator};
use isomorph_core::scene::Scene;
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result, Vector};

/// The lattice's neighbourhood of one particle: what every sum runs over.
struct Neighbours<const D: usize> {
    d: Vec<Vector<D>>,
    mass: f64,
    rho: f64,
    kernel: Lucy,
}

impl<const D: usize> Neighbours<D> {
    fn of(state: &ParticleState<D>, bx: &SimulationBox<D>, h: f64, range: f64) -> Result<Self> {
        let mass = state.masses[0];
        if state.masses.iter().any(|&m| m != mass) {
            return Err(CoreError::invalid("lattice theory", "equal masses (one species)"));
        }
        for a in 0..D {
            if !bx.is_periodic(a) || bx.lengths()[a] < 2.0 * range {
                return Err(CoreError::invalid(
                    "lattice theory",
                    format!("a periodic box at least twice the interaction range {range} along every axis"),
                ));
            }
        }
        let kernel = Lucy::new(D, h)?;
        let x0 = state.positions[0];
        let d: Vec<Vector<D>> =
            state.positions[1..].iter().map(|x| bx.displacement(&x0, x)).filter(|d| d.norm() < range).collect();
        let rho = mass * kernel.value(0.0) + d.iter().map(|d| mass * kernel.value(d.norm())).sum::<f64>();
        Ok(Self { d, mass, rho, kernel })
    }

    /// The wave vectors of the box, covering the Brillouin zone.
    fn wave_vectors(state: &ParticleState<D>, bx: &SimulationBox<D>) -> Vec<Vector<D>> {
        let counts: [usize; D] = std::array::from_fn(|a| 2 * row_count(&state.positions, a).max(1));
        let total: usize = counts.iter().product();
        (0..total)
            .map(|mut flat| {
                Vector::<D>::from_fn(|a, _| {
                    let n = flat % counts[a];
                    flat /= counts[a];
                    2.0 * std::f64::consts::PI * n as f64 / bx.lengths()[a]
                })
            })
            .filter(|k| k.norm() > 0.0)
            .collect()
    }

    fn gradient_symbol(&self, k: &Vector<D>) -> Vector<D> {
        let volume = self.mass / self.rho;
        self.d.iter().fold(Vector::<D>::zeros(), |g, d| {
            g - *d * (volume * k.dot(d).sin() * self.kernel.derivative_over_r_r2(d.norm_squared()))
        })
    }
}

/// What the lattice sums predict for a perfect lattice.
#[derive(Clone, Copy, Debug)]
pub struct LatticeSpectrum {
    /// The largest `omega` over the wave vectors.
    pub omega_max: f64,
    /// The smallest `omega^2` (negative: unstable).
    pub min_omega2: f64,
    /// `sqrt(max(0, -min omega^2))`: the fastest growth rate.
    pub growth: f64,
    /// The lattice density (self term included).
    pub density: f64,
}

/// `P(rho, rho_0)`: a model's pressure at a density.
type PressureLaw = Box<dyn Fn(f64, f64) -> f64>;

/// The mechanical response of a model: `P(rho)`, the smoothing length and the core add-on;
/// an ideal gas responds adiabatically, `P = (gamma - 1) e rho (rho/rho_0)^(gamma - 1)` about
/// its state (`e` the state's mean specific energy, `rho_0` the lattice density).
fn barotropic<const D: usize>(scene: &Scene, state: &ParticleState<D>) -> Result<(f64, PressureLaw, Option<CoreSpec>)> {
    use isomorph_core::eos::EquationOfState;
    let not = |why: &str| CoreError::invalid("lattice theory", format!("a barotropic model (P(rho)), {why}"));
    match &scene.model {
        Model::Lucy(m) => Ok((m.h, Box::new(|rho: f64, _| 0.5 * rho * rho), None)),
        Model::Barotropic(m) => {
            let eos = m.eos.build(&scene.base_dir)?;
            Ok((m.h, Box::new(move |rho, _| eos.pressure(rho)), m.core))
        }
        Model::Eam(m) => {
            let (Some(h), Some(embedding)) = (m.h, m.embedding.as_ref()) else {
                return Err(not("got an embedded-atom model without an equation of state"));
            };
            let eos = embedding.eos().build(&scene.base_dir)?;
            Ok((h, Box::new(move |rho, _| eos.pressure(rho)), m.core))
        }
        Model::Continuum(m) => match &m.eos {
            ThermalEosSpec::Barotropic { eos, .. } => {
                let eos = eos.build(&scene.base_dir)?;
                Ok((m.h, Box::new(move |rho, _| eos.pressure(rho)), m.core))
            }
            ThermalEosSpec::IdealGas { gamma } => {
                let gamma = *gamma;
                let e = state.specific_energy.iter().sum::<f64>() / state.len().max(1) as f64;
                if !(e.is_finite() && e > 0.0) {
                    return Err(not("got an ideal gas without a positive specific energy"));
                }
                Ok((m.h, Box::new(move |rho, rho0| (gamma - 1.0) * e * rho * (rho / rho0).powf(gamma - 1.0)), m.core))
            }
        },
    }
}

/// The lattice sums of `Omega(k)` for one model on one perfect lattice.
struct Dynamical<const D: usize> {
    nb: Neighbours<D>,
    core: Option<CoreSpec>,
    /// `P/rho^2` at the lattice density, and its derivative in `rho`.
    p0: f64,
    dp: f64,
}

impl<const D: usize> Dynamical<D> {
    fn of(scene: &Scene, state: &ParticleState<D>, bx: &SimulationBox<D>) -> Result<Self> {
        let (h, pressure, core) = barotropic(scene, state)?;
        let range = h.max(core.map_or(0.0, |c| c.sigma));
        let nb = Neighbours::of(state, bx, h, range)?;
        let rho = nb.rho;
        let p = |r: f64| pressure(r, rho) / (r * r);
        let step = 1e-6 * rho;
        let dp = (p(rho + step) - p(rho - step)) / (2.0 * step);
        let p0 = p(rho);
        Ok(Self { nb, core, p0, dp })
    }

    /// `Omega(k)`: `omega^2` of the displacement modes with wave vector `k` are its eigenvalues.
    fn omega(&self, k: &Vector<D>) -> Vec<Vec<f64>> {
        let nb = &self.nb;
        let mut a = [[0.0; D]; D];
        let mut a_core = [[0.0; D]; D];
        for d in &nb.d {
            let r = d.norm();
            let e = d / r;
            let c = 1.0 - k.dot(d).cos();
            let w1 = nb.kernel.derivative_over_r_r2(r * r);
            let w2 = nb.kernel.second_derivative(r);
            if let Some(cs) = self.core
                && r < cs.sigma
            {
                let s = 1.0 - r * r / (cs.sigma * cs.sigma);
                let f1 = -8.0 * cs.eps / (cs.sigma * cs.sigma) * s.powi(3);
                let f2 = f1 + 48.0 * cs.eps * r * r / cs.sigma.powi(4) * s * s;
                for i in 0..D {
                    for j in 0..D {
                        let delta = if i == j { 1.0 } else { 0.0 };
                        a_core[i][j] += c * (f2 * e[i] * e[j] + f1 * (delta - e[i] * e[j]));
                    }
                }
            }
            for i in 0..D {
                for j in 0..D {
                    let delta = if i == j { 1.0 } else { 0.0 };
                    a[i][j] += c * (w2 * e[i] * e[j] + w1 * (delta - e[i] * e[j]));
                }
            }
        }
        let g = nb.gradient_symbol(k);
        let (m, rho) = (nb.mass, nb.rho);
        (0..D)
            .map(|i| {
                (0..D)
                    .map(|j| 2.0 * m * self.p0 * a[i][j] + rho * rho * self.dp * g[i] * g[j] + a_core[i][j] / m)
                    .collect()
            })
            .collect()
    }
}

/// The spectrum of `Omega(k)` of the perfect lattice `state` of `scene` in `bx`.
pub fn displacement_spectrum<const D: usize>(
    scene: &Scene,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
) -> Result<LatticeSpectrum> {
    let lattice = Dynamical::of(scene, state, bx)?;
    let mut omega2_max = f64::NEG_INFINITY;
    let mut omega2_min = f64::INFINITY;
    for k in Neighbours::wave_vectors(state, bx) {
        for v in symmetric_eigenvalues(lattice.omega(&k)) {
            omega2_max = omega2_max.max(v);
            omega2_min = omega2_min.min(v);
        }
    }
    Ok(LatticeSpectrum {
        omega_max: omega2_max.max(0.0).sqrt(),
        min_omega2: omega2_min,
        growth: (-omega2_min).max(0.0).sqrt(),
        density: lattice.nb.rho,
    })
}

/// `Omega_cc(k)` of one displacement mode, wave vector `k` and polarisation `component`
/// (an eigenvalue where the lattice's symmetry makes the polarisation an eigenvector, as
/// for the row mode of a square lattice): `omega^2`, negative for a mode that grows at
/// `sqrt(-omega^2)`. With no viscous damping of the mode (the two-pass operator on the row
/// mode, where `G(k) = 0`), that is how a velocity seeded in it evolves.
pub fn mode_omega2<const D: usize>(
    scene: &Scene,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    k: &Vector<D>,
    component: usize,
) -> Result<f64> {
    let lattice = Dynamical::of(scene, state, bx)?;
    Ok(lattice.omega(k)[component][component])
}

/// The decay rate of the velocity mode with wave vector `k` and polarisation `component`
/// under the scene's viscous operator, on the perfect lattice `state`.
pub fn viscous_decay<const D: usize>(
    scene: &Scene,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    k: &Vector<D>,
    component: usize,
) -> Result<f64> {
    let Model::Continuum(model) = &scene.model else {
        return Err(CoreError::invalid("lattice-decay", "a continuum model with viscosity"));
    };
    let Some(visc) = model.viscosity else {
        return Err(CoreError::invalid("lattice-decay", "a continuum model with viscosity"));
    };
    let nb = Neighbours::of(state, bx, model.h, model.h)?;
    let volume = nb.mass / nb.rho;
    Ok(match visc.operator {
        ViscousOperator::OnePass => {
            let (a, b) = visc.one_pass_weights(D);
            let mut rate = 0.0;
            for d in &nb.d {
                let r = d.norm();
                let e = d[component] / r;
                let w1 = nb.kernel.derivative_over_r_r2(r * r);
                rate -= (2.0 / nb.rho) * volume * w1 * (1.0 - k.dot(d).cos()) * (a + b * e * e);
            }
            rate
        }
        ViscousOperator::TwoPass => {
            let g = nb.gradient_symbol(k);
            let longitudinal = visc.shear * (1.0 - 2.0 / D as f64) + visc.bulk;
            (visc.shear * g.norm_squared() + longitudinal * g[component] * g[component]) / nb.rho
        }
    })
}
