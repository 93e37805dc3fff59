//! Typed models: a scene's `model` object, parsed once when the scene loads (after `--set`
//! overrides and stage merge patches have been applied to the JSON) and validated there, so
//! that nothing downstream reads JSON again and every error names the field it is about.
//!
//! ```json
//! {"kind": "lucy", "h": 3}
//! {"kind": "barotropic", "h": 3, "eos": {"kind": "cubic", "rho0": 1}, "core": {"eps": 0.05, "sigma": 1}}
//! {"kind": "eam", "h": 3, "embedding": {"kind": "closed-form", "eos": {"kind": "cubic", "rho0": 1}}}
//! {"kind": "eam", "setfl": "fluid.eam.alloy"}
//! {"kind": "continuum", "h": 3, "eos": {"kind": "ideal-gas", "gamma": 2}, "viscosity": {"shear": 0.1},
//!  "conduction": {"kappa": 0.1}, "gravity": [0, -0.01], "initial_temperature": 1}
//! ```
//!
//! A model is data: which physics, with which parameters. Which engine runs it, and what its
//! twin in the other engine is, is the registry's business (`isomorph::registry`), above both
//! engines. File names are relative to the scene file; files are read when an engine is built.

mod barotropic;
mod continuum;
mod eam;
mod eos_spec;

pub use barotropic::BarotropicModel;
pub use continuum::{
    ArtificialViscosity, Conduction, ContinuumModel, Damping, GRADIENT_WITH_WALLS, ImageTemperature, InitialEnergy,
    PressureForm, PressureSpec, Shifting, Viscosity, ViscousOperator, WallSpec, WallsSpec, check_wall,
    validate_gravity,
};
pub use eam::{EamModel, EamSource, EmbeddingForm, EmbeddingSpec};
pub use eos_spec::{EosSpec, ThermalEosSpec};

pub use crate::addons::{CoreSpec, GradientSpec};

use crate::addons::AddOns;
use crate::kernel::Lucy;
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};

/// Where `T` fails to read `value`, and why, if it does.
fn located_error<T: serde::de::DeserializeOwned>(value: &serde_json::Value) -> Option<(String, String)> {
    serde_path_to_error::deserialize::<_, T>(value).err().map(|e| (e.path().to_string(), e.inner().to_string()))
}

/// serde's "invalid type: string \"abc\", expected f64" as "f64, got string \"abc\"" (what
/// follows "expected" in our messages).
fn reworded(inner: &str) -> String {
    ["invalid type: ", "invalid value: ", ""]
        .iter()
        .find_map(|start| {
            let (found, expected) = inner.strip_prefix(start)?.rsplit_once(", expected ")?;
            Some(format!("{expected}, got {found}"))
        })
        .unwrap_or_else(|| inner.to_string())
}

/// Every model a scene can name in `model.kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Model {
    /// The Lucy fluid: SPAM with `P = rho^2/2`, MD with `phi = m_i m_j w(r)`.
    Lucy(LucyModel),
    /// A barotropic SPAM fluid, any `P(rho)`; its MD twin is embedded-atom.
    Barotropic(BarotropicModel),
    /// An embedded-atom MD model; its SPAM twin is barotropic.
    Eam(EamModel),
    /// Non-barotropic SPAM: an energy equation, viscosity, conduction, gravity, walls.
    Continuum(Box<ContinuumModel>),
}

/// `{"kind": "lucy", "h": 3}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LucyModel {
    /// Smoothing length (the kernel's support, and the pair potential's range).
    pub h: f64,
}

impl Model {
    /// Parses a `model` value; errors say what a model is and name the first bad field.
    pub fn from_value(value: &serde_json::Value) -> Result<Self> {
        if !value.is_object() {
            return Err(CoreError::invalid("model", format!("an object with a `kind`, got {value}")));
        }
        match value.get("kind") {
            None => {
                return Err(CoreError::invalid(
                    "model.kind",
                    "one of lucy, barotropic, eam, continuum (the `kind` field is missing)",
                ));
            }
            Some(k) if !k.is_string() => {
                return Err(CoreError::invalid("model.kind", format!("a string, got {k}")));
            }
            _ => {}
        }
        Self::deserialize(value).map_err(|e| {
            // The tagged enum buffers its content and so loses the path to the bad field: the
            // variant's own type, read again without its tag, finds it.
            let mut body = value.clone();
            if let Some(map) = body.as_object_mut() {
                map.remove("kind");
            }
            let located = match value.get("kind").and_then(|k| k.as_str()) {
                Some("lucy") => located_error::<LucyModel>(&body),
                Some("barotropic") => located_error::<BarotropicModel>(&body),
                Some("eam") => located_error::<EamModel>(&body),
                Some("continuum") => located_error::<ContinuumModel>(&body),
                _ => None,
            };
            match located {
                Some((path, inner)) if path != "." => CoreError::invalid(format!("model.{path}"), reworded(&inner)),
                _ => {
                    let inner = e.to_string();
                    if inner.starts_with("unknown variant") {
                        CoreError::invalid("model.kind", reworded(&inner))
                    } else {
                        CoreError::invalid("model", format!("a model ({inner})"))
                    }
                }
            }
        })
    }

