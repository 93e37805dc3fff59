//! `pair_style eam/alloy`: the setfl tables of an embedded-atom model, one element per atom
//! type (or a copied file's one element for all), refined until LAMMPS's spline of each is
//! within [`SETFL_TARGET_ERROR`] of the model, and the engine that runs them as LAMMPS does.

use super::reference::relative;
use super::{
    PairSection, SAMPLES, SETFL_FILE, SETFL_MAX_POINTS, SETFL_MIN_POINTS, SETFL_TARGET_ERROR, SetflGridReport,
    max_error, refuse,
};
use isomorph_core::Result;
use isomorph_core::addons::CorePotential;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::setfl::{LammpsSpline, Setfl, SetflElement, SetflSpacing, setfl_text};
use isomorph_md::eam::{
    EamEngine, Embedding, OutsideDomain, TabulatedDensity, TabulatedEmbedding, TabulatedPair, density_table,
    embedding_table, pair_table, radial_spacing, tables_cutoff,
};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The LAMMPS-like engine of an alloy's tables.
pub type TablesEngine<const D: usize> = EamEngine<D, TabulatedEmbedding, TabulatedDensity, TabulatedPair>;

/// The tables of an `eam/alloy` file with one element per atom type.
#[derive(Clone, Debug)]
pub struct EamTables {
    elements: Vec<String>,
    masses: Vec<f64>,
    /// `F_a(k drho)` per element (empty for a copied one-element file used by every type).
    embedding: Vec<Vec<f64>>,
    /// `f_a(k dr)` per element.
    density: Vec<Vec<f64>>,
    /// `r phi(r)`, the same for every pair of elements.
    r_phi: Vec<f64>,
    drho: f64,
    dr: f64,
    cutoff: f64,
    pub errors: BTreeMap<String, f64>,
    range: BTreeMap<String, [f64; 2]>,
    /// One element shared by all types (a copied file).
    shared: bool,
}

/// Largest |spline - exact| and |spline' - exact'| over samples of `[lo, hi]`, and the
/// largest |exact|, |exact'| there.
fn spline_errors(spline: &LammpsSpline, lo: f64, hi: f64, exact: &dyn Fn(f64) -> Option<(f64, f64)>) -> [f64; 4] {
    let delta = spline.delta();
    let mut out = [0.0f64; 4];
    let first = (lo / delta).floor().max(0.0) as usize;
    let last = ((hi / delta).ceil() as usize).min(spline.len() - 1);
    for k in first..last {
        for p in std::iter::once(0.0).chain(SAMPLES) {
            let x = (k as f64 + p) * delta;
            if x < lo || x > hi {
                continue;
            }
            let Some((v, d)) = exact(x) else { continue };
            let (sv, sd) = spline.value_and_derivative(x);
            out[0] = out[0].max((sv - v).abs());
            out[1] = out[1].max((sd - d).abs());
            out[2] = out[2].max(v.abs());
            out[3] = out[3].max(d.abs());
        }
    }
    out
}

/// Doubles the intervals of a grid from [`SETFL_MIN_POINTS`] until `error(n)` is at most
/// [`SETFL_TARGET_ERROR`]; returns the smallest such `n`, or the best one up to
/// [`SETFL_MAX_POINTS`].
fn refine(mut error: impl FnMut(usize) -> Result<f64>) -> Result<usize> {
    let mut n = SETFL_MIN_POINTS;
    let mut best = (f64::INFINITY, n);
    while n <= SETFL_MAX_POINTS {
        let e = error(n)?;
        if e < best.0 {
            best = (e, n);
        }
        if e <= SETFL_TARGET_ERROR {
            return Ok(n);
        }
        n = 2 * n - 1;
    }
    Ok(best.1)
}

