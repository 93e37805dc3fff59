//! Pair potentials: one small trait, one type per potential.

use isomorph_core::kernel::{Lucy, WeightFunction};

/// A central pair potential `phi(r)` for particles of masses `m_i`, `m_j`, written as a
/// function of `r^2` so the pair loop needs no square root of its own.
pub trait PairPotential: Send + Sync + std::fmt::Debug {
    /// The range: `phi` and its derivative vanish beyond it.
    fn range(&self) -> f64;
    /// `phi(r)`.
    fn energy_r2(&self, m_i: f64, m_j: f64, r2: f64) -> f64;
    /// `-phi'(r)/r`: multiplied by `r_i - r_j` it gives the force on `i`.
    fn force_over_r_r2(&self, m_i: f64, m_j: f64, r2: f64) -> f64;
    /// A short description for reports.
    fn describe(&self) -> String;
}

/// Lucy's pair potential `phi(r) = m_i m_j w(r)`, the MD twin of SPAM with `P = rho^2/2`.
#[derive(Clone, Debug)]
pub struct LucyPair {
    kernel: Lucy,
}

impl LucyPair {
    /// The potential for a kernel.
    pub fn new(kernel: Lucy) -> Self {
        Self { kernel }
    }

    /// The kernel.
    pub fn kernel(&self) -> &Lucy {
        &self.kernel
    }
}

impl PairPotential for LucyPair {
    fn range(&self) -> f64 {
        self.kernel.h()
    }

    #[inline(always)]
    fn energy_r2(&self, m_i: f64, m_j: f64, r2: f64) -> f64 {
        (m_i * m_j) * self.kernel.value_r2(r2)
    }

    #[inline(always)]
    fn force_over_r_r2(&self, m_i: f64, m_j: f64, r2: f64) -> f64 {
        // The same arithmetic as the SPAM pair term with m_j (P_i/rho_i^2 + P_j/rho_j^2):
        // a coefficient times -w'(r)/r, which is what makes the twins agree bit for bit.
        -(m_i * m_j) * self.kernel.derivative_over_r_r2(r2)
    }

    fn describe(&self) -> String {
        format!("Lucy pair potential phi = m_i m_j w(r), h = {}", self.kernel.h())
    }
}
