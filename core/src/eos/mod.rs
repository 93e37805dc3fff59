//! Equations of state: barotropic `P(rho)` ([`EquationOfState`]) for the Hamiltonian fluids
//! both twins share, and thermal `P(rho, e)` ([`thermal::ThermalEos`]) for the continuum
//! engine. They live in the core, below both engines, because each engine's model is the
//! other's twin: the SPAM fluid's `P(rho)` is the embedded-atom embedding `F = m e(rho)`.
//!
//! Each barotropic EOS knows its pressure `P(rho)` and specific energy
//! `e(rho) = integral P/rho^2 d rho`, the energy that makes barotropic SPAM Hamiltonian
//! (THEORY.md 4.1, 6.3). The constant of integration each type uses is stated on the type; the
//! EAM twin's energy offset depends on it only through the twin's own embedding, which is
//! built from the same `e`.
//!
//! | type | `P(rho)` | `e(rho)` | `e = 0` at |
//! |---|---|---|---|
//! | [`LucyFluid`] | `rho^2/2` | `rho/2` | `rho = 0` |
//! | [`CubicFluid`] | `rho^3 - rho0 rho^2` | `(rho - rho0)^2/2` | `rho = rho0` |
//! | [`Polytrope`] | `K rho^gamma` | `K rho^(gamma-1)/(gamma-1)`; `K ln rho` if `gamma = 1` | `rho -> 0` (`gamma > 1`), `rho = 1` (`gamma = 1`) |
//! | [`Tait`] | `B[(rho/rho0)^gamma - 1]` | `B[rho^(gamma-1)/(rho0^gamma (gamma-1)) + 1/rho]`; `B[ln(rho)/rho0 + 1/rho]` if `gamma = 1` | as written |
//! | [`Tabulated`] | a monotone cubic through the table | exact integral of that cubic over `P/rho^2` | the first table density |
//! | [`SetflEos`] | `rho^2 F'(rho - f(0))/m` from a setfl file | `F(rho - f(0))/m` | as the file's `F` |
//!
//! Every EOS has a [`domain`](EquationOfState::domain); densities outside it (and `rho <= 0`
//! or non-finite ones, for every EOS) are errors from the `checked_*` methods and from the
//! engines, never NaN.

mod barotropic;
mod setfl_eos;
mod tabulated;
pub mod thermal;

pub use barotropic::{CubicFluid, LucyFluid, Polytrope, Tait};
pub use setfl_eos::SetflEos;
pub use tabulated::Tabulated;
pub use thermal::{AnyThermalEos, CaloricBarotrope, IdealGas, ThermalEos};

use crate::{CoreError, Result};

/// A barotropic equation of state `P(rho)` with its specific energy
/// `e(rho) = integral P/rho^2 d rho`, the energy that makes SPAM Hamiltonian.
///
/// The unchecked methods are for densities inside [`domain`](Self::domain) (the engines check
/// each density first); outside it they return a finite but meaningless value or NaN. Use
/// the `checked_*` methods for densities that may be out of range.
pub trait EquationOfState: Send + Sync + std::fmt::Debug {
    /// The pressure.
    fn pressure(&self, rho: f64) -> f64;
    /// The specific energy (up to the constant of integration the type documents).
    fn specific_energy(&self, rho: f64) -> f64;
    /// `P/rho^2`, the per-particle factor of SPAM's pair term and (times `m`) the EAM twin's
    /// `F'(rho)`: `P / (rho * rho)` unless a type says otherwise. Both engines use this one
    /// function, so their arithmetic is the same.
    #[inline(always)]
    fn pressure_over_rho2(&self, rho: f64) -> f64 {
        let p = self.pressure(rho);
        p / (rho * rho)
    }
    /// `de/drho` in closed form where the type has one (`rho - rho0` for the cubic fluid);
    /// mathematically equal to `P/rho^2`, but rounded differently. Defaults to
    /// [`pressure_over_rho2`](Self::pressure_over_rho2).
    #[inline(always)]
    fn specific_energy_derivative(&self, rho: f64) -> f64 {
        self.pressure_over_rho2(rho)
    }
    /// The densities `[lo, hi]` where `P` and `e` are defined; `rho > 0` is required besides.
    fn domain(&self) -> (f64, f64) {
        (0.0, f64::INFINITY)
    }
    /// `Ok` if `rho` is finite, `> 0` and inside [`domain`](Self::domain).
    #[inline]
    fn check_density(&self, rho: f64) -> Result<()> {
        let (lo, hi) = self.domain();
        if rho.is_finite() && rho > 0.0 && rho >= lo && rho <= hi {
            Ok(())
        } else {
            Err(out_of_domain(rho, lo, hi, &self.describe()))
        }
    }
    /// The pressure, or an error for a density outside the domain or a non-finite result.
    fn checked_pressure(&self, rho: f64) -> Result<f64> {
        self.check_density(rho)?;
        finite(self.pressure(rho), "P", rho, &self.describe())
    }
    /// The specific energy, or an error for a density outside the domain or a non-finite result.
    fn checked_specific_energy(&self, rho: f64) -> Result<f64> {
        self.check_density(rho)?;
        finite(self.specific_energy(rho), "e", rho, &self.describe())
    }
    /// A short description for reports.
    fn describe(&self) -> String;
    /// Checks parameters; called once when an engine is built.
    fn validate(&self) -> Result<()> {
        Ok(())
    }
}

