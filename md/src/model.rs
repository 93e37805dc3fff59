//! The `model` object of an MD scene: which potential, with which parameters.

use serde::{Deserialize, Serialize};

/// The MD models a scene can name in `model.kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MdModel {
    /// Lucy's pair potential `phi = m_i m_j w(r)` with smoothing length `h`.
    Lucy {
        /// Smoothing length (the potential's range).
        h: f64,
    },
}

impl MdModel {
    /// Parses a scene's `model` value.
    pub fn from_value(value: &serde_json::Value) -> isomorph_core::Result<Self> {
        serde_json::from_value(value.clone())
            .map_err(|e| isomorph_core::CoreError::invalid("model", format!("an MD model ({e})")))
    }

    /// The interaction range.
    pub fn cutoff(&self) -> f64 {
        match self {
            MdModel::Lucy { h } => *h,
        }
    }
}
