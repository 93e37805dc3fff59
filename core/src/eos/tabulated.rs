//! `P(rho)` from a two-column table, interpolated monotonically and integrated exactly.

use super::EquationOfState;
use crate::{CoreError, Result};
use std::path::Path;

/// `P(rho)` from a table, interpolated by a monotone piecewise cubic (Hermite) and integrated
/// exactly for `e`.
///
/// - **Table**: strictly increasing `rho > 0`, finite `P`, non-decreasing `P` (a falling
///   `P(rho)` is a mechanically unstable, spinodal state, and an interpolant through it could
///   not be monotone); at least two points. Densities outside `[rho_first, rho_last]` are
///   errors.
/// - **Interpolant**: node slopes from the parabola through each node and its neighbours
///   (one-sided parabolas at the ends), limited to `[0, 3 min(adjacent secants)]` (Hyman's
///   filter), which keeps the cubic monotone between nodes; it is `C^1`, reproduces
///   quadratics exactly where the filter is inactive, and has an `O(h^3)` error for smooth
///   `P` (the parabola slopes are second-order). Example: a table of the cubic fluid with
///   spacing `h = 10^-3` on `[0.7, 2.5]` is reproduced to `4e-10` in `P` and `5e-13` in `e`
///   (`spam/tests/eos.rs`).
/// - **Energy**: `e(rho) = integral_{rho_first}^{rho} P(s)/s^2 ds` of the interpolant, done in
///   closed form per interval (`ln`, `1/s` and polynomial terms; a series for short
///   steps), cumulative sums precomputed with compensated summation; so `de/drho` equals
///   `P/rho^2` of the interpolant to rounding, and `e(rho_first) = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Tabulated {
    rho: Vec<f64>,
    p: Vec<f64>,
    slope: Vec<f64>,
    /// `e` at each node.
    energy: Vec<f64>,
    source: String,
}

impl Tabulated {
    /// A table from densities and pressures; `source` names it in reports and errors.
    pub fn new(rho: Vec<f64>, p: Vec<f64>, source: impl Into<String>) -> Result<Self> {
        let source = source.into();
        if rho.len() != p.len() {
            return Err(CoreError::invalid(
                "tabulated EOS",
                format!("as many pressures as densities, got {} and {}", rho.len(), p.len()),
            ));
        }
        if rho.len() < 2 {
            return Err(CoreError::invalid(
                "tabulated EOS",
                format!("at least two (rho, P) points, got {} in {source}", rho.len()),
            ));
        }
        for k in 0..rho.len() {
            check_row(rho[k], p[k], (k > 0).then(|| (rho[k - 1], p[k - 1])))
                .map_err(|m| CoreError::invalid(format!("tabulated EOS point {k}"), m))?;
        }
        Self::build(rho, p, source).finite()
    }

