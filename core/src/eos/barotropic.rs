//! The closed-form barotropic equations of state.

use super::{EquationOfState, require};
use crate::Result;

/// `P = rho^2 / 2`, `e = rho / 2`: the Lucy fluid, isomorphic to MD with `phi = m^2 w`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LucyFluid;

impl EquationOfState for LucyFluid {
    #[inline(always)]
    fn pressure(&self, rho: f64) -> f64 {
        0.5 * rho * rho
    }

    #[inline(always)]
    fn specific_energy(&self, rho: f64) -> f64 {
        0.5 * rho
    }

    #[inline(always)]
    fn specific_energy_derivative(&self, _rho: f64) -> f64 {
        0.5
    }

    fn describe(&self) -> String {
        "P = rho^2/2 (Lucy fluid)".into()
    }
}

/// `P = rho^3 - rho0 rho^2 = rho^2 (rho - rho0)`, `e = (rho - rho0)^2 / 2`: the self-bound
/// embedded-atom fluid of the water column (THEORY.md 4.3, 14.1). The constant makes `e(rho0) = 0`
/// (the bare integral `rho^2/2 - rho0 rho` is `e - rho0^2/2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicFluid {
    /// The zero-pressure density `rho0 >= 0`.
    pub rho0: f64,
}

impl EquationOfState for CubicFluid {
    #[inline(always)]
    fn pressure(&self, rho: f64) -> f64 {
        rho * rho * (rho - self.rho0)
    }

    #[inline(always)]
    fn specific_energy(&self, rho: f64) -> f64 {
        let d = rho - self.rho0;
        0.5 * d * d
    }

    #[inline(always)]
    fn specific_energy_derivative(&self, rho: f64) -> f64 {
        rho - self.rho0
    }

    fn describe(&self) -> String {
        format!("P = rho^3 - rho0 rho^2, rho0 = {}", self.rho0)
    }

    fn validate(&self) -> Result<()> {
        require("model.eos.rho0", self.rho0.is_finite() && self.rho0 >= 0.0, "a finite density >= 0", self.rho0)
    }
}

/// `P = K rho^gamma` (isentropic ideal gas), `e = K rho^(gamma-1)/(gamma-1)` (zero as
/// `rho -> 0` for `gamma > 1`, as `rho -> infinity` for `gamma < 1`); for `gamma = 1` (isothermal) `e = K ln rho` (zero at `rho = 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polytrope {
    /// `K > 0`.
    pub k: f64,
    /// `gamma > 0`.
    pub gamma: f64,
}

impl EquationOfState for Polytrope {
    #[inline(always)]
    fn pressure(&self, rho: f64) -> f64 {
        self.k * rho.powf(self.gamma)
    }

    #[inline(always)]
    fn specific_energy(&self, rho: f64) -> f64 {
        if self.gamma == 1.0 { self.k * rho.ln() } else { self.k * rho.powf(self.gamma - 1.0) / (self.gamma - 1.0) }
    }

    #[inline(always)]
    fn specific_energy_derivative(&self, rho: f64) -> f64 {
        self.k * rho.powf(self.gamma - 2.0)
    }

    fn describe(&self) -> String {
        format!("P = K rho^gamma, K = {}, gamma = {}", self.k, self.gamma)
    }

    fn validate(&self) -> Result<()> {
        require("model.eos.k", self.k.is_finite() && self.k > 0.0, "a finite K > 0", self.k)?;
        require("model.eos.gamma", self.gamma.is_finite() && self.gamma > 0.0, "a finite gamma > 0", self.gamma)
    }
}

/// Tait's `P = B[(rho/rho0)^gamma - 1]`, with
/// `e = B[rho^(gamma-1)/(rho0^gamma (gamma-1)) + 1/rho]` (for `gamma = 1`:
/// `B[ln(rho)/rho0 + 1/rho]`), the constant of integration as written (none added).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    /// `B > 0`.
    pub b: f64,
    /// The reference density `rho0 > 0` (where `P = 0`).
    pub rho0: f64,
    /// `gamma > 0` (7 for water).
    pub gamma: f64,
}

impl EquationOfState for Tait {
    #[inline(always)]
    fn pressure(&self, rho: f64) -> f64 {
        self.b * ((rho / self.rho0).powf(self.gamma) - 1.0)
    }

    #[inline(always)]
    fn specific_energy(&self, rho: f64) -> f64 {
        if self.gamma == 1.0 {
            self.b * (rho.ln() / self.rho0 + 1.0 / rho)
        } else {
            // rho^(gamma-1)/rho0^gamma = (rho/rho0)^gamma / rho, better scaled.
            self.b * ((rho / self.rho0).powf(self.gamma) / (rho * (self.gamma - 1.0)) + 1.0 / rho)
        }
    }

    fn describe(&self) -> String {
        format!("P = B[(rho/rho0)^gamma - 1] (Tait), B = {}, rho0 = {}, gamma = {}", self.b, self.rho0, self.gamma)
    }

    fn validate(&self) -> Result<()> {
        require("model.eos.b", self.b.is_finite() && self.b > 0.0, "a finite B > 0", self.b)?;
        require("model.eos.rho0", self.rho0.is_finite() && self.rho0 > 0.0, "a finite density > 0", self.rho0)?;
        require("model.eos.gamma", self.gamma.is_finite() && self.gamma > 0.0, "a finite gamma > 0", self.gamma)
    }
}