/// A per-particle factor an engine derives from an equation of state (`P/rho^2`, `F'`) at
/// step `at.0`, time `at.1`: `value` if the particle's state passed the domain check `domain`
/// and the value is finite; otherwise an instability naming the particle, its state (`found`,
/// written only then) and the reason. The one check every engine makes before a pair loop, so
/// an out-of-range state is an error, never a NaN.
#[inline]
pub fn particle_factor(
    domain: Result<()>,
    value: f64,
    name: &str,
    particle: usize,
    found: impl FnOnce() -> String,
    at: (u64, f64),
) -> Result<f64> {
    if domain.is_ok() && value.is_finite() {
        return Ok(value);
    }
    let why = match domain {
        Err(e) => e.to_string(),
        Ok(()) => format!("{name} = {value}"),
    };
    Err(CoreError::Unstable {
        step: at.0,
        time: at.1,
        reason: format!(
            "particle {particle}: {} is outside the range of its equation of state ({why}); the state has left the equation of state's range",
            found()
        ),
    })
}

/// `out[i] = factor(i, inputs[i])` for every particle, in parallel pieces of a fixed size;
/// the error, if any, is the one of the lowest particle, as a serial loop would report it, so
/// neither the values nor the error depend on the number of threads.
pub fn per_particle<F>(inputs: &[f64], out: &mut Vec<f64>, factor: F) -> Result<()>
where
    F: Fn(usize, f64) -> Result<f64> + Sync,
{
    use rayon::prelude::*;
    const PIECE: usize = crate::ELEMENT_PIECE;
    out.resize(inputs.len(), 0.0);
    let outcomes: Vec<Result<()>> = out
        .par_chunks_mut(PIECE)
        .zip(inputs.par_chunks(PIECE))
        .enumerate()
        .map(|(c, (out, inputs))| {
            for (k, (o, &x)) in out.iter_mut().zip(inputs).enumerate() {
                *o = factor(c * PIECE + k, x)?;
            }
            Ok(())
        })
        .collect();
    outcomes.into_iter().collect()
}

pub(crate) fn out_of_domain(rho: f64, lo: f64, hi: f64, what: &str) -> CoreError {
    let range = if lo > 0.0 || hi.is_finite() { format!("[{lo}, {hi}]") } else { "rho > 0".to_string() };
    CoreError::invalid("rho", format!("a finite density in the domain {range} of {what}, got {rho}"))
}

pub(crate) fn finite(value: f64, name: &str, rho: f64, what: &str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::invalid("rho", format!("a density where {what} is finite; {name}({rho}) = {value}")))
    }
}

pub(crate) fn require(field: &str, ok: bool, expected: &str, got: f64) -> Result<()> {
    if ok { Ok(()) } else { Err(CoreError::invalid(field, format!("{expected}, got {got}"))) }
}

/// Any of the equations of state above, as a scene's `model.eos` names them.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyEos {
    /// [`LucyFluid`].
    Lucy(LucyFluid),
    /// [`CubicFluid`].
    Cubic(CubicFluid),
    /// [`Polytrope`].
    Polytrope(Polytrope),
    /// [`Tait`].
    Tait(Tait),
    /// [`Tabulated`].
    Tabulated(Tabulated),
    /// [`SetflEos`].
    Setfl(SetflEos),
}

macro_rules! dispatch {
    ($self:ident, $e:ident => $body:expr) => {
        match $self {
            AnyEos::Lucy($e) => $body,
            AnyEos::Cubic($e) => $body,
            AnyEos::Polytrope($e) => $body,
            AnyEos::Tait($e) => $body,
            AnyEos::Tabulated($e) => $body,
            AnyEos::Setfl($e) => $body,
        }
    };
}

impl EquationOfState for AnyEos {
    #[inline]
    fn pressure(&self, rho: f64) -> f64 {
        dispatch!(self, e => e.pressure(rho))
    }
    #[inline]
    fn specific_energy(&self, rho: f64) -> f64 {
        dispatch!(self, e => e.specific_energy(rho))
    }
    #[inline]
    fn pressure_over_rho2(&self, rho: f64) -> f64 {
        dispatch!(self, e => e.pressure_over_rho2(rho))
    }
    #[inline]
    fn specific_energy_derivative(&self, rho: f64) -> f64 {
        dispatch!(self, e => e.specific_energy_derivative(rho))
    }
    fn domain(&self) -> (f64, f64) {
        dispatch!(self, e => e.domain())
    }
    fn describe(&self) -> String {
        dispatch!(self, e => e.describe())
    }
    fn validate(&self) -> Result<()> {
        dispatch!(self, e => e.validate())
    }
}