    /// Parses a two-column `rho P` table (`#` starts a comment, blank lines are skipped);
    /// errors name `name` and the line.
    pub fn parse(text: &str, name: &str) -> Result<Self> {
        let mut rho = Vec::new();
        let mut p = Vec::new();
        let mut previous: Option<(f64, f64, usize)> = None;
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let content = raw.split('#').next().unwrap_or("");
            let fields: Vec<&str> = content.split_whitespace().collect();
            if fields.is_empty() {
                continue;
            }
            let err = |m: String| CoreError::parse(name, Some(line), m);
            if fields.len() != 2 {
                return Err(err(format!("expected two columns `rho P`, got {}", fields.len())));
            }
            let number = |t: &str, col: &str| -> Result<f64> {
                t.parse::<f64>().map_err(|_| err(format!("{col} must be a number, got {t:?}")))
            };
            let r = number(fields[0], "rho (column 1)")?;
            let q = number(fields[1], "P (column 2)")?;
            check_row(r, q, previous.map(|(a, b, _)| (a, b))).map_err(|m| {
                let m = match previous {
                    Some((_, _, l)) => format!("{m} (previous point on line {l})"),
                    None => m,
                };
                err(m)
            })?;
            previous = Some((r, q, line));
            rho.push(r);
            p.push(q);
        }
        if rho.len() < 2 {
            return Err(CoreError::parse(
                name,
                None,
                format!("a tabulated EOS needs at least two `rho P` lines, found {}", rho.len()),
            ));
        }
        Self::build(rho, p, name.to_string()).finite()
    }

    /// Reads a table file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(name.clone(), e))?;
        Self::parse(&text, &name)
    }

    /// The table's densities.
    pub fn densities(&self) -> &[f64] {
        &self.rho
    }

    /// The table's pressures.
    pub fn pressures(&self) -> &[f64] {
        &self.p
    }

    /// The table, if its interpolant and its energy integral stay finite over its range (a
    /// tiny first density under a finite pressure makes `P/rho^2`, and so `e`, overflow).
    fn finite(self) -> Result<Self> {
        let n = self.rho.len();
        for k in 0..n {
            let mid = if k + 1 < n { 0.5 * self.rho[k] + 0.5 * self.rho[k + 1] } else { self.rho[k] };
            for rho in [self.rho[k], mid] {
                let (p, e) = (self.pressure(rho), self.specific_energy(rho));
                if !(p.is_finite() && e.is_finite() && self.slope[k].is_finite()) {
                    return Err(CoreError::invalid(
                        format!("tabulated EOS {}", self.source),
                        format!(
                            "a table whose interpolated P and e = integral P/rho^2 stay finite; at rho = {rho} (near point {k}) P = {p}, e = {e}: the densities are too small or the pressures too large for doubles"
                        ),
                    ));
                }
            }
        }
        Ok(self)
    }

    fn build(rho: Vec<f64>, p: Vec<f64>, source: String) -> Self {
        let n = rho.len();
        let h: Vec<f64> = rho.windows(2).map(|w| w[1] - w[0]).collect();
        let secant: Vec<f64> = (0..n - 1).map(|k| (p[k + 1] - p[k]) / h[k]).collect();
        let mut slope = vec![0.0; n];
        if n == 2 {
            slope[0] = secant[0];
            slope[1] = secant[0];
        } else {
            for k in 1..n - 1 {
                slope[k] = (h[k] * secant[k - 1] + h[k - 1] * secant[k]) / (h[k - 1] + h[k]);
            }
            slope[0] = ((2.0 * h[0] + h[1]) * secant[0] - h[0] * secant[1]) / (h[0] + h[1]);
            let m = n - 1;
            slope[m] = ((2.0 * h[m - 1] + h[m - 2]) * secant[m - 1] - h[m - 1] * secant[m - 2]) / (h[m - 1] + h[m - 2]);
            // Hyman's filter: 0 <= slope <= 3 min(adjacent secants) keeps each cubic monotone.
            for k in 0..n {
                let left = if k > 0 { secant[k - 1] } else { f64::INFINITY };
                let right = if k < n - 1 { secant[k] } else { f64::INFINITY };
                slope[k] = slope[k].clamp(0.0, 3.0 * left.min(right));
            }
        }
        let mut table = Self { rho, p, slope, energy: vec![0.0; n], source };
        // Cumulative integral with Neumaier's compensated summation.
        let (mut sum, mut carry) = (0.0f64, 0.0f64);
        for k in 0..n - 1 {
            let add = table.interval_integral(k, table.rho[k + 1]);
            let t = sum + add;
            carry += if sum.abs() >= add.abs() { (sum - t) + add } else { (add - t) + sum };
            sum = t;
            table.energy[k + 1] = sum + carry;
        }
        table
    }

    /// The interval `k` with `rho[k] <= x <= rho[k+1]` (clamped to the table).
    #[inline]
    fn interval(&self, x: f64) -> usize {
        let n = self.rho.len();
        self.rho.partition_point(|&r| r <= x).saturating_sub(1).min(n - 2)
    }

    /// Coefficients of `P = c0 + c1 t + c2 t^2 + c3 t^3`, `t = rho - rho[k]`, on interval `k`.
    #[inline]
    fn cubic(&self, k: usize) -> [f64; 4] {
        let h = self.rho[k + 1] - self.rho[k];
        let secant = (self.p[k + 1] - self.p[k]) / h;
        let (d0, d1) = (self.slope[k], self.slope[k + 1]);
        [self.p[k], d0, (3.0 * secant - 2.0 * d0 - d1) / h, (d0 + d1 - 2.0 * secant) / (h * h)]
    }

    /// `integral_{rho[k]}^{x} P(s)/s^2 ds` of interval `k`'s cubic, exactly.
    fn interval_integral(&self, k: usize, x: f64) -> f64 {
        let c = self.cubic(k);
        let a = self.rho[k];
        let t = x - a;
        let u = t / a;
        // I_j = integral_a^x (s - a)^j / s^2 ds.
        let (i0, i1, i2, i3) = if u.abs() <= 0.2 {
            // Series in u = t/a: I1 = sum_{n>=2} (-1)^n (n-1)/n u^n,
            // I2/a = sum_{n>=3} (-1)^(n+1) (n-2)/n u^n, I3/a^2 = sum_{n>=4} (-1)^n (n-3)/n u^n.
            let (mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0);
            let mut un = u; // u^n, starting at n = 1
            let mut sign = -1.0; // (-1)^n at n = 1
            for n in 1..=40 {
                let nf = n as f64;
                if n >= 2 {
                    s1 += sign * (nf - 1.0) / nf * un;
                }
                if n >= 3 {
                    s2 -= sign * (nf - 2.0) / nf * un;
                }
                if n >= 4 {
                    s3 += sign * (nf - 3.0) / nf * un;
                }
                un *= u;
                sign = -sign;
            }
            (t / (a * x), s1, a * s2, a * a * s3)
        } else {
            let l = u.ln_1p();
            let i0 = t / (a * x);
            (
                i0,
                l - t / x,
                t - 2.0 * a * l + a * t / x,
                t * (x + a) / 2.0 - 3.0 * a * t + 3.0 * a * a * l - a * a * t / x,
            )
        };
        c[0] * i0 + c[1] * i1 + c[2] * i2 + c[3] * i3
    }
}

