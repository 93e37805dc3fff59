//! The tensile instability's linear theory on a chain (Swegle et al. 1995; THEORY.md 16.2),
//! in closed form and independent of the kernel code and of the lattice sums of
//! [`super::lattice`], so that each checks the other.
//!
//! A periodic chain of particles of mass `m` at spacing `a`, a barotropic fluid
//! (`Phi = sum_i m e(rho_i)`, `p = de/drho = P/rho^2`), Lucy's 1D weight function
//! `w(r) = (5/4h)(1 + 3r/h)(1 - r/h)^3` and optionally the core potential
//! `phi(r) = eps (1 - r^2/sigma^2)^4` (THEORY.md 7.1). A displacement `u_j = U cos(k j a)`
//! oscillates at
//!
//! ```text
//! omega^2(k) = 4 m p sum_n (1 - cos kna) w''(na) + 4 m^2 p' [sum_n w'(na) sin kna]^2
//!            + (2/m) sum_n (1 - cos kna) phi''(na),                 n = 1, 2, ...
//! ```
//!
//! (the first term from the second-order change of the densities, `(1/2) sum_j m w''
//! (u_i - u_j)^2`, times `m p`; the second from the first-order change
//! `delta rho_i = 2 m U sum_n w'(na) sin(kna)` times `m p'/2`; the third the pair Hessian of
//! the core). At the zone boundary `k = pi/a` the sines vanish, and with `h < 3a` only the
//! nearest neighbours count: `omega^2 = 8 m p w''(a) + (4/m) phi''(a)`. Without a core the
//! chain is unstable when `P w''(a) < 0` (Swegle's criterion, `sigma = -P` the stress).

use isomorph_core::{CoreError, Result};

/// A periodic chain of one barotropic fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain {
    /// Particle mass.
    pub mass: f64,
    /// Spacing.
    pub spacing: f64,
    /// Lucy's smoothing length.
    pub h: f64,
    /// The core potential's `(eps, sigma)`, if any.
    pub core: Option<(f64, f64)>,
}

/// Lucy's 1D weight function and its first two derivatives at `r >= 0`, in closed form.
pub fn lucy_1d(r: f64, h: f64) -> (f64, f64, f64) {
    if r >= h {
        return (0.0, 0.0, 0.0);
    }
    let c = 5.0 / (4.0 * h);
    let x = r / h;
    let value = c * (1.0 + 3.0 * x) * (1.0 - x).powi(3);
    let first = -12.0 * c * x * (1.0 - x).powi(2) / h;
    let second = -12.0 * c * (1.0 - x) * (1.0 - 3.0 * x) / (h * h);
    (value, first, second)
}

/// `phi''(r)` of the core potential `eps (1 - r^2/sigma^2)^4`.
pub fn core_second_derivative(r: f64, eps: f64, sigma: f64) -> f64 {
    if r >= sigma {
        return 0.0;
    }
    let s = 1.0 - r * r / (sigma * sigma);
    -8.0 * eps / (sigma * sigma) * s.powi(3) + 48.0 * eps * r * r / sigma.powi(4) * s * s
}

