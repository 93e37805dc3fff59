//! `{"kind": "barotropic", "h": 3, "eos": {...}, "core": {...}, "gradient": {...}}`.

use super::{CoreSpec, EosSpec, GradientSpec, ModelSpec, model_kernel, validate_addons};
use crate::Result;
use serde::{Deserialize, Serialize};

/// A barotropic SPAM fluid: any equation of state, Lucy's kernel, optional Hamiltonian add-ons.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BarotropicModel {
    /// Smoothing length.
    pub h: f64,
    /// The equation of state.
    pub eos: EosSpec,
    /// The core potential `eps (1 - r^2/sigma^2)^4`, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub core: Option<CoreSpec>,
    /// The density-gradient energy `(c/2) sum |G_i|^2`, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradient: Option<GradientSpec>,
}

impl BarotropicModel {
    /// The neighbour range the model needs: the kernel support or the core range.
    pub fn range(&self) -> f64 {
        self.h.max(self.core.map_or(0.0, |c| c.sigma))
    }
}

impl ModelSpec for BarotropicModel {
    fn kind_name(&self) -> &'static str {
        "barotropic"
    }
    fn h(&self) -> Option<f64> {
        Some(self.h)
    }
    /// Checks the parameters (files are read when the engine is built).
    fn validate(&self, dimension: usize) -> Result<()> {
        model_kernel(dimension, self.h)?;
        self.eos.validate()?;
        validate_addons(self.core.as_ref(), self.gradient.as_ref())
    }
}
