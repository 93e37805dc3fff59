//! The model registry: for each model, how to build its MD engine and its SPAM engine (its
//! own, or its twin's), the twin's energy offset, and the potential LAMMPS runs for it. It
//! sits above both engine crates, which know nothing of each other, and is what the command
//! line, the run loop's commands and the Python package all build engines through.
//!
//! | model | MD engine | SPAM engine | `E_SPAM - E_MD` | LAMMPS |
//! |---|---|---|---|---|
//! | `lucy` | Lucy pair potential `phi = m_i m_j w` | `P = rho^2/2` | `sum_i m_i^2 w(0)/2` | `pair_style table` |
//! | `barotropic` | twin: `eam` with `F = m e(rho)` of its EOS | its own | 0 | `eam/alloy` (twin) |
//! | `eam` | its own | twin: `barotropic` with the embedding's EOS | 0 | `eam/alloy` |
//! | `continuum` | none (dissipation, or `P(rho, e)`) | its own | none | refused |
//!
//! Adding a model: its type in `isomorph_core::model` (a variant of [`Model`]), a
//! [`Registration`] for it in a file here, and one line in [`registration!`]'s dispatch.
//! Each engine's time-step limits are the engine's own ([`Dynamics::time_step_limits`]).
//!
//! [`Dynamics::time_step_limits`]: isomorph_core::integrator::Dynamics::time_step_limits

mod barotropic;

pub use barotropic::{check_setfl_density, setfl_of_spam_model};
mod continuum;
mod eam;
mod lucy;

use isomorph_core::addons::CoreSpec;
use isomorph_core::geometry::SimulationBox;
use isomorph_core::model::{EmbeddingSpec, Model};
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::run::Engine;
use isomorph_core::scene::{EngineKind, NeighbourSpec, Scene};
use isomorph_core::{CoreError, Result};
use std::path::{Path, PathBuf};

/// Whether an engine starts a run or takes over a state from an earlier stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// The scene's initial state: the model's initial conditions (a continuum model's
    /// `initial_temperature`) apply.
    Fresh,
    /// A state an earlier stage left: it is taken as it is (specific energies included).
    Continuing,
}

/// What building an engine needs besides the model.
#[derive(Clone, Copy, Debug)]
pub struct BuildContext<'a, const D: usize> {
    /// The box.
    pub bx: &'a SimulationBox<D>,
    /// Neighbour-list settings.
    pub neighbour: &'a NeighbourSpec,
    /// Where the model's files are.
    pub base_dir: &'a Path,
    /// Whether the state is a fresh one (from a lattice or a file) or an earlier stage's.
    pub start: Start,
    /// Whether the fresh state came from a lattice (it then has no specific energies).
    pub from_lattice: bool,
}

impl<const D: usize> BuildContext<'_, D> {
    /// A neighbourhood for interactions of range `range`.
    pub fn neighbourhood(&self, range: f64) -> Result<Neighbourhood<D>> {
        Neighbourhood::new(self.bx.clone(), range, self.neighbour.skin, self.neighbour.list, self.neighbour.capacity)
    }
}

/// The potential LAMMPS runs for a model's MD side.
#[derive(Clone, Debug, PartialEq)]
pub enum LammpsPotential {
    /// Lucy's pair potential, `pair_style table`.
    Lucy {
        /// Smoothing length.
        h: f64,
    },
    /// An embedded-atom model of an equation of state, `pair_style eam/alloy` with a setfl
    /// file written from the model.
    Embedding {
        /// Smoothing length.
        h: f64,
        /// The embedding.
        spec: EmbeddingSpec,
        /// The core add-on, as the pair part.
        core: Option<CoreSpec>,
    },
    /// An embedded-atom model from a setfl file, `pair_style eam/alloy` with that file.
    SetflFile {
        /// The file.
        path: PathBuf,
        /// The core add-on, folded into the pair part.
        core: Option<CoreSpec>,
    },
}

/// What the registry knows of one model.
pub trait Registration {
    /// Whether engine `kind` runs this model itself (otherwise it runs the twin).
    fn native(&self, kind: EngineKind) -> bool;

