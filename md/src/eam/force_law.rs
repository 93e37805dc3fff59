//! The parts of an embedded-atom model: the embedding `F_i(rho)`, the density function
//! `f_j(r)` with its self term, and the pair term `phi(r)`, analytic or tabulated as LAMMPS
//! interpolates a setfl file.

use crate::potential::PairPotential;
use isomorph_core::eos::EquationOfState;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::model::EmbeddingForm;
use isomorph_core::setfl::{LammpsSpline, Setfl};
use isomorph_core::{CoreError, Result};

/// An embedding function `F_i(rho)` for a particle of mass `m_i`.
pub trait Embedding: Send + Sync + std::fmt::Debug {
    /// `F(rho)` for a particle of mass `mass`.
    fn energy(&self, mass: f64, rho: f64) -> f64;
    /// `dF/drho`.
    fn derivative(&self, mass: f64, rho: f64) -> f64;
    /// The densities `[lo, hi]` where `F` is defined.
    fn domain(&self) -> (f64, f64);
    /// `Ok` if `rho` is finite and inside the domain.
    fn check_density(&self, rho: f64) -> Result<()> {
        let (lo, hi) = self.domain();
        if rho.is_finite() && rho >= lo && rho <= hi {
            Ok(())
        } else {
            Err(CoreError::invalid(
                "rho",
                format!("a finite density in [{lo}, {hi}], the domain of {}, got {rho}", self.describe()),
            ))
        }
    }
    /// A short description for reports.
    fn describe(&self) -> String;
    /// Checks parameters; called once when an engine is built.
    fn validate(&self) -> Result<()> {
        Ok(())
    }
}

/// `F_i(rho) = m_i e(rho)` of an equation of state. Its derivative is computed as the
/// model's [`EmbeddingForm`] says: `m_i (P/(rho*rho))` through
/// [`EquationOfState::pressure_over_rho2`], the same arithmetic as the SPAM twin (so with unit
/// masses the twins' forces agree to the last bit), or `m_i de/drho` in the EOS's closed form
/// ([`EquationOfState::specific_energy_derivative`], `m (rho - rho0)` for the cubic fluid): the
/// same Hamiltonian, rounded differently from SPAM, so that the twins differ by round-off from
/// the start (THEORY.md 6.7, 6.8).
#[derive(Clone, Debug, PartialEq)]
pub struct EosEmbedding<E> {
    eos: E,
    form: EmbeddingForm,
}

impl<E: EquationOfState> EosEmbedding<E> {
    /// The embedding of `eos`, with `F'` computed as `form` says.
    pub fn new(eos: E, form: EmbeddingForm) -> Self {
        Self { eos, form }
    }

    /// The equation of state.
    pub fn eos(&self) -> &E {
        &self.eos
    }

    /// How `F'` is computed.
    pub fn form(&self) -> EmbeddingForm {
        self.form
    }
}

impl<E: EquationOfState> Embedding for EosEmbedding<E> {
    #[inline(always)]
    fn energy(&self, mass: f64, rho: f64) -> f64 {
        mass * self.eos.specific_energy(rho)
    }
    #[inline(always)]
    fn derivative(&self, mass: f64, rho: f64) -> f64 {
        match self.form {
            EmbeddingForm::PressureOverRho2 => mass * self.eos.pressure_over_rho2(rho),
            EmbeddingForm::ClosedForm => mass * self.eos.specific_energy_derivative(rho),
        }
    }
    fn domain(&self) -> (f64, f64) {
        self.eos.domain()
    }
    fn check_density(&self, rho: f64) -> Result<()> {
        self.eos.check_density(rho)
    }
    fn describe(&self) -> String {
        match self.form {
            EmbeddingForm::PressureOverRho2 => format!("embedding F = m e(rho) of {}", self.eos.describe()),
            EmbeddingForm::ClosedForm => format!("embedding F = m e(rho) of {}, closed-form F'", self.eos.describe()),
        }
    }
    fn validate(&self) -> Result<()> {
        self.eos.validate()
    }
}

/// One table per element, looked up by the particle's mass: a LAMMPS alloy with one element
/// per atom type, the types told apart by their masses (as the export makes them). With one
/// element, every mass uses it (a setfl file's element serves every type).
#[derive(Clone, Debug, PartialEq)]
struct PerElement<T> {
    masses: Vec<f64>,
    items: Vec<T>,
}

impl<T> PerElement<T> {
    fn new(elements: Vec<(f64, T)>) -> Result<Self> {
        if elements.is_empty() {
            return Err(CoreError::invalid("setfl elements", "at least one element, got none"));
        }
        let (masses, items) = elements.into_iter().unzip();
        Ok(Self { masses, items })
    }

    /// The element of mass `mass` (the first for a mass not among them).
    #[inline(always)]
    fn get(&self, mass: f64) -> &T {
        if self.items.len() == 1 {
            return &self.items[0];
        }
        let k = self.masses.iter().position(|&m| m == mass).unwrap_or(0);
        &self.items[k]
    }

