//! Which terms beyond pressure the continuum engine includes.

use isomorph_core::model::{
    ArtificialViscosity, Conduction, ContinuumModel, Damping, Viscosity, ViscousOperator, validate_gravity,
};
use isomorph_core::vector::from_slice;
use isomorph_core::{CoreError, Result, Vector};

/// Which pressure force the engine computes (`model.pressure`; THEORY.md 8.2, 8.12).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PressureForce {
    /// Hoover's symmetric form `-sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) g_ij` (the default).
    #[default]
    Symmetric,
    /// The difference form `-sum_j m_j (P_j - P_i)/(rho_i rho_j) g_ij`: zero for a uniform pressure on
    /// any arrangement.
    Difference,
}

/// Which terms beyond pressure the engine includes; `None` is off (and costs nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuumPhysics<const D: usize> {
    /// The pressure force's form.
    pub pressure: PressureForce,
    /// Newtonian viscosity.
    pub viscosity: Option<Viscosity>,
    /// Heat conductivity `kappa >= 0`.
    pub conductivity: Option<f64>,
    /// The conduction's discretisation: two-pass (the SPH temperature gradient, then its
    /// divergence; the default) or one-pass (Brookshaw's pair sum, which damps every lattice
    /// mode of the temperature; THEORY.md 8.8).
    pub conduction_operator: ViscousOperator,
    /// A constant acceleration; its potential `-m g.x` is counted in the energy.
    pub gravity: Option<Vector<D>>,
    /// A drag `-v/tau_damp` (energy is not conserved while it is on).
    pub damping_time: Option<f64>,
    /// Monaghan's artificial viscosity, for shocks.
    pub artificial_viscosity: Option<ArtificialViscosity>,
    /// Particle shifting's diffusivity `D` (shift `-D dt grad C` after each step).
    pub shifting: Option<f64>,
}

impl<const D: usize> Default for ContinuumPhysics<D> {
    fn default() -> Self {
        Self {
            pressure: PressureForce::Symmetric,
            viscosity: None,
            conductivity: None,
            conduction_operator: ViscousOperator::TwoPass,
            gravity: None,
            damping_time: None,
            artificial_viscosity: None,
            shifting: None,
        }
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
            pressure: if model.pressure_difference() { PressureForce::Difference } else { PressureForce::Symmetric },
            viscosity: model.viscosity,
            conductivity: model.conduction.map(|c| c.kappa),
            conduction_operator: model.conduction.map_or(ViscousOperator::TwoPass, |c| c.operator),
            gravity,
            damping_time: model.damping.map(|d| d.time),
            artificial_viscosity: model.artificial_viscosity,
            shifting: model.shifting.map(|s| s.diffusivity),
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
        if let Some(d) = self.shifting
            && !(d.is_finite() && d > 0.0)
        {
            return Err(CoreError::invalid(
                "model.shifting.diffusivity",
                format!("a finite shifting diffusivity > 0, got {d}"),
            ));
        }
        Ok(())
    }
}
