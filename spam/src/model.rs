//! The `model` object of a SPAM scene.

use serde::{Deserialize, Serialize};

/// The SPAM models a scene can name in `model.kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SpamModel {
    /// The Lucy fluid `P = rho^2/2` with Lucy's kernel of smoothing length `h`.
    Lucy {
        /// Smoothing length.
        h: f64,
    },
}

impl SpamModel {
    /// Parses a scene's `model` value.
    pub fn from_value(value: &serde_json::Value) -> isomorph_core::Result<Self> {
        serde_json::from_value(value.clone())
            .map_err(|e| isomorph_core::CoreError::invalid("model", format!("a SPAM model ({e})")))
    }

    /// The kernel support.
    pub fn cutoff(&self) -> f64 {
        match self {
            SpamModel::Lucy { h } => *h,
        }
    }
}