    fn first(&self) -> &T {
        &self.items[0]
    }
}

/// The embedding function of a setfl file, interpolated as LAMMPS does, of the host density
/// `rho_bar = rho - offset` (`offset` 0 for LAMMPS's convention, the default); one table per
/// element for an alloy. Host densities above the table's `(Nrho - 1) drho` are errors
/// (LAMMPS extrapolates linearly).
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedEmbedding {
    splines: PerElement<LammpsSpline>,
    offset: f64,
    source: String,
}

impl TabulatedEmbedding {
    /// The embedding of `setfl`; `source` names it in reports.
    pub fn from_setfl(setfl: &Setfl, source: impl Into<String>) -> Result<Self> {
        setfl.validate()?;
        Ok(Self {
            splines: PerElement::new(vec![(setfl.mass, setfl.embedding_spline()?)])?,
            offset: 0.0,
            source: source.into(),
        })
    }

    /// An alloy's embeddings: for each element its mass and its table `F(k drho)`.
    pub fn alloy(elements: &[(f64, &[f64])], drho: f64, source: impl Into<String>) -> Result<Self> {
        let splines =
            elements.iter().map(|(m, t)| LammpsSpline::new(t, drho).map(|s| (*m, s))).collect::<Result<_>>()?;
        Ok(Self { splines: PerElement::new(splines)?, offset: 0.0, source: source.into() })
    }

    /// The same embedding as a function of `rho = rho_bar + offset`, for an engine whose
    /// density includes a self term `offset`.
    pub fn with_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }
}

impl Embedding for TabulatedEmbedding {
    #[inline(always)]
    fn energy(&self, mass: f64, rho: f64) -> f64 {
        self.splines.get(mass).value(rho - self.offset)
    }
    #[inline(always)]
    fn derivative(&self, mass: f64, rho: f64) -> f64 {
        self.splines.get(mass).derivative(rho - self.offset)
    }
    fn domain(&self) -> (f64, f64) {
        let x_max = self.splines.items.iter().map(LammpsSpline::x_max).fold(f64::INFINITY, f64::min);
        (self.offset, self.offset + x_max)
    }
    fn describe(&self) -> String {
        format!("tabulated embedding F(rho) from {} (LAMMPS eam/alloy interpolation)", self.source)
    }
}

/// How each neighbour contributes to a particle's density, and the self term.
pub trait DensityFunction: Send + Sync + std::fmt::Debug {
    /// The range.
    fn range(&self) -> f64;
    /// `f_j(r)`: what a neighbour of mass `m_j` at squared distance `r2` adds to the density.
    fn value_r2(&self, m_j: f64, r2: f64) -> f64;
    /// The self term of a particle of mass `m_i`.
    fn self_term(&self, m_i: f64) -> f64;
    /// The embedding part of the pair force over `r`: `-(F_i' f_j'(r) + F_j' f_i'(r))/r`.
    fn force_over_r_r2(&self, fp_i: f64, fp_j: f64, m_i: f64, m_j: f64, r2: f64) -> f64;
    /// A short description for reports.
    fn describe(&self) -> String;
}

/// `f_j(r) = m_j w(r)` with the self term `m_i w(0)`: SPAM's density.
#[derive(Clone, Debug, PartialEq)]
pub struct KernelDensity<K = Lucy> {
    kernel: K,
    w0: f64,
}

impl<K: WeightFunction> KernelDensity<K> {
    /// The density of `kernel`.
    pub fn new(kernel: K) -> Self {
        let w0 = kernel.value(0.0);
        Self { kernel, w0 }
    }

    /// The kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }
}

impl<K: WeightFunction> DensityFunction for KernelDensity<K> {
    fn range(&self) -> f64 {
        self.kernel.h()
    }
    #[inline(always)]
    fn value_r2(&self, m_j: f64, r2: f64) -> f64 {
        // SPAM's arithmetic: masses[j] * kernel.value_r2(r2).
        m_j * self.kernel.value_r2(r2)
    }
    #[inline(always)]
    fn self_term(&self, m_i: f64) -> f64 {
        m_i * self.w0
    }
    #[inline(always)]
    fn force_over_r_r2(&self, fp_i: f64, fp_j: f64, m_i: f64, m_j: f64, r2: f64) -> f64 {
        -(fp_i * m_j + fp_j * m_i) * self.kernel.derivative_over_r_r2(r2)
    }
    fn describe(&self) -> String {
        format!("density m_j w(r) with self term, Lucy kernel h = {}", self.kernel.h())
    }
}

/// A setfl file's density function `f(r)`, interpolated as LAMMPS does, zero at and beyond
/// the file's cutoff, no self term; one per element for an alloy (what atom `j` adds to the
/// density of `i` is `f` of `j`'s element).
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedDensity {
    splines: PerElement<LammpsSpline>,
    cutoff: f64,
    cutoff2: f64,
}

