//! The equation of state of a LAMMPS setfl embedding: the converse of the embedded-atom mapping.

use super::{EquationOfState, require};
use crate::Result;
use crate::setfl::{LammpsSpline, Setfl};
use std::path::Path;

/// The EOS of an embedded-atom potential from a LAMMPS setfl file (one element): the converse
/// of the mapping, `e(rho) = F(rho - f(0))/m` and `P = rho^2 F'(rho - f(0))/m`, with `F`
/// interpolated exactly as LAMMPS does ([`LammpsSpline`]), `m` the file's mass and `f(0)` its
/// density function at `r = 0`, the self term that LAMMPS's host density leaves out
/// (THEORY.md 4.7, 6.4). `P/rho^2` is `F'/m` directly, the arithmetic of the MD twin.
/// Domain: host densities `rho - f(0)` in `[0, (Nrho - 1) drho]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SetflEos {
    spline: LammpsSpline,
    mass: f64,
    inv_mass: f64,
    self_density: f64,
    rho_max: f64,
    source: String,
}

impl SetflEos {
    /// The EOS of `setfl`; `source` names it in reports.
    pub fn new(setfl: &Setfl, source: impl Into<String>) -> Result<Self> {
        setfl.validate()?;
        Ok(Self {
            spline: setfl.embedding_spline()?,
            mass: setfl.mass,
            inv_mass: 1.0 / setfl.mass,
            self_density: setfl.density[0],
            rho_max: setfl.rho_max(),
            source: source.into(),
        })
    }

    /// Reads a setfl file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        Self::new(&Setfl::read(path)?, path.display().to_string())
    }

    /// The file's mass.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The self term `f(0)` added to LAMMPS's host density.
    pub fn self_density(&self) -> f64 {
        self.self_density
    }
}

impl EquationOfState for SetflEos {
    fn pressure(&self, rho: f64) -> f64 {
        rho * rho * self.pressure_over_rho2(rho)
    }

    fn specific_energy(&self, rho: f64) -> f64 {
        self.spline.value(rho - self.self_density) / self.mass
    }

    #[inline(always)]
    fn pressure_over_rho2(&self, rho: f64) -> f64 {
        self.spline.derivative(rho - self.self_density) / self.mass
    }

    fn domain(&self) -> (f64, f64) {
        (self.self_density, self.self_density + self.rho_max)
    }

    fn describe(&self) -> String {
        format!(
            "P = rho^2 d(F/m)/drho from the setfl file {} (m = {}, self term f(0) = {})",
            self.source, self.mass, self.self_density
        )
    }

    fn validate(&self) -> Result<()> {
        require(
            "setfl mass",
            self.mass.is_finite() && self.mass > 0.0 && self.inv_mass.is_finite(),
            "a finite mass > 0",
            self.mass,
        )
    }
}