impl EamTables {
    /// The tables of `F_i = m_i e(rho)` with density `m_j w(r)` (and the core potential as
    /// the pair part), one element per mass in `types`; grids refined until the
    /// interpolation errors over the occurring range are below [`SETFL_TARGET_ERROR`].
    pub fn from_embedding(
        embedding: &dyn Embedding,
        types: &[f64],
        kernel: &Lucy,
        core: Option<&CorePotential>,
        r_min: f64,
        rho_bar: [f64; 2],
    ) -> Result<Self> {
        let w0 = kernel.value(0.0);
        let cutoff = tables_cutoff(kernel, core);
        let r_lo = if r_min.is_finite() { 0.5 * r_min } else { 0.0 };
        // The host densities the run may visit: the initial range widened by half on both
        // sides; the table goes to twice the largest initial one (LAMMPS extrapolates F
        // linearly beyond its last point, which would be a silent error).
        let scale = rho_bar[1].max(types.iter().fold(0.0f64, |a, &m| a.max(m * w0)));
        let rho_range = [0.5 * rho_bar[0], 1.5 * rho_bar[1].max(scale)];
        let rho_max = 2.0 * scale;

        let (lo_dom, hi_dom) = embedding.domain();
        let exact_embed = |m: f64| {
            move |bar: f64| -> Option<(f64, f64)> {
                let rho = bar + m * w0;
                if rho > 0.0 && rho >= lo_dom && rho <= hi_dom {
                    Some((embedding.energy(m, rho), embedding.derivative(m, rho)))
                } else {
                    None
                }
            }
        };
        // F_a(rho_bar) = F(m_a, rho_bar + m_a w0), continued linearly outside the EOS's domain.
        let embed_table = |m: f64, n: usize| -> Result<Vec<f64>> {
            embedding_table(embedding, m, w0, rho_max / (n as f64 - 1.0), n, OutsideDomain::ContinueLinearly)
        };
        let embed_errors = |n: usize| -> Result<[f64; 2]> {
            let drho = rho_max / (n as f64 - 1.0);
            let mut worst = [0.0f64; 2];
            for &m in types {
                let spline = LammpsSpline::new(&embed_table(m, n)?, drho)?;
                let e = spline_errors(&spline, rho_range[0], rho_range[1], &exact_embed(m));
                worst[0] = worst[0].max(relative(e[0], e[2]));
                worst[1] = worst[1].max(relative(e[1], e[3]));
            }
            Ok(worst)
        };
        let nrho = refine(|n| embed_errors(n).map(|e| e[0].max(e[1])))?;
        let e_embed = embed_errors(nrho)?;

        let density_of = |m: f64, n: usize| density_table(kernel, m, radial_spacing(cutoff, n), n);
        let pair_of = |n: usize| pair_table(core, radial_spacing(cutoff, n), n);
        let radial_errors = |n: usize| -> Result<[f64; 4]> {
            let dr = radial_spacing(cutoff, n);
            let spline = LammpsSpline::new(&density_of(1.0, n), dr)?;
            let h = kernel.h();
            let d = spline_errors(&spline, r_lo, h, &|r| (r < h).then(|| (kernel.value(r), kernel.derivative(r))));
            let mut out = [relative(d[0], d[2]), relative(d[1], d[3]), 0.0, 0.0];
            if let Some(c) = core {
                // LAMMPS: phi = z2/r, phi' = z2'/r - phi/r; errors of phi and phi' over r >= r_lo.
                let spline = LammpsSpline::new(&pair_of(n), dr)?;
                let s = c.sigma();
                let lo = r_lo.max(dr);
                let (mut ev, mut ed, mut sv, mut sd) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
                let first = (lo / dr).floor() as usize;
                let last = ((s / dr).ceil() as usize).min(n - 1);
                for k in first..last {
                    for p in std::iter::once(0.0).chain(SAMPLES) {
                        let r = (k as f64 + p) * dr;
                        if r < lo || r >= s {
                            continue;
                        }
                        let (z2, z2p) = spline.value_and_derivative(r);
                        let phi = z2 / r;
                        let phip = z2p / r - phi / r;
                        let exact = c.energy_r2(r * r);
                        let exact_p = -c.force_over_r_r2(r * r) * r;
                        ev = ev.max((phi - exact).abs());
                        ed = ed.max((phip - exact_p).abs());
                        sv = sv.max(exact.abs());
                        sd = sd.max(exact_p.abs());
                    }
                }
                out[2] = relative(ev, sv);
                out[3] = relative(ed, sd);
            }
            Ok(out)
        };
        let nr = refine(|n| radial_errors(n).map(|e| e.iter().fold(0.0f64, |a, &b| a.max(b))))?;
        let e_radial = radial_errors(nr)?;

        let mut errors = BTreeMap::from([
            ("embedding_energy F".to_string(), e_embed[0]),
            ("embedding_derivative F'".to_string(), e_embed[1]),
            ("density_function f".to_string(), e_radial[0]),
            ("density_derivative f'".to_string(), e_radial[1]),
        ]);
        if core.is_some() {
            errors.insert("pair_energy phi".to_string(), e_radial[2]);
            errors.insert("pair_force phi'".to_string(), e_radial[3]);
        }
        let elements: Vec<String> =
            if types.len() == 1 { vec!["X".into()] } else { (1..=types.len()).map(|k| format!("X{k}")).collect() };
        Ok(Self {
            elements,
            masses: types.to_vec(),
            embedding: types.iter().map(|&m| embed_table(m, nrho)).collect::<Result<_>>()?,
            density: types.iter().map(|&m| density_of(m, nr)).collect(),
            r_phi: pair_of(nr),
            drho: rho_max / (nrho as f64 - 1.0),
            dr: radial_spacing(cutoff, nr),
            cutoff,
            errors,
            range: BTreeMap::from([("r".to_string(), [r_lo, cutoff]), ("rho_bar".to_string(), rho_range)]),
            shared: false,
        })
    }

