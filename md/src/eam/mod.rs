//! The embedded-atom model: `Phi = sum_i F_i(rho_i) + sum_pairs phi(r_ij)`.
//!
//! The density is `rho_i = s_i + sum_{j != i} f_j(r_ij)`: for the SPAM twin
//! ([`KernelDensity`]) `f_j = m_j w(r)` with the self term `s_i = m_i w(0)`, exactly SPAM's
//! density (THEORY.md 2.1, 6.1); for a LAMMPS setfl file ([`TabulatedDensity`]) the file's
//! `f(r)` without a self term, LAMMPS's host density. Differentiating `Phi`,
//!
//! ```text
//! F_k = -dPhi/dr_k = -sum_j [F_k'(rho_k) f_j'(r_kj) + F_j'(rho_j) f_k'(r_kj) + phi'(r_kj)] rhat_kj
//! ```
//!
//! which for `f_j = m_j w` is `-sum_j (F_k' m_j + F_j' m_k) w'(r_kj) rhat_kj`; with
//! `F_i = m_i e(rho)` ([`EosEmbedding`]) that is `m_k` times SPAM's
//! `-sum_j m_j (P_k/rho_k^2 + P_j/rho_j^2) grad_k w_kj`, for any masses (THEORY.md 6.2, 6.3).
//!
//! [`EamEngine`] makes two passes over one neighbour list with the shared loops of
//! [`isomorph_core::pairs`]: the densities, then (with every `F_i'` known) the forces.

mod engine;
mod force_law;
mod setfl_map;

pub use engine::{EamEngine, SetflEngine, setfl_engine};
pub use force_law::{
    DensityFunction, Embedding, EosEmbedding, KernelDensity, NoPair, TabulatedDensity, TabulatedEmbedding,
    TabulatedPair,
};
pub use setfl_map::{
    EmbeddingEos, OutsideDomain, SetflGrid, density_table, embedding_table, pair_table, radial_spacing,
    setfl_from_embedding, tables_cutoff,
};

pub use isomorph_core::model::EmbeddingForm;
