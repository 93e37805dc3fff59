//! The embedded-atom mapping in both directions through LAMMPS setfl files: the tables of a
//! barotropic fluid's embedded-atom twin, and the equation of state of an embedding.

use super::force_law::Embedding;
use isomorph_core::addons::CorePotential;
use isomorph_core::eos::EquationOfState;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::setfl::Setfl;
use isomorph_core::{CoreError, Result};

/// The converse of the mapping: the equation of state of an embedding, for particles of
/// mass `mass` whose density includes the self term `offset` that the embedding's argument
/// leaves out (`m w(0)` for a setfl-style embedding, 0 for one built as `F = m e`):
/// `e(rho) = F(rho - offset)/m`, `P = rho^2 F'(rho - offset)/m` (THEORY.md 6.3).
#[derive(Clone, Debug, PartialEq)]
pub struct EmbeddingEos<F> {
    embedding: F,
    mass: f64,
    offset: f64,
}

impl<F: Embedding> EmbeddingEos<F> {
    /// The EOS of `embedding` for mass `mass` and self term `offset`.
    pub fn new(embedding: F, mass: f64, offset: f64) -> Result<Self> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(CoreError::invalid("mass", format!("a finite mass > 0, got {mass}")));
        }
        if !offset.is_finite() {
            return Err(CoreError::invalid("offset", format!("a finite self term, got {offset}")));
        }
        Ok(Self { embedding, mass, offset })
    }
}

impl<F: Embedding> EquationOfState for EmbeddingEos<F> {
    fn pressure(&self, rho: f64) -> f64 {
        rho * rho * self.pressure_over_rho2(rho)
    }
    fn specific_energy(&self, rho: f64) -> f64 {
        self.embedding.energy(self.mass, rho - self.offset) / self.mass
    }
    #[inline(always)]
    fn pressure_over_rho2(&self, rho: f64) -> f64 {
        self.embedding.derivative(self.mass, rho - self.offset) / self.mass
    }
    fn domain(&self) -> (f64, f64) {
        let (lo, hi) = self.embedding.domain();
        (lo + self.offset, hi + self.offset)
    }
    fn describe(&self) -> String {
        format!("P = rho^2 d(F/m)/drho of the {} (m = {})", self.embedding.describe(), self.mass)
    }
    fn validate(&self) -> Result<()> {
        self.embedding.validate()
    }
}

/// The grid of a setfl file written from a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetflGrid {
    /// Points of the embedding table.
    pub nrho: usize,
    /// The largest host density tabulated, `(Nrho - 1) drho`.
    pub rho_max: f64,
    /// Points of the radial tables, from `r = 0` to the cutoff.
    pub nr: usize,
}

/// The setfl tables of the embedded-atom twin of a barotropic fluid of particles of mass
/// `mass`: `F_EAM(rho_bar) = F(m, rho_bar + m w(0))` (the self term moved into the embedding,
/// THEORY.md 6.4), density function `m w(r)`, pair part `r phi_core(r)` (zero without a core
/// potential). The cutoff is the kernel support or the core range, whichever is larger, and
/// the radial grid ends exactly there (`dr = cutoff/(Nr - 1)`). The gradient add-on has no
/// setfl form and is not written.
pub fn setfl_from_embedding<F: Embedding>(
    embedding: &F,
    mass: f64,
    kernel: &Lucy,
    core: Option<&CorePotential>,
    grid: &SetflGrid,
    comment: &str,
) -> Result<Setfl> {
    if !(mass.is_finite() && mass > 0.0) {
        return Err(CoreError::invalid("mass", format!("a finite mass > 0, got {mass}")));
    }
    if grid.nrho < isomorph_core::setfl::MIN_POINTS || grid.nr < isomorph_core::setfl::MIN_POINTS {
        return Err(CoreError::invalid(
            "setfl grid",
            format!(
                "at least {} points per table, got Nrho = {}, Nr = {}",
                isomorph_core::setfl::MIN_POINTS,
                grid.nrho,
                grid.nr
            ),
        ));
    }
    if !(grid.rho_max.is_finite() && grid.rho_max > 0.0) {
        return Err(CoreError::invalid("setfl rho_max", format!("a finite host density > 0, got {}", grid.rho_max)));
    }
    let w0 = kernel.value(0.0);
    let offset = mass * w0;
    let drho = grid.rho_max / (grid.nrho as f64 - 1.0);
    let mut table = Vec::with_capacity(grid.nrho);
    for k in 0..grid.nrho {
        let rho = k as f64 * drho + offset;
        embedding.check_density(rho).map_err(|e| {
            CoreError::invalid(
                "setfl rho_max",
                format!(
                    "host densities 0..{} whose densities rho_bar + m w(0) = {offset}..{} lie in the embedding's domain; {e}",
                    grid.rho_max,
                    grid.rho_max + offset
                ),
            )
        })?;
        table.push(embedding.energy(mass, rho));
    }
    let cutoff = kernel.h().max(core.map_or(0.0, |c| c.sigma()));
    let dr = cutoff / (grid.nr as f64 - 1.0);
    let density: Vec<f64> = (0..grid.nr).map(|k| mass * kernel.value(k as f64 * dr)).collect();
    let r_phi: Vec<f64> = (0..grid.nr)
        .map(|k| {
            let r = k as f64 * dr;
            core.map_or(0.0, |c| r * c.energy_r2(r * r))
        })
        .collect();
    let setfl = Setfl {
        comments: [
            format!("isomorph embedded-atom twin: {comment}"),
            format!(
                "F(rho_bar) = m e(rho_bar + m w(0)), f(r) = m w(r) (Lucy kernel, {}D, h = {}), r*phi = r phi_core; m = {mass}, m w(0) = {offset}",
                kernel.dimension(),
                kernel.h()
            ),
            "units lj; LAMMPS pair_style eam/alloy".into(),
        ],
        element: "X".into(),
        atomic_number: 0,
        mass,
        lattice_constant: 0.0,
        lattice_type: "none".into(),
        drho,
        dr,
        cutoff,
        embedding: table,
        density,
        r_phi,
    };
    setfl.validate()?;
    Ok(setfl)
}