    /// A copied setfl file, with the core potential added to its pair part; its one
    /// element serves every atom type. Our engine interpolates the file exactly as LAMMPS
    /// does, so the file contributes no interpolation difference; a folded-in core does.
    pub fn from_setfl(
        setfl: &Setfl,
        path: &Path,
        core: Option<&CorePotential>,
        n_types: usize,
        r_min: f64,
    ) -> Result<Self> {
        setfl.validate()?;
        let mut r_phi = setfl.r_phi.clone();
        let mut errors = BTreeMap::from([("setfl tables (same interpolation in both codes)".to_string(), 0.0)]);
        let r_lo = if r_min.is_finite() { 0.5 * r_min } else { 0.0 };
        if let Some(c) = core {
            if c.sigma() > setfl.cutoff {
                return Err(refuse(format!(
                    "a core range within the setfl file's cutoff, to fold the core potential into its pair part r*phi; sigma = {} > cutoff {} of {}",
                    c.sigma(),
                    setfl.cutoff,
                    path.display()
                )));
            }
            for (k, z) in r_phi.iter_mut().enumerate() {
                let r = k as f64 * setfl.dr;
                *z += r * c.energy_r2(r * r);
            }
            let core_only: Vec<f64> = (0..setfl.nr())
                .map(|k| {
                    let r = k as f64 * setfl.dr;
                    r * c.energy_r2(r * r)
                })
                .collect();
            let spline = LammpsSpline::new(&core_only, setfl.dr)?;
            let e = spline_errors(&spline, r_lo, c.sigma(), &|r| {
                Some((r * c.energy_r2(r * r), c.energy_r2(r * r) - c.force_over_r_r2(r * r) * r * r))
            });
            errors.insert("core pair term r*phi".to_string(), relative(e[0], e[2]));
            errors.insert("core pair term (r*phi)'".to_string(), relative(e[1], e[3]));
        }
        let name = if setfl.element.is_empty() { "X".to_string() } else { setfl.element.clone() };
        Ok(Self {
            elements: vec![name; n_types],
            masses: vec![setfl.mass],
            embedding: vec![setfl.embedding.clone()],
            density: vec![setfl.density.clone()],
            r_phi,
            drho: setfl.drho,
            dr: setfl.dr,
            cutoff: setfl.cutoff,
            errors,
            range: BTreeMap::from([
                ("r".to_string(), [r_lo, setfl.cutoff]),
                ("rho_bar".to_string(), [0.0, setfl.rho_max()]),
            ]),
            shared: true,
        })
    }

