//! Equations of state for barotropic smooth-particle fluids.

use isomorph_core::Result;

/// A barotropic equation of state `P(rho)` with its specific energy
/// `e(rho) = integral P/rho^2 d rho`, the energy that makes SPAM Hamiltonian.
pub trait EquationOfState: Send + Sync + std::fmt::Debug {
    /// The pressure.
    fn pressure(&self, rho: f64) -> f64;
    /// The specific energy (up to the constant of integration the type documents).
    fn specific_energy(&self, rho: f64) -> f64;
    /// A short description for reports.
    fn describe(&self) -> String;
    /// Checks parameters; called once when an engine is built.
    fn validate(&self) -> Result<()> {
        Ok(())
    }
}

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

    fn describe(&self) -> String {
        "P = rho^2/2 (Lucy fluid)".into()
    }
}
