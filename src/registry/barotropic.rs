//! `barotropic`: SPAM with any `P(rho)`, its own; its MD twin is embedded-atom with
//! `F_i = m_i e(rho)` of the same equation of state.

use super::{BuildContext, LammpsPotential, Registration};
use isomorph_core::addons::CorePotential;
use isomorph_core::eos::EquationOfState;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::model::{BarotropicModel, EamModel, EmbeddingSpec, EosSpec, Model, model_addons, model_kernel};
use isomorph_core::run::Engine;
use isomorph_core::scene::EngineKind;
use isomorph_core::setfl::Setfl;
use isomorph_core::{CoreError, Result};
use isomorph_md::EosEmbedding;
use isomorph_md::eam::{EmbeddingForm, SetflGrid, setfl_from_embedding};
use isomorph_spam::SpamEngine;
use std::path::Path;

impl Registration for BarotropicModel {
    fn native(&self, kind: EngineKind) -> bool {
        kind == EngineKind::Spam
    }

    fn build<const D: usize>(&self, kind: EngineKind, ctx: &BuildContext<'_, D>) -> Result<Engine<D>> {
        let kernel = model_kernel(D, self.h)?;
        let addons = model_addons::<D>(self.core.as_ref(), self.gradient.as_ref(), Some(self.h))?;
        if let EosSpec::Setfl { file } = &self.eos {
            check_setfl_density(&Setfl::read(ctx.base_dir.join(file))?, &kernel, file)?;
        }
        let eos = self.eos.build(ctx.base_dir)?;
        let engine = SpamEngine::new(eos, kernel, ctx.neighbourhood(self.range())?)?.with_addons(addons)?;
        let description = engine.describe();
        Ok(Engine { dynamics: Box::new(engine), description, kind })
    }

    fn twin(&self, _kind: EngineKind) -> Result<Model> {
        let (embedding, setfl) = match &self.eos {
            EosSpec::Setfl { file } => (None, Some(file.clone())),
            eos => (Some(EmbeddingSpec::Eos { eos: eos.clone() }), None),
        };
        Ok(Model::Eam(EamModel { h: Some(self.h), embedding, setfl, core: self.core, gradient: self.gradient }))
    }

    fn energy_offset(&self, _masses: &[f64], _dimension: usize) -> Result<f64> {
        // Phi = sum_i m_i e(rho_i) is SPAM's internal energy term by term.
        Ok(0.0)
    }

    fn lammps_potential(&self, base_dir: &Path) -> Result<LammpsPotential> {
        match self.twin(EngineKind::Md)? {
            Model::Eam(eam) => eam.lammps_potential(base_dir),
            other => Err(CoreError::invalid("model", format!("an embedded-atom twin, got `{}`", other.kind_name()))),
        }
    }
}

/// SPAM is the exact twin of a setfl potential only if the file's density function is
/// `m w(r)` for the model's kernel (and its pair part is zero or matched by the core add-on):
/// checks the density table against `m w(r)` to 1e-12 of its largest value.
pub fn check_setfl_density(setfl: &Setfl, kernel: &Lucy, file: &str) -> Result<()> {
    let scale = setfl.density.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(f64::MIN_POSITIVE);
    for (k, &f) in setfl.density.iter().enumerate() {
        let r = k as f64 * setfl.dr;
        let expected = setfl.mass * kernel.value(r);
        if (f - expected).abs() > 1e-12 * scale {
            return Err(CoreError::invalid(
                "model.eos.file",
                format!(
                    "a setfl file whose density function is m w(r) for the Lucy kernel with h = {} (m = {} from the file), so that SPAM is its twin; {file} has f({r}) = {f}, m w = {expected}",
                    kernel.h(),
                    setfl.mass
                ),
            ));
        }
    }
    Ok(())
}

/// The setfl tables of a barotropic SPAM model's embedded-atom twin for particles of mass
/// `mass` in `dimension` dimensions ([`setfl_from_embedding`]: `F_EAM(rho_bar) =
/// m e(rho_bar + m w(0))`, `f = m w(r)`, `r phi_core` as the pair part). A gradient add-on
/// has no setfl form and is an error; files of the model resolve against `base_dir`.
pub fn setfl_of_spam_model(
    model: &BarotropicModel,
    mass: f64,
    dimension: usize,
    grid: &SetflGrid,
    base_dir: &Path,
) -> Result<Setfl> {
    if model.gradient.is_some() {
        return Err(CoreError::invalid(
            "model.gradient",
            "no density-gradient term: a setfl file holds F(rho), f(r) and phi(r) only",
        ));
    }
    let kernel = model_kernel(dimension, model.h)?;
    let core = model.core.as_ref().map(CorePotential::from_spec).transpose()?;
    let eos = model.eos.build(base_dir)?;
    let comment = format!("{} (isomorph SPAM model)", eos.describe());
    setfl_from_embedding(
        &EosEmbedding::new(eos, EmbeddingForm::PressureOverRho2),
        mass,
        &kernel,
        core.as_ref(),
        grid,
        &comment,
    )
}
