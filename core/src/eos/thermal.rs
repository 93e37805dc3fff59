//! Thermal equations of state `P(rho, e)` with their caloric side `T(rho, e)`, for the
//! continuum engine, whose specific energy is an evolved variable.

use super::{AnyEos, EquationOfState};
use crate::{CoreError, Result};

/// An equation of state `P(rho, e)` with its caloric side `T(rho, e)`, for fluids whose
/// specific energy is an evolved variable. Boltzmann's constant and the particle mass are 1
/// in the temperature's units, so `c_v` is per unit mass.
pub trait ThermalEos: Send + Sync + std::fmt::Debug {
    /// The pressure.
    fn pressure(&self, rho: f64, e: f64) -> f64;
    /// The temperature.
    fn temperature(&self, rho: f64, e: f64) -> f64;
    /// The specific heat at constant volume, `de/dT` at fixed `rho` (constant here).
    fn heat_capacity(&self) -> f64;
    /// The specific energy at density `rho` and temperature `t`.
    fn specific_energy_at(&self, rho: f64, t: f64) -> f64;
    /// The adiabatic (fixed-entropy) sound speed squared, `(dP/drho)_s`.
    fn sound_speed_squared(&self, rho: f64, e: f64) -> f64;
    /// `Ok` if `(rho, e)` is a state the equation of state is defined at.
    fn check_state(&self, rho: f64, e: f64) -> Result<()>;
    /// A short description for reports.
    fn describe(&self) -> String;
    /// Checks parameters; called once when an engine is built.
    fn validate(&self) -> Result<()>;
    /// The specific energy the density alone fixes, `e(rho)` with `P = P(rho)`, when the
    /// pressure does not depend on `e` (a barotropic fluid carrying heat); `None` otherwise.
    fn mechanical_energy(&self, _rho: f64) -> Option<f64> {
        None
    }
}

/// The ideal gas `P = (gamma - 1) rho e`, `T = (gamma - 1) e`, `c_v = 1/(gamma - 1)`,
/// `c^2 = gamma P/rho`. In 2D with `k = m = 1` the monatomic gas has `gamma = 2`: `P = rho e`,
/// `e = T` (THEORY.md 8.1, 15.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdealGas {
    /// The ratio of specific heats, `> 1`.
    pub gamma: f64,
}

impl ThermalEos for IdealGas {
    #[inline(always)]
    fn pressure(&self, rho: f64, e: f64) -> f64 {
        (self.gamma - 1.0) * rho * e
    }
    #[inline(always)]
    fn temperature(&self, _rho: f64, e: f64) -> f64 {
        (self.gamma - 1.0) * e
    }
    fn heat_capacity(&self) -> f64 {
        1.0 / (self.gamma - 1.0)
    }
    fn specific_energy_at(&self, _rho: f64, t: f64) -> f64 {
        t / (self.gamma - 1.0)
    }
    fn sound_speed_squared(&self, _rho: f64, e: f64) -> f64 {
        self.gamma * (self.gamma - 1.0) * e
    }
    fn check_state(&self, rho: f64, e: f64) -> Result<()> {
        if !(rho.is_finite() && rho > 0.0) {
            return Err(CoreError::invalid("rho", format!("a finite density > 0, got {rho}")));
        }
        if !(e.is_finite() && e >= 0.0) {
            return Err(CoreError::invalid(
                "specific energy",
                format!("a finite specific energy >= 0 for the ideal gas, got {e}"),
            ));
        }
        Ok(())
    }
    fn describe(&self) -> String {
        format!("ideal gas P = (gamma - 1) rho e, gamma = {}", self.gamma)
    }
    fn validate(&self) -> Result<()> {
        if self.gamma.is_finite() && self.gamma > 1.0 {
            Ok(())
        } else {
            Err(CoreError::invalid(
                "model.eos.gamma",
                format!("a finite ratio of specific heats > 1, got {}", self.gamma),
            ))
        }
    }
}

