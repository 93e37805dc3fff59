//! `continuum`: non-barotropic SPAM (energy equation, viscosity, conduction, gravity, image
//! walls), its own; no MD twin.

use super::{BuildContext, LammpsPotential, Registration, Start};
use isomorph_core::model::{ContinuumModel, Model, model_addons, model_kernel};
use isomorph_core::run::Engine;
use isomorph_core::scene::EngineKind;
use isomorph_core::{CoreError, Result};
use isomorph_spam::{ContinuumEngine, ContinuumPhysics, ImageWalls};
use std::path::Path;

impl Registration for ContinuumModel {
    fn native(&self, kind: EngineKind) -> bool {
        kind == EngineKind::Spam
    }

    fn build<const D: usize>(&self, kind: EngineKind, ctx: &BuildContext<'_, D>) -> Result<Engine<D>> {
        let kernel = model_kernel(D, self.h)?;
        let eos = self.eos.build(ctx.base_dir)?;
        let initial = match ctx.start {
            Start::Fresh => self.initial_energy(ctx.from_lattice)?,
            // The specific energies are the earlier stage's.
            Start::Continuing => isomorph_core::model::InitialEnergy::AsGiven,
        };
        let physics = ContinuumPhysics::<D>::from_model(self)?;
        let hood = ctx.neighbourhood(self.range())?;
        let mut engine = ContinuumEngine::new(eos, kernel.clone(), hood, physics, initial)?;
        if let Some(walls) = &self.walls {
            engine = engine.with_image_walls(ImageWalls::from_spec(walls)?)?;
        }
        let engine =
            engine.with_addons(model_addons::<D>(self.core.as_ref(), self.gradient.as_ref(), Some(self.h))?)?;
        let description = engine.describe();
        Ok(Engine { dynamics: Box::new(engine), description, kind })
    }

    fn twin(&self, _kind: EngineKind) -> Result<Model> {
        Err(no_twin(self, "model"))
    }

    fn energy_offset(&self, _masses: &[f64], _dimension: usize) -> Result<f64> {
        Err(no_twin(self, "model"))
    }

    fn lammps_potential(&self, _base_dir: &Path) -> Result<LammpsPotential> {
        Err(no_twin(self, "scene for LAMMPS"))
    }
}

/// Why a continuum model has no MD twin: dissipation, or a pressure that depends on the energy.
fn no_twin(model: &ContinuumModel, field: &str) -> CoreError {
    let terms = model.dissipative_terms();
    if terms.is_empty() {
        return CoreError::invalid(
            field,
            "a barotropic model; this one is `kind: continuum` (an energy equation with P(rho, e), heat, gravity or image walls), which has no MD twin: the isomorphism needs P = P(rho) (THEORY.md 6.10). Use `kind: barotropic` (or an MD model) to export",
        );
    }
    let fields: Vec<String> = terms.iter().map(|(f, _)| format!("`model.{f}`")).collect();
    let words: Vec<&str> = terms.iter().map(|(_, w)| *w).collect();
    CoreError::invalid(
        field,
        format!(
            "a Hamiltonian model; this one has {} ({}): dissipation, so the SPAM scene has no MD twin (THEORY.md 6.10) and no LAMMPS pair style reproduces it. Remove {} to export the inviscid twin",
            words.join(" and "),
            fields.join(", "),
            if fields.len() == 1 { "it" } else { "them" }
        ),
    )
}