    /// The model as JSON, as a scene file writes it.
    pub fn to_value(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The `kind` as a scene names it.
    pub fn kind_name(&self) -> &'static str {
        each_model!(self, m => m.kind_name())
    }

    /// The smoothing length, where the model has one (a setfl `eam` model may not).
    pub fn h(&self) -> Option<f64> {
        each_model!(self, m => m.h())
    }

    /// Checks every parameter that needs no file, for a scene in `dimension` dimensions.
    /// Errors name the field under `model`.
    pub fn validate(&self, dimension: usize) -> Result<()> {
        each_model!(self, m => m.validate(dimension))
    }
}

/// What every model type says of itself.
pub trait ModelSpec {
    /// The `kind` a scene names it by.
    fn kind_name(&self) -> &'static str;
    /// Its smoothing length, if it has one.
    fn h(&self) -> Option<f64>;
    /// Checks every parameter that needs no file, for `dimension` dimensions.
    fn validate(&self, dimension: usize) -> Result<()>;
}

/// Calls `$body` with `$m` bound to `$model`'s inner type: with the enum's variant, the one
/// place a new model is added. The registry dispatches through it too, so a model's
/// registration needs no match of its own.
#[macro_export]
macro_rules! each_model {
    ($model:expr, $m:ident => $body:expr) => {
        match $model {
            $crate::model::Model::Lucy($m) => $body,
            $crate::model::Model::Barotropic($m) => $body,
            $crate::model::Model::Eam($m) => $body,
            $crate::model::Model::Continuum($m) => $body,
        }
    };
}
pub use each_model;

impl ModelSpec for LucyModel {
    fn kind_name(&self) -> &'static str {
        "lucy"
    }
    fn h(&self) -> Option<f64> {
        Some(self.h)
    }
    fn validate(&self, dimension: usize) -> Result<()> {
        model_kernel(dimension, self.h).map(|_| ())
    }
}

/// Lucy's kernel for a model's `h` in `dimension` dimensions; an error names `model.h`.
pub fn model_kernel(dimension: usize, h: f64) -> Result<Lucy> {
    Lucy::new(dimension, h).map_err(|e| e.within("model"))
}

/// The Hamiltonian add-ons a model names (`core`, `gradient`) for its kernel in `D` dimensions.
/// The core potential needs no kernel; a model without `h` (a setfl file) has a placeholder one.
pub fn model_addons<const D: usize>(
    core: Option<&CoreSpec>,
    gradient: Option<&GradientSpec>,
    h: Option<f64>,
) -> Result<AddOns<D, Lucy>> {
    if core.is_none() && gradient.is_none() {
        return Ok(AddOns::none());
    }
    let kernel = model_kernel(D, h.unwrap_or(1.0))?;
    AddOns::from_specs(core, gradient, &kernel)
}

/// Checks the add-on specs by building them once (`D`-independent parameters).
pub(crate) fn validate_addons(core: Option<&CoreSpec>, gradient: Option<&GradientSpec>) -> Result<()> {
    model_addons::<1>(core, gradient, None).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn error(value: serde_json::Value) -> String {
        match Model::from_value(&value).and_then(|m| m.validate(2)) {
            Ok(()) => String::new(),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn every_kind_parses_validates_and_round_trips() -> Result<()> {
        for value in [
            json!({"kind": "lucy", "h": 3}),
            json!({"kind": "barotropic", "h": 3, "eos": {"kind": "cubic", "rho0": 1.0}, "core": {"eps": 0.05, "sigma": 1}}),
            json!({"kind": "eam", "h": 3, "embedding": {"kind": "closed-form", "eos": {"kind": "cubic", "rho0": 1.0}}}),
            json!({"kind": "eam", "setfl": "x.eam.alloy"}),
            json!({"kind": "continuum", "h": 3, "eos": {"kind": "ideal-gas", "gamma": 2}, "viscosity": {"shear": 0.1},
                   "conduction": {"kappa": 0.1}, "gravity": [0, -0.01], "initial_temperature": 1}),
        ] {
            let model = Model::from_value(&value)?;
            model.validate(2)?;
            assert_eq!(Model::from_value(&model.to_value())?, model, "{value}");
        }
        Ok(())
    }

    #[test]
    fn bad_models_name_their_field() {
        for (value, needle) in [
            (json!([1]), "invalid `model`"),
            (json!({"h": 3}), "model.kind"),
            (json!({"kind": 3}), "model.kind"),
            (json!({"kind": "euler"}), "unknown variant `euler`"),
            (json!({"kind": "lucy", "h": 3, "eta": 1}), "unknown field `eta`"),
            (json!({"kind": "lucy", "h": -3}), "model.h"),
            (json!({"kind": "barotropic", "h": 3, "eos": {"kind": "polytrope", "k": -1, "gamma": 2}}), "model.eos.k"),
            (json!({"kind": "eam", "h": 3}), "model.embedding"),
            (json!({"kind": "eam", "setfl": "a", "gradient": {"c": 1}}), "model.h"),
            (
                json!({"kind": "barotropic", "h": 3, "eos": {"kind": "lucy"}, "core": {"eps": -1, "sigma": 1}}),
                "model.core.eps",
            ),
        ] {
            let message = error(value.clone());
            assert!(message.contains(needle), "{value}: {message:?} should mention {needle}");
        }
    }
}
