//! The extreme eigenvalues of an engine's linearised rates at a state, by Lanczos iteration
//! on Jacobian-vector products from central differences: of `da/dx` (whose eigenvalues are
//! `-omega^2`: the fastest oscillation and any unstable mode) and of `da/dv` (`-lambda`: the
//! fastest decay of velocity-dependent rates). Mass-weighted (`M^(1/2) J M^(-1/2)`), so the
//! operator is symmetric for a Hamiltonian engine with any masses.

use isomorph_core::integrator::{Dynamics, Rates};
use isomorph_core::rng::Rng;
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};

/// Which variable the rates are differentiated by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variable {
    /// Positions: eigenvalues `-omega^2`.
    Position,
    /// Velocities: eigenvalues `-lambda`.
    Velocity,
}

/// The smallest and largest eigenvalue of `M^(1/2) (da/dz) M^(-1/2)` at `state`, after
/// `steps` Lanczos steps (full reorthogonalisation) from a seeded random start without net
/// momentum. `dynamics` is evaluated on copies of `state` (it may be a fresh engine: its first
/// evaluation may set up fields, after which the state's specific energies are restored).
/// `scale` is the typical size of the variable (a spacing, a speed): the differences displace
/// each particle by about `1e-6 scale`.
pub fn extreme_eigenvalues<const D: usize>(
    dynamics: &mut dyn Dynamics<D>,
    state: &ParticleState<D>,
    variable: Variable,
    steps: usize,
    scale: f64,
    seed: u64,
) -> Result<(f64, f64)> {
    let n = state.len();
    let dim = n * D;
    if dim == 0 {
        return Err(CoreError::invalid("spectrum", "a state with particles"));
    }
    let mut work = state.clone();
    let mut rates = Rates::new(n, dynamics.evolves_specific_energy());
    dynamics.compute_rates(&mut work, &mut rates)?;
    let energies = state.specific_energy.clone();
    let root_mass: Vec<f64> = state.masses.iter().map(|m| m.sqrt()).collect();
    let delta = 1e-6 * scale;
    let mut apply = |u: &[f64]| -> Result<Vec<f64>> {
        let largest =
            (0..n).map(|i| (0..D).map(|a| (u[i * D + a] / root_mass[i]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        if largest == 0.0 {
            return Ok(vec![0.0; dim]);
        }
        let eps = delta / largest;
        let mut one_side = |sign: f64| -> Result<Vec<f64>> {
            work.clone_from(state);
            work.specific_energy.clone_from(&energies);
            for i in 0..n {
                for a in 0..D {
                    let d = sign * eps * u[i * D + a] / root_mass[i];
                    match variable {
                        Variable::Position => work.positions[i][a] += d,
                        Variable::Velocity => work.velocities[i][a] += d,
                    }
                }
            }
            dynamics.compute_rates(&mut work, &mut rates)?;
            Ok(rates.accelerations.iter().flat_map(|a| a.iter().copied().collect::<Vec<f64>>()).collect())
        };
        let plus = one_side(1.0)?;
        let minus = one_side(-1.0)?;
        Ok((0..dim).map(|k| root_mass[k / D] * (plus[k] - minus[k]) / (2.0 * eps)).collect())
    };
    let steps = steps.min(dim).max(2);
    let mut rng = Rng::new(seed);
    let mut q: Vec<f64> = (0..dim).map(|_| rng.normal()).collect();
    // No net motion: the translations are zero modes that only slow the iteration.
    for a in 0..D {
        let mean = (0..n).map(|i| q[i * D + a]).sum::<f64>() / n as f64;
        for i in 0..n {
            q[i * D + a] -= mean;
        }
    }
    normalise(&mut q);
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(steps);
    let (mut alpha, mut beta) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    for _ in 0..steps {
        let mut w = apply(&q)?;
        let a = dot(&w, &q);
        alpha.push(a);
        basis.push(q.clone());
        // Full reorthogonalisation, twice (classical Gram-Schmidt repeated).
        for _ in 0..2 {
            for b in &basis {
                let c = dot(&w, b);
                for (x, y) in w.iter_mut().zip(b) {
                    *x -= c * y;
                }
            }
        }
        let norm = dot(&w, &w).sqrt();
        if !norm.is_finite() {
            return Err(CoreError::invalid("spectrum", "finite rates near the state (the linearisation failed)"));
        }
        if norm < 1e-12 * alpha.iter().map(|x: &f64| x.abs()).fold(1e-300, f64::max) {
            break;
        }
        beta.push(norm);
        q = w.iter().map(|x| x / norm).collect();
    }
    let m = alpha.len();
    let mut tridiagonal = vec![vec![0.0; m]; m];
    for i in 0..m {
        tridiagonal[i][i] = alpha[i];
        if i + 1 < m {
            tridiagonal[i][i + 1] = beta[i];
            tridiagonal[i + 1][i] = beta[i];
        }
    }
    let values = symmetric_eigenvalues(tridiagonal);
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok((min, max))
}

/// The eigenvalues of a symmetric matrix, by cyclic Jacobi rotations (small matrices: the
/// Lanczos tridiagonal, a lattice mode's D x D block).
pub fn symmetric_eigenvalues(mut a: Vec<Vec<f64>>) -> Vec<f64> {
    let n = a.len();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let scale: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>().max(f64::MIN_POSITIVE);
        if off <= 1e-30 * scale {
            break;
        }
        for p in 0..n {
            for q in (p + 1)..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n).map(|i| a[i][i]).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn normalise(v: &mut [f64]) {
    let norm = dot(v, v).sqrt();
    if norm > 0.0 {
        v.iter_mut().for_each(|x| *x /= norm);
    }
}
