//! The mapping between barotropic SPAM models and their MD twins (physics.md 2, 3).
//!
//! | SPAM model | MD twin | `E_SPAM - E_MD` |
//! |---|---|---|
//! | `lucy` (`P = rho^2/2`) | `lucy` pair potential `phi = m_i m_j w` | `sum_i m_i^2 w(0)/2` |
//! | `barotropic`, any `eos` | `eam` with embedding `{"kind": "eos", "eos": ...}` | `0` |
//! | `barotropic`, `eos` `setfl` | `eam` with that `setfl` file | `0` |
//!
//! With `F_i = m_i e(rho)` and the self term in `rho`, `Phi = sum_i m_i e(rho_i)` is SPAM's
//! internal energy term by term, so the offset is zero whatever the constant in `e`, the
//! masses or the dimension; the add-ons (`core`, `gradient`) are the same code in both twins
//! and cancel. Only the Lucy pair form moves the self-interaction `m_i^2 w(0)/2` out of
//! `Phi`. With a setfl file written from the model the offset is zero up to the file's
//! interpolation error (the engines then share the file's interpolated `F`).
//!
//! The converse maps an `eam` model back: an `embedding` of an EOS gives `barotropic` with that
//! EOS (the two embedding kinds are one Hamiltonian); a `setfl` file gives the EOS
//! `P = rho^2 d(F/m)/drho` of its embedding (`setfl` EOS kind), valid when its density
//! function is `m w(r)` (checked when the SPAM engine is built).

use crate::model::{AnyMdModel, EamModel, EmbeddingSpec};
use isomorph_core::kernel::WeightFunction;
use isomorph_core::{CoreError, Result};
use isomorph_spam::model::{AnySpamModel, BarotropicModel, EosSpec, model_kernel};

/// The MD twin of a SPAM model.
pub fn md_twin_of(spam: &AnySpamModel) -> AnyMdModel {
    match spam {
        AnySpamModel::Lucy { h } => AnyMdModel::Lucy { h: *h },
        AnySpamModel::Barotropic(m) => {
            let (embedding, setfl) = match &m.eos {
                EosSpec::Setfl { file } => (None, Some(file.clone())),
                eos => (Some(EmbeddingSpec::Eos { eos: eos.clone() }), None),
            };
            AnyMdModel::Eam(EamModel { h: Some(m.h), embedding, setfl, core: m.core, gradient: m.gradient })
        }
    }
}

/// The SPAM twin of an MD model.
pub fn spam_twin_of(md: &AnyMdModel) -> Result<AnySpamModel> {
    match md {
        AnyMdModel::Lucy { h } => Ok(AnySpamModel::Lucy { h: *h }),
        AnyMdModel::Eam(m) => {
            m.validate()?;
            let eos = match (&m.embedding, &m.setfl) {
                (Some(spec), _) => spec.eos().clone(),
                (None, Some(file)) => EosSpec::Setfl { file: file.clone() },
                (None, None) => return Err(CoreError::invalid("model.embedding", "an `embedding` or a `setfl` file")),
            };
            let h = m.require_h("for the SPAM twin (the kernel of SPAM's density)")?;
            Ok(AnySpamModel::Barotropic(BarotropicModel { h, eos, core: m.core, gradient: m.gradient }))
        }
    }
}

fn kind_of(value: &serde_json::Value) -> Option<&str> {
    value.get("kind").and_then(|k| k.as_str())
}

/// The MD model of a scene's `model` value: an MD model as is, or the MD twin of a SPAM-only
/// model (`barotropic`), so one scene can drive both engines.
pub fn md_model_for(value: &serde_json::Value) -> Result<AnyMdModel> {
    if kind_of(value) == Some("barotropic") {
        return Ok(md_twin_of(&AnySpamModel::from_value(value)?));
    }
    AnyMdModel::from_value(value)
}

/// The SPAM model of a scene's `model` value: a SPAM model as is, or the SPAM twin of an
/// MD-only model (`eam`).
pub fn spam_model_for(value: &serde_json::Value) -> Result<AnySpamModel> {
    if kind_of(value) == Some("eam") {
        return spam_twin_of(&AnyMdModel::from_value(value)?);
    }
    AnySpamModel::from_value(value)
}

/// `E_SPAM - E_MD` that the mapping predicts for a SPAM model's twins with these masses in
/// `dimension` dimensions: `sum_i m_i^2 w(0)/2` for the Lucy pair twin, 0 for every
/// embedded-atom twin.
pub fn expected_energy_offset(spam: &AnySpamModel, masses: &[f64], dimension: usize) -> Result<f64> {
    match spam {
        AnySpamModel::Lucy { h } => {
            let w0 = model_kernel(dimension, *h)?.value(0.0);
            Ok(0.5 * w0 * masses.iter().map(|m| m * m).sum::<f64>())
        }
        AnySpamModel::Barotropic(_) => Ok(0.0),
    }
}

/// The setfl tables of a barotropic SPAM model's embedded-atom twin for particles of mass
/// `mass` in `dimension` dimensions ([`crate::eam::setfl_from_embedding`]: `F_EAM(rho_bar) =
/// m e(rho_bar + m w(0))`, `f = m w(r)`, `r phi_core` as the pair part). A gradient add-on
/// has no setfl form and is an error; files of the model resolve against `base_dir`.
pub fn setfl_of_spam_model(
    model: &BarotropicModel,
    mass: f64,
    dimension: usize,
    grid: &crate::eam::SetflGrid,
    base_dir: &std::path::Path,
) -> Result<isomorph_core::setfl::Setfl> {
    if model.gradient.is_some() {
        return Err(CoreError::invalid(
            "model.gradient",
            "no density-gradient term: a setfl file holds F(rho), f(r) and phi(r) only",
        ));
    }
    let kernel = model_kernel(dimension, model.h)?;
    let core = model.core.as_ref().map(isomorph_core::addons::CorePotential::from_spec).transpose()?;
    let eos = model.eos(base_dir)?;
    let comment = format!("{} (isomorph SPAM model)", isomorph_spam::EquationOfState::describe(&eos));
    crate::eam::setfl_from_embedding(&crate::SpamEmbedding::new(eos), mass, &kernel, core.as_ref(), grid, &comment)
}