    /// The engine that runs these tables as LAMMPS does (`PairEAM::compute`): densities and
    /// `F` from [`LammpsSpline`]s of the element of each particle's mass (a shared element
    /// for every mass), the host density without a self term, `phi = z2/r` from the spline
    /// `z2` of `r phi`.
    pub fn engine<const D: usize>(&self, hood: Neighbourhood<D>) -> Result<TablesEngine<D>> {
        let masses: &[f64] = if self.shared { &self.masses[..1] } else { &self.masses };
        let embedding: Vec<(f64, &[f64])> =
            masses.iter().zip(&self.embedding).map(|(&m, t)| (m, t.as_slice())).collect();
        let density: Vec<(f64, &[f64])> = masses.iter().zip(&self.density).map(|(&m, t)| (m, t.as_slice())).collect();
        EamEngine::new(
            TabulatedEmbedding::alloy(&embedding, self.drho, SETFL_FILE)?,
            TabulatedDensity::alloy(&density, self.dr, self.cutoff)?,
            TabulatedPair::from_table(&self.r_phi, self.dr, self.cutoff)?,
            hood,
        )
    }

    /// The element names of the file (one, for a shared element).
    fn file_elements(&self) -> Vec<String> {
        if self.shared { vec![self.elements[0].clone()] } else { self.elements.clone() }
    }

    /// The file's text, by the one setfl writer ([`setfl_text`]): per element its header
    /// line, `F` and `f`, then `r*phi` (the same table) for every pair `i >= j`.
    pub fn to_text(&self, comment: &str) -> Result<String> {
        let comments = [
            format!("isomorph export-lammps: {comment}"),
            "F_a(rho_bar) = m_a e(rho_bar + m_a w(0)), f_a(r) = m_a w(r), r*phi = r phi_core(r) (zero without a core potential)".to_string(),
            format!(
                "units lj; pair_style eam/alloy; Nrho = {}, Nr = {}; interpolation error <= {:.2e} (isomorph export-lammps --json)",
                self.embedding[0].len(),
                self.density[0].len(),
                max_error(&self.errors)
            ),
        ];
        let names = self.file_elements();
        let elements: Vec<SetflElement> = names
            .iter()
            .enumerate()
            .map(|(a, name)| SetflElement {
                name: name.clone(),
                atomic_number: 0,
                mass: self.masses[a],
                lattice_constant: 0.0,
                lattice_type: "none".into(),
                embedding: self.embedding[a].clone(),
                density: self.density[a].clone(),
            })
            .collect();
        let spacing = SetflSpacing { drho: self.drho, dr: self.dr, cutoff: self.cutoff };
        setfl_text(&comments, &elements, &spacing, |_, _| &self.r_phi)
    }

    pub fn pair_section(&self, types: &[f64], r_min: f64, rho_bar: [f64; 2], cutoff: f64) -> PairSection {
        let mut lines = format!("pair_style eam/alloy\npair_coeff * * {SETFL_FILE} {}\n", self.elements.join(" "));
        lines.push_str("# eam/alloy sets each type's mass from its element; the scene's masses, exactly:\n");
        for (t, m) in types.iter().enumerate() {
            let _ = writeln!(lines, "mass {} {m:?}", t + 1);
        }
        let mut initial = BTreeMap::from([("r".to_string(), [r_min, cutoff])]);
        if rho_bar[0].is_finite() {
            initial.insert("rho_bar".to_string(), rho_bar);
        }
        let bound = max_error(&self.errors);
        PairSection {
            lines,
            errors: self.errors.clone(),
            interpolation_range: self.range.clone(),
            initial_range: initial,
            grid: Some(SetflGridReport {
                nrho: self.embedding[0].len(),
                drho: self.drho,
                nr: self.density[0].len(),
                dr: self.dr,
                cutoff: self.cutoff,
                elements: self.elements.clone(),
            }),
            comment: format!(
                "# Embedded-atom model from {SETFL_FILE} (setfl: Nrho = {}, drho = {:e}, Nr = {}, dr = {:e}, cutoff {});\n\
                 # LAMMPS's spline of its tables differs from the analytic model by <= {bound:.2e} of each term's largest value.",
                self.embedding[0].len(),
                self.drho,
                self.density[0].len(),
                self.dr,
                self.cutoff
            ),
        }
    }
}