/// Checks one table row against the previous one; the message says what is wrong.
fn check_row(rho: f64, p: f64, previous: Option<(f64, f64)>) -> std::result::Result<(), String> {
    if !rho.is_finite() {
        return Err(format!("rho must be finite, got {rho}"));
    }
    if !p.is_finite() {
        return Err(format!("P must be finite, got {p} at rho = {rho}"));
    }
    if rho <= 0.0 {
        return Err(format!("rho must be > 0 (e = integral P/rho^2 needs it), got {rho}"));
    }
    if let Some((r0, p0)) = previous {
        if rho <= r0 {
            return Err(format!("rho must increase strictly down the table: {rho} follows {r0}"));
        }
        if p < p0 {
            return Err(format!(
                "P(rho) must not decrease (the table is non-monotonic): P = {p} at rho = {rho} after P = {p0} at rho = {r0}; dP/drho < 0 is a mechanically unstable (spinodal) state"
            ));
        }
    }
    Ok(())
}

impl EquationOfState for Tabulated {
    fn pressure(&self, rho: f64) -> f64 {
        let k = self.interval(rho);
        let c = self.cubic(k);
        let t = rho - self.rho[k];
        ((c[3] * t + c[2]) * t + c[1]) * t + c[0]
    }

    fn specific_energy(&self, rho: f64) -> f64 {
        let k = self.interval(rho);
        self.energy[k] + self.interval_integral(k, rho)
    }

    fn domain(&self) -> (f64, f64) {
        (self.rho[0], self.rho[self.rho.len() - 1])
    }

    fn describe(&self) -> String {
        format!(
            "tabulated P(rho) from {} ({} points, rho in [{}, {}])",
            self.source,
            self.rho.len(),
            self.rho[0],
            self.rho[self.rho.len() - 1]
        )
    }
}