impl TabulatedDensity {
    /// The density function of `setfl`.
    pub fn from_setfl(setfl: &Setfl) -> Result<Self> {
        setfl.validate()?;
        Self::with_splines(vec![(setfl.mass, setfl.density_spline()?)], setfl.cutoff)
    }

    /// An alloy's density functions: for each element its mass and its table `f(k dr)`.
    pub fn alloy(elements: &[(f64, &[f64])], dr: f64, cutoff: f64) -> Result<Self> {
        let splines = elements.iter().map(|(m, t)| LammpsSpline::new(t, dr).map(|s| (*m, s))).collect::<Result<_>>()?;
        Self::with_splines(splines, cutoff)
    }

    fn with_splines(splines: Vec<(f64, LammpsSpline)>, cutoff: f64) -> Result<Self> {
        Ok(Self { splines: PerElement::new(splines)?, cutoff, cutoff2: cutoff * cutoff })
    }
}

impl DensityFunction for TabulatedDensity {
    fn range(&self) -> f64 {
        self.cutoff
    }
    #[inline(always)]
    fn value_r2(&self, m_j: f64, r2: f64) -> f64 {
        if r2 < self.cutoff2 { self.splines.get(m_j).value(r2.sqrt()) } else { 0.0 }
    }
    #[inline(always)]
    fn self_term(&self, _m_i: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn force_over_r_r2(&self, fp_i: f64, fp_j: f64, m_i: f64, m_j: f64, r2: f64) -> f64 {
        if r2 < self.cutoff2 && r2 > 0.0 {
            let r = r2.sqrt();
            // LAMMPS: psip = fp[i]*rhojp + fp[j]*rhoip (+ phip); fpair = -psip/r.
            if self.splines.items.len() == 1 {
                let fp = self.splines.first().derivative(r);
                -(fp_i * fp + fp_j * fp) * (1.0 / r)
            } else {
                let (rho_jp, rho_ip) = (self.splines.get(m_j).derivative(r), self.splines.get(m_i).derivative(r));
                -(fp_i * rho_jp + fp_j * rho_ip) * (1.0 / r)
            }
        } else {
            0.0
        }
    }
    fn describe(&self) -> String {
        format!("tabulated density function f(r), cutoff {}", self.cutoff)
    }
}

/// No pair term.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoPair;

impl PairPotential for NoPair {
    fn range(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn energy_r2(&self, _m_i: f64, _m_j: f64, _r2: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn force_over_r_r2(&self, _m_i: f64, _m_j: f64, _r2: f64) -> f64 {
        0.0
    }
    fn describe(&self) -> String {
        "no pair term".into()
    }
}

/// A setfl file's pair part, tabulated as `r phi(r)` and interpolated as LAMMPS does; zero at
/// and beyond the cutoff.
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedPair {
    spline: LammpsSpline,
    cutoff: f64,
    cutoff2: f64,
    zero: bool,
}

impl TabulatedPair {
    /// The pair part of `setfl`.
    pub fn from_setfl(setfl: &Setfl) -> Result<Self> {
        setfl.validate()?;
        Self::from_table(&setfl.r_phi, setfl.dr, setfl.cutoff)
    }

    /// The pair part of the table `r phi(k dr)` (one table for every pair of elements).
    pub fn from_table(r_phi: &[f64], dr: f64, cutoff: f64) -> Result<Self> {
        Ok(Self {
            spline: LammpsSpline::new(r_phi, dr)?,
            cutoff,
            cutoff2: cutoff * cutoff,
            zero: r_phi.iter().all(|&v| v == 0.0),
        })
    }

    /// Whether the table is identically zero.
    pub fn is_zero(&self) -> bool {
        self.zero
    }
}

impl PairPotential for TabulatedPair {
    fn range(&self) -> f64 {
        if self.zero { 0.0 } else { self.cutoff }
    }
    #[inline(always)]
    fn energy_r2(&self, _m_i: f64, _m_j: f64, r2: f64) -> f64 {
        if r2 < self.cutoff2 && r2 > 0.0 {
            let r = r2.sqrt();
            self.spline.value(r) * (1.0 / r)
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn force_over_r_r2(&self, _m_i: f64, _m_j: f64, r2: f64) -> f64 {
        if r2 < self.cutoff2 && r2 > 0.0 {
            let r = r2.sqrt();
            let (z2, z2p) = self.spline.value_and_derivative(r);
            let recip = 1.0 / r;
            let phi = z2 * recip;
            let phip = z2p * recip - phi * recip;
            -phip * recip
        } else {
            0.0
        }
    }
    fn describe(&self) -> String {
        format!("tabulated pair term r phi(r), cutoff {}", self.cutoff)
    }
}