/// A barotropic fluid that also carries heat: `P = P(rho)` of any barotropic equation of
/// state, `e = e_baro(rho) + c_v T`. In the continuum, compression stores `P/rho^2 d rho` in
/// `e_baro`, so the temperature changes only by viscous heating and conduction, and the sound
/// speed is `sqrt(dP/drho)`. (Hoover's symmetric work term shares a pair's work equally, so
/// per particle `T` moves a little under compression; its mass-weighted sum does not.) This
/// is the fluid in which a temperature profile at rest stays at rest (no thermal pressure)
/// and decays at `kappa k^2/(rho c_v)`.
#[derive(Clone, Debug, PartialEq)]
pub struct CaloricBarotrope {
    /// The mechanical equation of state.
    pub eos: AnyEos,
    /// The specific heat, `> 0`.
    pub c_v: f64,
}

impl CaloricBarotrope {
    /// `Ok` for a finite specific heat `c_v > 0`.
    pub fn validate_heat_capacity(c_v: f64) -> Result<()> {
        if c_v.is_finite() && c_v > 0.0 {
            Ok(())
        } else {
            Err(CoreError::invalid("model.eos.c_v", format!("a finite specific heat > 0, got {c_v}")))
        }
    }
}

impl ThermalEos for CaloricBarotrope {
    #[inline(always)]
    fn pressure(&self, rho: f64, _e: f64) -> f64 {
        self.eos.pressure(rho)
    }
    #[inline(always)]
    fn temperature(&self, rho: f64, e: f64) -> f64 {
        (e - self.eos.specific_energy(rho)) / self.c_v
    }
    fn heat_capacity(&self) -> f64 {
        self.c_v
    }
    fn specific_energy_at(&self, rho: f64, t: f64) -> f64 {
        self.eos.specific_energy(rho) + self.c_v * t
    }
    fn sound_speed_squared(&self, rho: f64, _e: f64) -> f64 {
        // A central difference; the barotropic trait has P(rho) only.
        let (lo, hi) = self.eos.domain();
        let step = 1e-5 * rho;
        let (a, b) = ((rho - step).max(lo.max(f64::MIN_POSITIVE)), (rho + step).min(hi));
        if b > a { (self.eos.pressure(b) - self.eos.pressure(a)) / (b - a) } else { 0.0 }
    }
    fn check_state(&self, rho: f64, e: f64) -> Result<()> {
        self.eos.check_density(rho)?;
        if e.is_finite() {
            Ok(())
        } else {
            Err(CoreError::invalid("specific energy", format!("a finite specific energy, got {e}")))
        }
    }
    fn describe(&self) -> String {
        format!("{} with heat, c_v = {}", self.eos.describe(), self.c_v)
    }
    #[inline]
    fn mechanical_energy(&self, rho: f64) -> Option<f64> {
        Some(self.eos.specific_energy(rho))
    }
    fn validate(&self) -> Result<()> {
        self.eos.validate()?;
        Self::validate_heat_capacity(self.c_v)
    }
}

/// Any thermal equation of state a scene can name.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyThermalEos {
    /// [`IdealGas`].
    IdealGas(IdealGas),
    /// [`CaloricBarotrope`].
    Caloric(CaloricBarotrope),
}

macro_rules! dispatch {
    ($self:ident, $e:ident => $body:expr) => {
        match $self {
            AnyThermalEos::IdealGas($e) => $body,
            AnyThermalEos::Caloric($e) => $body,
        }
    };
}

impl ThermalEos for AnyThermalEos {
    #[inline]
    fn pressure(&self, rho: f64, e: f64) -> f64 {
        dispatch!(self, x => x.pressure(rho, e))
    }
    #[inline]
    fn temperature(&self, rho: f64, e: f64) -> f64 {
        dispatch!(self, x => x.temperature(rho, e))
    }
    fn heat_capacity(&self) -> f64 {
        dispatch!(self, x => x.heat_capacity())
    }
    fn specific_energy_at(&self, rho: f64, t: f64) -> f64 {
        dispatch!(self, x => x.specific_energy_at(rho, t))
    }
    fn sound_speed_squared(&self, rho: f64, e: f64) -> f64 {
        dispatch!(self, x => x.sound_speed_squared(rho, e))
    }
    fn check_state(&self, rho: f64, e: f64) -> Result<()> {
        dispatch!(self, x => x.check_state(rho, e))
    }
    fn describe(&self) -> String {
        dispatch!(self, x => x.describe())
    }
    fn validate(&self) -> Result<()> {
        dispatch!(self, x => x.validate())
    }
    #[inline]
    fn mechanical_energy(&self, rho: f64) -> Option<f64> {
        dispatch!(self, x => x.mechanical_energy(rho))
    }
}
