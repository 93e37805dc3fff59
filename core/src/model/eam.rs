//! `{"kind": "eam", ...}`: an embedded-atom model, from an equation of state or a setfl file.

use super::{CoreSpec, EosSpec, GradientSpec, ModelSpec, model_kernel, validate_addons};
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};

/// How the embedding's derivative `F'` is computed from its equation of state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmbeddingForm {
    /// `F' = m P/rho^2`, through the EOS: the SPAM twin's arithmetic, so with unit masses the
    /// twins' forces agree to the last bit.
    PressureOverRho2,
    /// `F' = m de/drho` in the EOS's closed form (`m (rho - rho0)` for the cubic fluid): the
    /// same Hamiltonian, rounded differently, so the twins separate from round-off.
    ClosedForm,
}

/// An embedding function as a model names it (`model.embedding`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum EmbeddingSpec {
    /// `F = m e(rho)`, `F' = m P/rho^2` through the EOS (SPAM's arithmetic).
    Eos {
        /// The equation of state.
        eos: EosSpec,
    },
    /// `F = m e(rho)`, `F' = m de/drho` in the EOS's closed form.
    ClosedForm {
        /// The equation of state.
        eos: EosSpec,
    },
}

impl EmbeddingSpec {
    /// The equation of state the embedding is built from.
    pub fn eos(&self) -> &EosSpec {
        match self {
            EmbeddingSpec::Eos { eos } | EmbeddingSpec::ClosedForm { eos } => eos,
        }
    }

    /// How `F'` is computed.
    pub fn form(&self) -> EmbeddingForm {
        match self {
            EmbeddingSpec::Eos { .. } => EmbeddingForm::PressureOverRho2,
            EmbeddingSpec::ClosedForm { .. } => EmbeddingForm::ClosedForm,
        }
    }
}

/// An embedded-atom model: an `embedding` of an equation of state (with the kernel's `h`), or
/// a LAMMPS setfl file (`h` then optional: needed for the gradient add-on and the SPAM twin).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EamModel {
    /// Smoothing length of the Lucy kernel (density function `m_j w(r)`); required with an
    /// `embedding`, optional with a `setfl` file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h: Option<f64>,
    /// The embedding function `F_i = m_i e(rho)` of an equation of state...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub embedding: Option<EmbeddingSpec>,
    /// ...or a LAMMPS setfl (`eam/alloy`) file with `F`, `f(r)` and `r phi(r)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setfl: Option<String>,
    /// The core potential `eps (1 - r^2/sigma^2)^4`, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub core: Option<CoreSpec>,
    /// The density-gradient energy `(c/2) sum |G_i|^2`, if any (needs `h`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradient: Option<GradientSpec>,
}

/// Where an embedded-atom model's embedding comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EamSource<'a> {
    /// An equation of state, with the kernel's smoothing length.
    Embedding {
        /// The embedding.
        spec: &'a EmbeddingSpec,
        /// The smoothing length.
        h: f64,
    },
    /// A setfl file.
    Setfl(&'a str),
}

impl EamModel {
    /// The embedding's source; an error names the missing or contradicting field.
    pub fn source(&self) -> Result<EamSource<'_>> {
        match (&self.embedding, &self.setfl) {
            (Some(_), Some(_)) => {
                Err(CoreError::invalid("model.embedding", "either an `embedding` or a `setfl` file, not both"))
            }
            (None, None) => {
                Err(CoreError::invalid("model.embedding", "an `embedding` or a `setfl` file, found neither"))
            }
            (Some(spec), None) => Ok(EamSource::Embedding { spec, h: self.require_h("with an `embedding`")? }),
            (None, Some(file)) => Ok(EamSource::Setfl(file)),
        }
    }

    /// The smoothing length, or an error naming why it is needed.
    pub fn require_h(&self, why: &str) -> Result<f64> {
        self.h.ok_or_else(|| CoreError::invalid("model.h", format!("the kernel's smoothing length, required {why}")))
    }
}

impl ModelSpec for EamModel {
    fn kind_name(&self) -> &'static str {
        "eam"
    }
    fn h(&self) -> Option<f64> {
        self.h
    }
    /// Checks the combination of fields and the parameters (files are read when the engine
    /// is built).
    fn validate(&self, dimension: usize) -> Result<()> {
        if let EamSource::Embedding { spec, h } = self.source()? {
            model_kernel(dimension, h)?;
            spec.eos().validate()?;
        }
        if self.gradient.is_some() {
            let h = self.require_h("by `gradient`")?;
            model_kernel(dimension, h)?;
        }
        if let Some(h) = self.h {
            model_kernel(dimension, h)?;
        }
        validate_addons(self.core.as_ref(), self.gradient.as_ref())
    }
}
