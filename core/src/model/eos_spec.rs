//! Equations of state as a model names them (`model.eos`), and how each is built.
//!
//! Adding an equation of state: its type in `crate::eos` (with [`EquationOfState`]), a variant
//! here with its parameters, one arm in [`EosSpec::build`], one in `AnyEos`'s dispatch.

use crate::eos::{
    AnyEos, AnyThermalEos, CaloricBarotrope, CubicFluid, EquationOfState, IdealGas, LucyFluid, Polytrope, SetflEos,
    Tabulated, Tait, ThermalEos,
};
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A barotropic equation of state (`model.eos`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum EosSpec {
    /// `P = rho^2/2` (`{"kind": "lucy"}`).
    Lucy {},
    /// `P = rho^3 - rho0 rho^2`.
    Cubic {
        /// Zero-pressure density.
        rho0: f64,
    },
    /// `P = K rho^gamma`.
    Polytrope {
        /// `K`.
        k: f64,
        /// `gamma`.
        gamma: f64,
    },
    /// `P = B[(rho/rho0)^gamma - 1]`.
    Tait {
        /// `B`.
        b: f64,
        /// Reference density.
        rho0: f64,
        /// `gamma`.
        gamma: f64,
    },
    /// `P(rho)` from a two-column `rho P` file.
    Tabulated {
        /// The table file (relative to the scene file).
        file: String,
    },
    /// `P = rho^2 d(F/m)/drho` from a LAMMPS setfl (`eam/alloy`) file: the SPAM twin of an
    /// embedded-atom potential.
    Setfl {
        /// The setfl file (relative to the scene file).
        file: String,
    },
}

impl EosSpec {
    /// The equation of state, validated; files are resolved against `base_dir`.
    pub fn build(&self, base_dir: &Path) -> Result<AnyEos> {
        let eos = match self {
            EosSpec::Tabulated { file } => AnyEos::Tabulated(Tabulated::read(base_dir.join(file))?),
            EosSpec::Setfl { file } => AnyEos::Setfl(SetflEos::read(base_dir.join(file))?),
            closed => closed.closed_form().ok_or_else(|| CoreError::invalid("model.eos", "a closed-form EOS"))?,
        };
        eos.validate()?;
        Ok(eos)
    }

    /// The closed-form equations of state, built without files; `None` for a file-based one.
    fn closed_form(&self) -> Option<AnyEos> {
        Some(match self {
            EosSpec::Lucy {} => AnyEos::Lucy(LucyFluid),
            EosSpec::Cubic { rho0 } => AnyEos::Cubic(CubicFluid { rho0: *rho0 }),
            EosSpec::Polytrope { k, gamma } => AnyEos::Polytrope(Polytrope { k: *k, gamma: *gamma }),
            EosSpec::Tait { b, rho0, gamma } => AnyEos::Tait(Tait { b: *b, rho0: *rho0, gamma: *gamma }),
            EosSpec::Tabulated { .. } | EosSpec::Setfl { .. } => return None,
        })
    }

    /// Checks the parameters of a closed-form EOS (a file-based one is checked when read).
    pub fn validate(&self) -> Result<()> {
        match self.closed_form() {
            Some(eos) => eos.validate(),
            None => Ok(()),
        }
    }
}

/// A thermal equation of state (`model.eos` of a continuum model).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ThermalEosSpec {
    /// `P = (gamma - 1) rho e`.
    IdealGas {
        /// Ratio of specific heats (2 for the 2D monatomic gas).
        gamma: f64,
    },
    /// `P = P(rho)` with `e = e(rho) + c_v T`.
    Barotropic {
        /// The mechanical (barotropic) equation of state.
        eos: EosSpec,
        /// Specific heat.
        c_v: f64,
    },
}

impl ThermalEosSpec {
    /// The equation of state, validated (files relative to `base_dir`).
    pub fn build(&self, base_dir: &Path) -> Result<AnyThermalEos> {
        let eos = match self {
            ThermalEosSpec::IdealGas { gamma } => AnyThermalEos::IdealGas(IdealGas { gamma: *gamma }),
            ThermalEosSpec::Barotropic { eos, c_v } => {
                AnyThermalEos::Caloric(CaloricBarotrope { eos: eos.build(base_dir)?, c_v: *c_v })
            }
        };
        eos.validate()?;
        Ok(eos)
    }

    /// Checks the parameters (a file-based mechanical EOS is checked when read).
    pub fn validate(&self) -> Result<()> {
        match self {
            ThermalEosSpec::IdealGas { gamma } => IdealGas { gamma: *gamma }.validate(),
            ThermalEosSpec::Barotropic { eos, c_v } => {
                eos.validate()?;
                CaloricBarotrope::validate_heat_capacity(*c_v)
            }
        }
    }

    /// Whether the pressure ignores the specific energy (a barotropic fluid carrying heat).
    pub fn is_barotropic(&self) -> bool {
        matches!(self, ThermalEosSpec::Barotropic { .. })
    }
}
