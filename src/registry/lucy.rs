//! `lucy`: SPAM with `P = rho^2/2` and MD with `phi = m_i m_j w(r)`, both its own.

use super::{BuildContext, LammpsPotential, Registration};
use isomorph_core::eos::{EquationOfState, LucyFluid};
use isomorph_core::kernel::WeightFunction;
use isomorph_core::model::{LucyModel, Model, model_kernel};
use isomorph_core::run::Engine;
use isomorph_core::scene::EngineKind;
use isomorph_core::{CoreError, Result};
use isomorph_md::{LucyPair, MdEngine, PairPotential};
use isomorph_spam::SpamEngine;
use std::path::Path;

impl Registration for LucyModel {
    fn native(&self, _kind: EngineKind) -> bool {
        true
    }

    fn build<const D: usize>(&self, kind: EngineKind, ctx: &BuildContext<'_, D>) -> Result<Engine<D>> {
        let kernel = model_kernel(D, self.h)?;
        let hood = ctx.neighbourhood(self.h)?;
        match kind {
            EngineKind::Md => {
                let potential = LucyPair::new(kernel);
                let description = format!("MD, {}", potential.describe());
                Ok(Engine { dynamics: Box::new(MdEngine::new(potential, hood)?), description, kind })
            }
            EngineKind::Spam => {
                let eos = LucyFluid;
                let description = format!("SPAM, {}, Lucy kernel h = {}", eos.describe(), self.h);
                Ok(Engine { dynamics: Box::new(SpamEngine::new(eos, kernel, hood)?), description, kind })
            }
        }
    }

    fn twin(&self, _kind: EngineKind) -> Result<Model> {
        Ok(Model::Lucy(*self))
    }

    fn energy_offset(&self, masses: &[f64], dimension: usize) -> Result<f64> {
        // The pair form leaves out each particle's self-interaction m_i^2 w(0)/2.
        let w0 = model_kernel(dimension, self.h)?.value(0.0);
        Ok(0.5 * w0 * masses.iter().map(|m| m * m).sum::<f64>())
    }

    fn lammps_potential(&self, _base_dir: &Path) -> Result<LammpsPotential> {
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(CoreError::invalid("model.h", format!("a finite smoothing length > 0, got {}", self.h)));
        }
        Ok(LammpsPotential::Lucy { h: self.h })
    }
}