impl Chain {
    /// Checks the chain's numbers.
    pub fn new(mass: f64, spacing: f64, h: f64, core: Option<(f64, f64)>) -> Result<Self> {
        for (name, v) in [("mass", mass), ("spacing", spacing), ("h", h)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CoreError::invalid(name, format!("a finite number > 0, got {v}")));
            }
        }
        if let Some((eps, sigma)) = core
            && !(eps.is_finite() && eps >= 0.0 && sigma.is_finite() && sigma > 0.0)
        {
            return Err(CoreError::invalid("core", format!("eps >= 0 and sigma > 0, got {eps} and {sigma}")));
        }
        Ok(Self { mass, spacing, h, core })
    }

    /// The neighbour distances `n a` inside the range of kernel and core, `n = 1, 2, ...`.
    fn distances(&self) -> impl Iterator<Item = f64> + '_ {
        let range = self.h.max(self.core.map_or(0.0, |c| c.1));
        (1..).map(|n| n as f64 * self.spacing).take_while(move |&r| r < range)
    }

    /// The smooth-particle density of the perfect chain, self term included.
    pub fn density(&self) -> f64 {
        self.mass * (lucy_1d(0.0, self.h).0 + 2.0 * self.distances().map(|r| lucy_1d(r, self.h).0).sum::<f64>())
    }

    /// `omega^2(k)` for `p = P/rho^2` and `dp = dp/drho` at the chain's density.
    pub fn omega2(&self, k: f64, p: f64, dp: f64) -> f64 {
        let m = self.mass;
        let (mut a, mut s, mut core) = (0.0, 0.0, 0.0);
        for r in self.distances() {
            let (_, w1, w2) = lucy_1d(r, self.h);
            let c = 1.0 - (k * r).cos();
            a += c * w2;
            s += w1 * (k * r).sin();
            if let Some((eps, sigma)) = self.core {
                core += c * core_second_derivative(r, eps, sigma);
            }
        }
        4.0 * m * p * a + 4.0 * m * m * dp * s * s + 2.0 * core / m
    }

    /// The fastest growth rate `sqrt(-min omega^2)` over the wave numbers of a periodic chain
    /// of `count` particles, and the wave number where it is (`None` if every mode is stable).
    pub fn fastest_growth(&self, count: usize, p: f64, dp: f64) -> (f64, Option<f64>) {
        let length = count as f64 * self.spacing;
        let mut worst = (0.0, None);
        for n in 1..=count / 2 {
            let k = 2.0 * std::f64::consts::PI * n as f64 / length;
            let w2 = self.omega2(k, p, dp);
            if w2 < 0.0 && (-w2).sqrt() > worst.0 {
                worst = ((-w2).sqrt(), Some(k));
            }
        }
        worst
    }

    /// Swegle's criterion at the zone boundary: `omega^2(pi/a) = 8 m p w''(a) + (4/m) phi''(a)`
    /// when only the nearest neighbours count (`1 - cos(n pi)` leaves the odd `n`, and the
    /// third neighbours are out of range when `h` and `sigma` are at most `3a`), else `None`.
    pub fn zone_boundary_nearest(&self, p: f64) -> Option<f64> {
        if self.h > 3.0 * self.spacing || self.core.is_some_and(|c| c.1 > 3.0 * self.spacing) {
            return None;
        }
        let (_, _, w2) = lucy_1d(self.spacing, self.h);
        let core = self.core.map_or(0.0, |(eps, sigma)| core_second_derivative(self.spacing, eps, sigma));
        Some(8.0 * self.mass * p * w2 + 4.0 * core / self.mass)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_form_kernel_matches_finite_differences_and_integrates_to_one() {
        let h = 2.5;
        for r in [0.1, 0.7, 1.3, 2.2] {
            let step = 1e-5;
            let (v, w1, w2) = lucy_1d(r, h);
            let (vp, w1p, _) = lucy_1d(r + step, h);
            let (vm, w1m, _) = lucy_1d(r - step, h);
            assert!(((vp - vm) / (2.0 * step) - w1).abs() < 1e-8 && v > 0.0);
            assert!(((w1p - w1m) / (2.0 * step) - w2).abs() < 1e-8);
        }
        let cells = 20_000;
        let dr = h / cells as f64;
        let integral: f64 = (0..cells).map(|i| 2.0 * lucy_1d((i as f64 + 0.5) * dr, h).0 * dr).sum();
        assert!((integral - 1.0).abs() < 1e-8, "{integral}");
    }

    #[test]
    fn the_zone_boundary_mode_follows_the_nearest_neighbours_and_the_sign_of_p_w2() {
        let chain = Chain::new(1.0, 1.0, 2.5, None).expect("chain");
        let k = std::f64::consts::PI;
        for p in [-0.1, 0.1] {
            let nearest = chain.zone_boundary_nearest(p).expect("h < 3a");
            assert!((chain.omega2(k, p, 1.0) - nearest).abs() < 1e-12);
            // w''(a) > 0 at a = 0.4 h, beyond the inflection point h/3: tension unstable.
            assert_eq!(nearest < 0.0, p < 0.0);
        }
    }
}
