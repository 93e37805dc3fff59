//! Which terms beyond pressure the continuum engine includes.

use isomorph_core::model::{ArtificialViscosity, Conduction, ContinuumModel, Damping, Viscosity, validate_gravity};
use isomorph_core::vector::from_slice;
use isomorph_core::{CoreError, Result, Vector};

/// Which terms beyond pressure the engine includes; `None` is off (and costs nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuumPhysics<const D: usize> {
    /// Newtonian viscosity.
    pub viscosity: Option<Viscosity>,
    /// Heat conductivity `kappa >= 0`.
    pub conductivity: Option<f64>,
    /// A constant acceleration; its potential `-m g.x` is counted in the energy.
    pub gravity: Option<Vector<D>>,
    /// A drag `-v/tau_damp` (energy is not conserved while it is on).
    pub damping_time: Option<f64>,
    /// Monaghan's artificial viscosity, for shocks.
    pub artificial_viscosity: Option<ArtificialViscosity>,
}

impl<const D: usize> Default for ContinuumPhysics<D> {
    fn default() -> Self {
        Self { viscosity: None, conductivity: None, gravity: None, damping_time: None, artificial_viscosity: None }
    }
}

impl<const D: usize> ContinuumPhysics<D> {
    /// The physics a continuum model switches on, validated.
    pub fn from_model(model: &ContinuumModel) -> Result<Self> {
        let gravity = match &model.gravity {
            None => None,
            Some(g) if g.len() != D => {
                return Err(CoreError::invalid(
                    "model.gravity",
                    format!("{D} components (one per axis), got {}", g.len()),
                ));
            }
            Some(g) => Some(from_slice::<D>(g)),
        };
        let physics = Self {
            viscosity: model.viscosity,
            conductivity: model.conduction.map(|c| c.kappa),
            gravity,
            damping_time: model.damping.map(|d| d.time),
            artificial_viscosity: model.artificial_viscosity,
        };
        physics.validate()?;
        Ok(physics)
    }

    /// Checks the coefficients; errors name the scene field.
    pub fn validate(&self) -> Result<()> {
        if let Some(v) = &self.viscosity {
            v.validate(D)?;
        }
        if let Some(av) = &self.artificial_viscosity {
            av.validate()?;
        }
        if let Some(k) = self.conductivity {
            Conduction::validate_kappa(k)?;
        }
        if let Some(g) = &self.gravity {
            validate_gravity(g.as_slice())?;
        }
        if let Some(t) = self.damping_time {
            Damping::validate_time(t)?;
        }
        Ok(())
    }
}
