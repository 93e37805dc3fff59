//! Lucy's weight function, normalised in one, two and three dimensions.
//!
//! `w(r) = C_D (1 + 3x)(1 - x)^3` for `x = r/h < 1`, zero beyond. The hot loops only ever
//! see `r^2`, so the kernel offers `value_r2` and `derivative_over_r_r2`: both clamp
//! `1 - x` at zero instead of branching on the cutoff, which keeps pair loops branch-free.

use crate::error::CoreError;
use std::f64::consts::PI;

/// A radial weight function with compact support, as SPAM and the Lucy pair potential use it.
pub trait WeightFunction: Clone + Send + Sync + std::fmt::Debug {
    /// The smoothing length, which is also the support radius: the function and its
    /// derivatives vanish for `r >= h`.
    fn h(&self) -> f64;
    /// `w(r)`.
    fn value(&self, r: f64) -> f64;
    /// `dw/dr`.
    fn derivative(&self, r: f64) -> f64;
    /// `d^2 w / dr^2`.
    fn second_derivative(&self, r: f64) -> f64;
    /// `w` as a function of the squared distance, zero at and beyond the support.
    fn value_r2(&self, r2: f64) -> f64;
    /// `w'(r)/r` as a function of the squared distance, zero at and beyond the support.
    /// Multiplying it by a displacement gives the gradient without a division.
    fn derivative_over_r_r2(&self, r2: f64) -> f64;
}

/// Lucy's quartic weight function in `D` dimensions (`D` = 1, 2 or 3).
///
/// ```
/// use isomorph_core::kernel::{Lucy, WeightFunction};
/// let w = Lucy::new(2, 3.0).expect("h > 0");
/// assert!((w.value(0.0) - 5.0 / (std::f64::consts::PI * 9.0)).abs() < 1e-15);
/// assert_eq!(w.value(3.0), 0.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Lucy {
    h: f64,
    inv_h: f64,
    norm: f64,
    /// `-12 C_D / h^2`, the factor of `w'(r)/r = -(12 C_D/h^2)(1-x)^2`.
    derivative_over_r_factor: f64,
    dimension: usize,
}

impl Lucy {
    /// Builds the kernel for smoothing length `h` in `dimension` dimensions.
    pub fn new(dimension: usize, h: f64) -> Result<Self, CoreError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(CoreError::invalid("h", format!("a finite smoothing length > 0, got {h}")));
        }
        let norm = match dimension {
            1 => 5.0 / (4.0 * h),
            2 => 5.0 / (PI * h * h),
            3 => 105.0 / (16.0 * PI * h * h * h),
            d => return Err(CoreError::invalid("dimension", format!("1, 2 or 3, got {d}"))),
        };
        Ok(Self { h, inv_h: 1.0 / h, norm, derivative_over_r_factor: -12.0 * norm / (h * h), dimension })
    }

    /// The normalisation constant `C_D`.
    pub fn normalisation(&self) -> f64 {
        self.norm
    }

    /// The dimension the kernel is normalised in.
    pub fn dimension(&self) -> usize {
        self.dimension
    }
}

impl WeightFunction for Lucy {
    fn h(&self) -> f64 {
        self.h
    }

    fn value(&self, r: f64) -> f64 {
        self.value_r2(r * r)
    }

    fn derivative(&self, r: f64) -> f64 {
        self.derivative_over_r_r2(r * r) * r
    }

    fn second_derivative(&self, r: f64) -> f64 {
        let x = r * self.inv_h;
        let q = (1.0 - x).max(0.0);
        -12.0 * self.norm * self.inv_h * self.inv_h * q * (1.0 - 3.0 * x)
    }

    #[inline(always)]
    fn value_r2(&self, r2: f64) -> f64 {
        let x = r2.sqrt() * self.inv_h;
        let q = (1.0 - x).max(0.0);
        self.norm * (1.0 + 3.0 * x) * (q * q * q)
    }

    #[inline(always)]
    fn derivative_over_r_r2(&self, r2: f64) -> f64 {
        let x = r2.sqrt() * self.inv_h;
        let q = (1.0 - x).max(0.0);
        self.derivative_over_r_factor * (q * q)
    }
}
