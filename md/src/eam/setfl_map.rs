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

/// What an embedding table holds where the embedding is not defined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutsideDomain {
    /// An error naming the host densities that leave the domain.
    Refuse,
    /// `F` continued linearly from the domain's edge (LAMMPS extrapolates linearly beyond the
    /// last point too, so tables that must reach beyond a domain's edge do the same).
    ContinueLinearly,
}

/// The embedding table of an element of mass `mass` as a function of LAMMPS's host density:
/// `F_a(k drho) = F(m, k drho + m w(0))` for `k = 0..n` (the self term `m w(0)` moved into the
/// embedding, THEORY.md 6.4). The one generator of embedding tables: model files and the
/// LAMMPS export use it.
pub fn embedding_table<F: Embedding + ?Sized>(
    embedding: &F,
    mass: f64,
    w0: f64,
    drho: f64,
    n: usize,
    outside: OutsideDomain,
) -> Result<Vec<f64>> {
    let offset = mass * w0;
    let (lo, hi) = embedding.domain();
    let mut table = Vec::with_capacity(n);
    for k in 0..n {
        let rho = k as f64 * drho + offset;
        let value = match outside {
            OutsideDomain::Refuse => {
                embedding.check_density(rho).map_err(|e| {
                    let rho_max = (n as f64 - 1.0) * drho;
                    CoreError::invalid(
                        "setfl rho_max",
                        format!(
                            "host densities 0..{rho_max} whose densities rho_bar + m w(0) = {offset}..{} lie in the embedding's domain; {e}",
                            rho_max + offset
                        ),
                    )
                })?;
                embedding.energy(mass, rho)
            }
            OutsideDomain::ContinueLinearly => {
                let edge = if rho < lo || rho <= 0.0 {
                    Some(lo.max(f64::MIN_POSITIVE))
                } else if rho > hi {
                    Some(hi)
                } else {
                    None
                };
                match edge {
                    None => embedding.energy(mass, rho),
                    Some(e) => embedding.energy(mass, e) + embedding.derivative(mass, e) * (rho - e),
                }
            }
        };
        table.push(value);
    }
    Ok(table)
}

/// The density function of an element of mass `mass`: `f_a(k dr) = m w(k dr)`, `k = 0..n`.
pub fn density_table(kernel: &Lucy, mass: f64, dr: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| mass * kernel.value(k as f64 * dr)).collect()
}

/// The pair part `r phi_core(r)` at `r = k dr`, `k = 0..n` (zero without a core potential).
pub fn pair_table(core: Option<&CorePotential>, dr: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let r = k as f64 * dr;
            core.map_or(0.0, |c| r * c.energy_r2(r * r))
        })
        .collect()
}

/// Where the radial tables end: the kernel support or the core range, whichever is larger.
pub fn tables_cutoff(kernel: &Lucy, core: Option<&CorePotential>) -> f64 {
    kernel.h().max(core.map_or(0.0, |c| c.sigma()))
}

/// The spacing of `n` radial points from 0 to `cutoff` inclusive.
pub fn radial_spacing(cutoff: f64, n: usize) -> f64 {
    cutoff / (n as f64 - 1.0)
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
    let table = embedding_table(embedding, mass, w0, drho, grid.nrho, OutsideDomain::Refuse)?;
    let cutoff = tables_cutoff(kernel, core);
    let dr = radial_spacing(cutoff, grid.nr);
    let density = density_table(kernel, mass, dr, grid.nr);
    let r_phi = pair_table(core, dr, grid.nr);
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
