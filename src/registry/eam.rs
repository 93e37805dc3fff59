//! `eam`: embedded-atom MD, its own, from an equation of state or a setfl file; its SPAM twin
//! is barotropic with the embedding's equation of state (`P = rho^2 d(F/m)/drho` for a file).

use super::{BuildContext, LammpsPotential, Registration};
use isomorph_core::Result;
use isomorph_core::kernel::WeightFunction;
use isomorph_core::model::{BarotropicModel, EamModel, EamSource, EosSpec, Model, model_addons, model_kernel};
use isomorph_core::run::Engine;
use isomorph_core::scene::EngineKind;
use isomorph_core::setfl::Setfl;
use isomorph_md::{EamEngine, EosEmbedding, KernelDensity, NoPair, eam::setfl_engine};
use std::path::Path;

impl Registration for EamModel {
    fn native(&self, kind: EngineKind) -> bool {
        kind == EngineKind::Md
    }

    fn build<const D: usize>(&self, kind: EngineKind, ctx: &BuildContext<'_, D>) -> Result<Engine<D>> {
        let addons = model_addons::<D>(self.core.as_ref(), self.gradient.as_ref(), self.h)?;
        let range = addons.range();
        let (dynamics, description): (Box<dyn isomorph_core::integrator::Dynamics<D> + Send>, String) =
            match self.source()? {
                EamSource::Embedding { spec, h } => {
                    let kernel = model_kernel(D, h)?;
                    let eos = spec.eos().build(ctx.base_dir)?;
                    let hood = ctx.neighbourhood(kernel.h().max(range))?;
                    let engine =
                        EamEngine::new(EosEmbedding::new(eos, spec.form()), KernelDensity::new(kernel), NoPair, hood)?
                            .with_addons(addons)?;
                    let description = engine.describe();
                    (Box::new(engine), description)
                }
                EamSource::Setfl(file) => {
                    let path = ctx.base_dir.join(file);
                    let setfl = Setfl::read(&path)?;
                    let hood = ctx.neighbourhood(setfl.cutoff.max(range))?;
                    let engine = setfl_engine(&setfl, &path.display().to_string(), hood)?.with_addons(addons)?;
                    let description = engine.describe();
                    (Box::new(engine), description)
                }
            };
        Ok(Engine { dynamics, description, kind })
    }

    fn twin(&self, _kind: EngineKind) -> Result<Model> {
        let eos = match self.source()? {
            EamSource::Embedding { spec, .. } => spec.eos().clone(),
            EamSource::Setfl(file) => EosSpec::Setfl { file: file.to_string() },
        };
        let h = self.require_h("for the SPAM twin (the kernel of SPAM's density)")?;
        Ok(Model::Barotropic(BarotropicModel { h, eos, core: self.core, gradient: self.gradient }))
    }

    fn energy_offset(&self, _masses: &[f64], _dimension: usize) -> Result<f64> {
        // With F_i = m_i e(rho) and the self term in rho, Phi is SPAM's internal energy.
        Ok(0.0)
    }

    fn lammps_potential(&self, base_dir: &Path) -> Result<LammpsPotential> {
        if self.gradient.is_some() {
            return Err(super::refuse(
                "a model LAMMPS's eam/alloy can express; this one has the density-gradient energy (c/2) sum |G_i|^2 (`model.gradient`), and G_i = sum_j m_j grad w_ij is a vector sum: eam/alloy's energy is sum_i F(rho_i) of scalar densities plus pair terms, so it has no equivalent (the core potential would fit, as the pair part r*phi). Remove `model.gradient` to export the rest",
            ));
        }
        match self.source()? {
            EamSource::Embedding { spec, h } => {
                Ok(LammpsPotential::Embedding { h, spec: spec.clone(), core: self.core })
            }
            EamSource::Setfl(file) => Ok(LammpsPotential::SetflFile { path: base_dir.join(file), core: self.core }),
        }
    }
}