    /// Builds this model's own engine of `kind` (called only where [`native`](Self::native)).
    fn build<const D: usize>(&self, kind: EngineKind, ctx: &BuildContext<'_, D>) -> Result<Engine<D>>;

    /// The model the other engine `kind` runs for this one (called where `build` gives
    /// `None`); an error says why there is none.
    fn twin(&self, kind: EngineKind) -> Result<Model>;

    /// `E_SPAM - E_MD` between this model's SPAM and MD sides for particles of `masses` in
    /// `dimension` dimensions.
    fn energy_offset(&self, masses: &[f64], dimension: usize) -> Result<f64>;

    /// The potential LAMMPS runs for this model's MD side; files resolve against `base_dir`.
    fn lammps_potential(&self, base_dir: &Path) -> Result<LammpsPotential>;
}

/// Calls `$body` with `$m` bound to the [`Registration`] of `$model`'s kind: the one place a
/// new model is registered.
macro_rules! registration {
    ($model:expr, $m:ident => $body:expr) => {
        match $model {
            Model::Lucy($m) => $body,
            Model::Barotropic($m) => $body,
            Model::Eam($m) => $body,
            Model::Continuum($m) => $body,
        }
    };
}

/// The model engine `kind` runs for `model`: the model itself where it is that engine's own,
/// else its twin.
pub fn engine_model(model: &Model, kind: EngineKind) -> Result<Model> {
    if registration!(model, m => m.native(kind)) { Ok(model.clone()) } else { registration!(model, m => m.twin(kind)) }
}

/// The MD model of `model`: itself or its MD twin.
pub fn md_model(model: &Model) -> Result<Model> {
    engine_model(model, EngineKind::Md)
}

/// The SPAM model of `model`: itself or its SPAM twin.
pub fn spam_model(model: &Model) -> Result<Model> {
    engine_model(model, EngineKind::Spam)
}

/// Builds engine `kind` for `model`: its own engine, or its twin's.
pub fn build_model_engine<const D: usize>(
    model: &Model,
    kind: EngineKind,
    ctx: &BuildContext<'_, D>,
) -> Result<Engine<D>> {
    let own = engine_model(model, kind)?;
    if !registration!(&own, m => m.native(kind)) {
        return Err(CoreError::invalid(
            "model",
            format!("a model engine `{kind:?}` can run; the twin of `{}` is not one", model.kind_name()),
        ));
    }
    registration!(&own, m => m.build(kind, ctx))
}

/// Builds engine `kind` for the scene's model in box `bx`, for a run that starts as `start` says.
pub fn build_engine_for<const D: usize>(
    scene: &Scene,
    kind: EngineKind,
    bx: &SimulationBox<D>,
    start: Start,
) -> Result<Engine<D>> {
    let ctx = BuildContext {
        bx,
        neighbour: &scene.neighbour,
        base_dir: &scene.base_dir,
        start,
        from_lattice: scene.lattice.is_some(),
    };
    build_model_engine(&scene.model, kind, &ctx)
}

/// Builds engine `kind` for the scene's model in box `bx`, from the scene's initial state.
///
/// A model of the other engine is mapped to its twin: an MD engine for a SPAM `barotropic`
/// model is its embedded-atom twin, a SPAM engine for an MD `eam` model is its barotropic
/// twin, so one scene drives both engines.
pub fn build_engine<const D: usize>(scene: &Scene, kind: EngineKind, bx: &SimulationBox<D>) -> Result<Engine<D>> {
    build_engine_for(scene, kind, bx, Start::Fresh)
}

/// `E_SPAM - E_MD` that the mapping predicts for `model`'s twins with these masses in
/// `dimension` dimensions: `sum_i m_i^2 w(0)/2` for the Lucy pair twin, 0 for every
/// embedded-atom twin; an error for a model without an MD twin.
pub fn energy_offset(model: &Model, masses: &[f64], dimension: usize) -> Result<f64> {
    registration!(model, m => m.energy_offset(masses, dimension))
}

/// The potential LAMMPS runs for `model`'s MD side, or an error saying why there is none.
pub fn lammps_potential(model: &Model, base_dir: &Path) -> Result<LammpsPotential> {
    registration!(model, m => m.lammps_potential(base_dir))
}

/// The refusal of a scene that LAMMPS (or an MD twin) cannot run, with the reason.
pub fn refuse(reason: impl Into<String>) -> CoreError {
    CoreError::invalid("scene for LAMMPS", reason.into())
}

/// The masses of `masses` without repeats, in order of first appearance.
pub fn distinct_masses(masses: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &m in masses {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}
