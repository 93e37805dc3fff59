//! `isomorph export-lammps`: a complete, runnable LAMMPS deck for the MD side of a scene.
//!
//! The deck is a data file with the exact initial state (every number in shortest
//! round-trip form, so LAMMPS reads the same doubles), an input script (`units lj`,
//! `dimension 2` and `fix enforce2d` in 2D, `fix nve`, the scene's dt, sorting off, dumps at
//! `%20.15g`), and the potential file. It runs unchanged with `lmp -in in.isomorph` or
//! `mpirun -np K lmp -in in.isomorph`.
//!
//! What LAMMPS runs, by the scene's MD model (an MD scene's own, or the MD twin of a SPAM
//! scene, [`crate::registry::lammps_potential`]):
//!
//! | model | LAMMPS | potential file |
//! |---|---|---|
//! | `lucy` (MD or SPAM) | `pair_style table linear 100000`, one table per pair of atom types | `lucy.table` (`phi = m_i m_j w`, RSQ) |
//! | `eam` with an `embedding`, SPAM `barotropic` | `pair_style eam/alloy`, one element per distinct mass | `isomorph.eam.alloy`, written here |
//! | `eam` with a `setfl` file, SPAM `eos: setfl` | `pair_style eam/alloy`, the file's one element for every type | the file (with the core potential added to `r phi`, if any) |
//!
//! With `F_i = m_i e(rho)` and density `m_j w(r)`, an element per mass is exact in
//! `eam/alloy`: its embedding `F_a(rho_bar) = m_a e(rho_bar + m_a w(0))` (LAMMPS's host density
//! leaves out the self term) and its density function `f_a(r) = m_a w(r)` both belong to the
//! element, and LAMMPS adds to atom `i`'s density the density function of each neighbour's
//! element. The core add-on is the pair part `r phi_core(r)` of every pair of elements.
//!
//! Refused, with the reason: 1D scenes (LAMMPS has no 1D), the density-gradient add-on (no
//! `eam/alloy` form: its energy depends on the vector sum of kernel gradients), SPAM scenes
//! with dissipation (viscosity, conduction: no Hamiltonian, so no MD twin), more distinct
//! masses than the potential files can reasonably hold. An integrator other than velocity
//! Verlet is a note (LAMMPS's `fix nve` is velocity Verlet).
//!
//! Every export states the interpolation error of its potential file: the largest error of
//! LAMMPS's interpolation (linear in r^2 for tables, [`LammpsSpline`] for setfl) against the
//! analytic model, relative to the largest magnitude of the same quantity, over the
//! distances and host densities that occur (those of the initial state, widened).

use isomorph_core::addons::CorePotential;
use isomorph_core::eos::AnyEos;
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::IntegratorKind;
use isomorph_core::io::write_file_atomically;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::setfl::{LammpsSpline, Setfl};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result, Vector};
use isomorph_md::eam::{EamEngine, Embedding, EmbeddingForm, EosEmbedding, KernelDensity, NoPair};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Points of the `pair_style table` file, spaced evenly in r^2 (`RSQ`), from
/// [`TABLE_INNER`] to the cutoff.
///
/// LAMMPS interpolates tables linearly in r^2 (of `e` and of `f/r`). `w'(r)/r` is smooth in
/// r^2 except near r = 0, where it goes as sqrt(r^2): away from there the error is about
/// `(delta r^2)^2/8 |d^2 (f/r)/d(r^2)^2|`, 2e-9 of the largest force at 100 000 points; near 0
/// it falls only as 1/N, and Lucy particles do pass through each other (in a 2D fluid at
/// T = 0.05 pairs come within 0.005 in a hundred steps). 100 000 points keep the force error
/// below 1e-6 of the largest force down to r = 0.019 (h = 3), at 7 MB per table; 40 000 gave
/// 1e-8 and 0.05, and visible kicks in the first hundred steps of a LAMMPS comparison. The
/// export reports both numbers for the table it writes.
pub const TABLE_POINTS: usize = 100_000;

/// Inner end of the table. Lucy particles can pass through each other (the potential is
/// finite at r = 0), and LAMMPS aborts on a pair closer than the table's start, so it starts
/// far below any spacing.
pub const TABLE_INNER: f64 = 1e-6;

/// The name of the setfl file an embedded-atom export writes.
pub const SETFL_FILE: &str = "isomorph.eam.alloy";

/// The setfl grids are refined (doubling the intervals) until every interpolation error is
/// below this, or [`SETFL_MAX_POINTS`] is reached.
pub const SETFL_TARGET_ERROR: f64 = 1e-9;

/// Fewest points of a setfl table written here.
pub const SETFL_MIN_POINTS: usize = 2001;

/// Most points of a setfl table written here.
pub const SETFL_MAX_POINTS: usize = 128_001;

/// Most atom types with `pair_style table` (each pair of types is a table of
/// [`TABLE_POINTS`] lines).
pub const MAX_TABLE_TYPES: usize = 4;

/// Most atom types (elements) with `eam/alloy`.
pub const MAX_EAM_TYPES: usize = 32;

/// What `export-lammps` wrote.
#[derive(Clone, Debug, Serialize)]
pub struct ExportReport {
    /// Files written.
    pub files: Vec<String>,
    /// Particles.
    pub n_particles: usize,
    /// Atom types (one per distinct mass).
    pub atom_types: usize,
    /// The mass of each atom type, in type order.
    pub type_masses: Vec<f64>,
    /// Pair style used.
    pub pair_style: String,
    /// Largest relative error of LAMMPS's interpolation of the potential file against the
    /// analytic model (energy and force terms, each relative to its largest magnitude over
    /// `interpolation_range`).
    pub interpolation_error_bound: f64,
    /// The parts of the bound, by term.
    pub interpolation_errors: BTreeMap<String, f64>,
    /// Where the bound holds: `r` (pair distances) and, for embedded-atom models, `rho_bar`
    /// (LAMMPS's host density, without the self term).
    pub interpolation_range: BTreeMap<String, [f64; 2]>,
    /// The same quantities in the initial state.
    pub initial_range: BTreeMap<String, [f64; 2]>,
    /// The Lucy table's limit at close approach (pair tables only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub close_approach: Option<CloseApproach>,
    /// Grid of the setfl file (embedded-atom models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub setfl_grid: Option<SetflGridReport>,
    /// `E - E_LAMMPS` that the isomorphism predicts for the scene's own engine: for a SPAM
    /// Lucy scene `sum_i m_i^2 w(0)/2` (the self-interaction the pair form leaves out), else 0.
    pub energy_offset: f64,
    /// Notes (e.g. the integrator LAMMPS uses instead of the scene's).
    pub notes: Vec<String>,
}

/// The grid of an exported setfl file.
#[derive(Clone, Debug, Serialize)]
pub struct SetflGridReport {
    /// Points of the embedding tables.
    pub nrho: usize,
    /// Their spacing in host density.
    pub drho: f64,
    /// Points of the radial tables.
    pub nr: usize,
    /// Their spacing.
    pub dr: f64,
    /// The cutoff.
    pub cutoff: f64,
    /// Element names, one per atom type.
    pub elements: Vec<String>,
}

/// Writes the deck for `scene` into `out_dir`.
pub fn export_lammps(scene: &Scene, out_dir: &Path) -> Result<ExportReport> {
    scene.require_single_stage("export-lammps")?;
    crate::with_dimension!(scene.dimension, export_d(scene, out_dir))
}

use crate::registry::{LammpsPotential as Potential, distinct_masses, refuse};

/// A full neighbour list over the initial state (whatever list the scene asks for, so that
/// every particle sees all its pairs), and the smallest pair distance within `cutoff`
/// (infinite without pairs).
fn full_list<const D: usize>(
    scene: &Scene,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    cutoff: f64,
) -> Result<(Neighbourhood<D>, f64)> {
    let mut hood =
        Neighbourhood::new(bx.clone(), cutoff, scene.neighbour.skin, ListKind::Full, scene.neighbour.capacity)?;
    hood.prepare(state)?;
    let mut r_min = f64::INFINITY;
    for_pairs(&hood, &state.positions, cutoff, |_, _, _, r| r_min = r_min.min(r));
    Ok((hood, r_min))
}

/// Calls `f(i, j, x_i - x_j, r)` for every pair of the list closer than `cutoff`.
fn for_pairs<const D: usize>(
    hood: &Neighbourhood<D>,
    positions: &[Vector<D>],
    cutoff: f64,
    mut f: impl FnMut(usize, usize, Vector<D>, f64),
) {
    let list = &hood.list;
    let shifts = list.shift_table();
    for i in 0..positions.len() {
        let (js, ss) = list.entries(i);
        for (&j, &s) in js.iter().zip(ss) {
            let d = (positions[i] - positions[j as usize]) + shifts[s as usize];
            let r2 = d.norm_squared();
            if r2 < cutoff * cutoff {
                f(i, j as usize, d, r2.sqrt());
            }
        }
    }
}

/// Energy and forces of a model on a configuration, and the largest sum of the magnitudes
/// of a particle's pair forces (the scale below which its net force is cancellation).
struct Fields<const D: usize> {
    energy: f64,
    forces: Vec<Vector<D>>,
    gross: f64,
}

/// The largest difference of two force fields relative to the largest force of the first,
/// and the relative difference of their energies. `None` for the forces when they vanish
/// by symmetry (a perfect lattice: the largest force below 1e-9 of the gross pair force),
/// where a relative error means nothing.
fn field_errors<const D: usize>(exact: &Fields<D>, approx: &Fields<D>) -> (Option<f64>, f64) {
    let scale = exact.forces.iter().fold(0.0f64, |a, f| a.max(f.norm()));
    let diff = exact.forces.iter().zip(&approx.forces).fold(0.0f64, |a, (f, g)| a.max((f - g).norm()));
    let force = (scale > 1e-9 * exact.gross).then(|| relative(diff, scale));
    (force, relative((exact.energy - approx.energy).abs(), exact.energy.abs()))
}

/// Records the initial-state errors in `errors` (or a note when the forces vanish).
fn record_initial_errors(
    errors: &mut BTreeMap<String, f64>,
    notes: &mut Vec<String>,
    (force, energy): (Option<f64>, f64),
) {
    match force {
        Some(f) => {
            errors.insert("initial_state_force".to_string(), f);
        }
        None => notes.push(
            "the initial forces vanish by symmetry (a perfect lattice), so their interpolation error is not measured; add lattice.jitter for a force comparison".into(),
        ),
    }
    errors.insert("initial_state_energy".to_string(), energy);
}

/// Lucy forces and energy of the initial state, from the analytic potential and from
/// LAMMPS's table (each pair of types scales the unit table by `m_i m_j`).
fn lucy_fields<const D: usize>(
    hood: &Neighbourhood<D>,
    state: &ParticleState<D>,
    kernel: &Lucy,
    table: Option<&LinearTable>,
) -> Fields<D> {
    let mut forces = vec![Vector::<D>::zeros(); state.len()];
    let mut gross = vec![0.0f64; state.len()];
    let mut energy = 0.0;
    for_pairs(hood, &state.positions, kernel.h(), |i, j, d, r| {
        let mm = state.masses[i] * state.masses[j];
        let (e, f_over_r) = match table {
            Some(t) => t.eval(r),
            None => (kernel.value(r), -kernel.derivative_over_r_r2(r * r)),
        };
        energy += 0.5 * mm * e;
        forces[i] += d * (mm * f_over_r);
        gross[i] += (mm * f_over_r * r).abs();
    });
    Fields { energy, forces, gross: gross.iter().fold(0.0f64, |a, &b| a.max(b)) }
}

/// An embedded-atom model as LAMMPS evaluates it: per element `a`, the density function
/// `f_a(r)` and embedding `F_a(rho_bar)` (values and derivatives), and the pair term
/// `(phi, phi')`.
struct EamEval<'a> {
    density: Box<dyn Fn(usize, f64) -> (f64, f64) + 'a>,
    embedding: Box<dyn Fn(usize, f64) -> (f64, f64) + 'a>,
    pair: Box<dyn Fn(f64) -> (f64, f64) + 'a>,
}

/// Energy and forces of `model` on the initial state (`element[i]`: particle i's element).
fn eam_fields<const D: usize>(
    model: &EamEval<'_>,
    hood: &Neighbourhood<D>,
    state: &ParticleState<D>,
    element: &[usize],
    cutoff: f64,
) -> Fields<D> {
    let n = state.len();
    let mut rho = vec![0.0; n];
    for_pairs(hood, &state.positions, cutoff, |i, j, _, r| rho[i] += (model.density)(element[j], r).0);
    let mut energy = 0.0;
    let mut fp = vec![0.0; n];
    for i in 0..n {
        let (f, d) = (model.embedding)(element[i], rho[i]);
        energy += f;
        fp[i] = d;
    }
    let mut forces = vec![Vector::<D>::zeros(); n];
    let mut gross = vec![0.0f64; n];
    for_pairs(hood, &state.positions, cutoff, |i, j, d, r| {
        let rho_jp = (model.density)(element[j], r).1;
        let rho_ip = (model.density)(element[i], r).1;
        let (phi, phip) = (model.pair)(r);
        energy += 0.5 * phi;
        let psip = fp[i] * rho_jp + fp[j] * rho_ip + phip;
        forces[i] += d * (-psip / r);
        gross[i] += psip.abs();
    });
    Fields { energy, forces, gross: gross.iter().fold(0.0f64, |a, &b| a.max(b)) }
}

fn host_density_range<const D: usize>(
    scene: &Scene,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    kernel: &Lucy,
    eos: &AnyEos,
) -> Result<[f64; 2]> {
    let hood = Neighbourhood::new(
        bx.clone(),
        kernel.h(),
        scene.neighbour.skin,
        scene.neighbour.list,
        scene.neighbour.capacity,
    )?;
    let mut engine = EamEngine::new(
        EosEmbedding::new(eos.clone(), EmbeddingForm::PressureOverRho2),
        KernelDensity::new(kernel.clone()),
        NoPair,
        hood,
    )?;
    let mut probe = state.clone();
    engine.compute_density(&mut probe)?;
    let w0 = kernel.value(0.0);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (rho, m) in probe.density.iter().zip(&probe.masses) {
        let bar = rho - m * w0;
        lo = lo.min(bar);
        hi = hi.max(bar);
    }
    Ok([lo.max(0.0), hi.max(0.0)])
}

fn export_d<const D: usize>(scene: &Scene, out_dir: &Path) -> Result<ExportReport> {
    if D == 1 {
        return Err(CoreError::invalid(
            "dimension",
            "2 or 3 for LAMMPS (it has no 1D: `dimension` takes 2 or 3), got 1",
        ));
    }
    let potential = crate::registry::lammps_potential(&scene.model, &scene.base_dir)?;
    let (state, bx) = scene.initial_state::<D>()?;
    let types = distinct_masses(&state.masses);
    let energy_offset = match scene.engine {
        EngineKind::Spam => crate::registry::energy_offset(&scene.model, &state.masses, D)?,
        EngineKind::Md => 0.0,
    };
    let mut notes = Vec::new();
    if scene.integrator != IntegratorKind::VelocityVerlet {
        notes.push(format!(
            "the scene integrates with {}; LAMMPS's fix nve is velocity Verlet, so trajectories agree only to the integrators' truncation error",
            scene.integrator.name()
        ));
    }
    if bx.boundaries().iter().any(|b| !matches!(b, Boundary::Periodic | Boundary::Reflecting)) {
        notes
            .push("open axes (and the open end of a one-wall axis) become shrink-wrapped (s) LAMMPS boundaries".into());
    }

    let mut close_approach = None;
    let (files, pair, pair_style) = match &potential {
        Potential::Lucy { h } => {
            if types.len() > MAX_TABLE_TYPES {
                return Err(refuse(format!(
                    "at most {MAX_TABLE_TYPES} distinct masses for the Lucy pair table (each pair of atom types needs its own table of {TABLE_POINTS} lines, phi = m_i m_j w), got {}",
                    types.len()
                )));
            }
            let kernel = Lucy::new(D, *h)?;
            let (hood, r_min) = full_list(scene, &state, &bx, *h)?;
            let table = table_file(&kernel, &types);
            let linear = LinearTable::lucy(&kernel);
            let (mut errors, range, close) = table_interpolation_errors(&kernel, &linear, r_min);
            notes.push(format!(
                "Lucy particles pass through each other; the r^2 table resolves forces to 1e-6 of the largest one only for r >= {:.3} (f/r goes as sqrt(r^2) near 0); closer pairs see up to {:.1e}",
                close.resolved_from, close.relative_force_error_below
            ));
            close_approach = Some(close);
            let measured = field_errors(
                &lucy_fields(&hood, &state, &kernel, None),
                &lucy_fields(&hood, &state, &kernel, Some(&linear)),
            );
            record_initial_errors(&mut errors, &mut notes, measured);
            let comment = format!(
                "# Lucy pair potential phi = m_i m_j w(r) from lucy.table (RSQ, N = {TABLE_POINTS} as in the file, so LAMMPS\n\
                 # uses the points as written); interpolation error of energy and force <= {:.2e} of their largest values.",
                max_error(&errors)
            );
            let pair = PairSection {
                lines: lucy_pair_lines(&types, *h),
                errors,
                interpolation_range: BTreeMap::from([("r".to_string(), range)]),
                initial_range: BTreeMap::from([("r".to_string(), [r_min, *h])]),
                grid: None,
                comment,
            };
            (vec![("lucy.table".to_string(), table)], pair, format!("table linear {TABLE_POINTS}"))
        }
        Potential::Embedding { h, spec, core } => {
            if types.len() > MAX_EAM_TYPES {
                return Err(refuse(format!(
                    "at most {MAX_EAM_TYPES} distinct masses (one eam/alloy element per mass), got {}",
                    types.len()
                )));
            }
            let kernel = isomorph_core::model::model_kernel(D, *h)?;
            let core = core.as_ref().map(CorePotential::from_spec).transpose()?;
            let eos = spec.eos().build(&scene.base_dir)?;
            let cutoff = kernel.h().max(core.map_or(0.0, |c| c.sigma()));
            let (hood, r_min) = full_list(scene, &state, &bx, cutoff)?;
            let rho_bar = host_density_range(scene, &state, &bx, &kernel, &eos)?;
            let embedding: Box<dyn Embedding> = Box::new(EosEmbedding::new(eos.clone(), spec.form()));
            let mut tables =
                EamTables::from_embedding(embedding.as_ref(), &types, &kernel, core.as_ref(), r_min, rho_bar)?;
            let element: Vec<usize> =
                state.masses.iter().map(|m| types.iter().position(|t| t == m).unwrap_or(0)).collect();
            let w0 = kernel.value(0.0);
            let h = kernel.h();
            let analytic = EamEval {
                density: Box::new(|a, r| {
                    if r < h { (types[a] * kernel.value(r), types[a] * kernel.derivative(r)) } else { (0.0, 0.0) }
                }),
                embedding: Box::new(|a, bar| {
                    let m = types[a];
                    (embedding.energy(m, bar + m * w0), embedding.derivative(m, bar + m * w0))
                }),
                pair: Box::new(|r| core.map_or((0.0, 0.0), |c| (c.energy_r2(r * r), -c.force_over_r_r2(r * r) * r))),
            };
            let exact = eam_fields(&analytic, &hood, &state, &element, cutoff);
            let approx = eam_fields(&tables.lammps_eval()?, &hood, &state, &element, cutoff);
            record_initial_errors(&mut tables.errors, &mut notes, field_errors(&exact, &approx));
            let text = tables.to_text(&format!(
                "scene {}, {}",
                scene.name.as_deref().unwrap_or("unnamed"),
                embedding.describe()
            ))?;
            let pair = tables.pair_section(&types, r_min, rho_bar, cutoff);
            (vec![(SETFL_FILE.to_string(), text)], pair, "eam/alloy".to_string())
        }
        Potential::SetflFile { path, core } => {
            let setfl = Setfl::read(path)?;
            let core = core.as_ref().map(CorePotential::from_spec).transpose()?;
            let cutoff = setfl.cutoff.max(core.map_or(0.0, |c| c.sigma()));
            let (hood, r_min) = full_list(scene, &state, &bx, cutoff)?;
            let mut tables = EamTables::from_setfl(&setfl, path, core.as_ref(), types.len(), r_min)?;
            if let Some(c) = core {
                // The file's own tables interpolate alike in both codes; the folded-in core does not.
                let element = vec![0; state.len()];
                let file = EamTables::from_setfl(&setfl, path, None, 1, r_min)?.lammps_eval()?;
                let with_core = EamEval {
                    density: file.density,
                    embedding: file.embedding,
                    pair: Box::new(move |r| {
                        let (phi, phip) = (file.pair)(r);
                        (phi + c.energy_r2(r * r), phip - c.force_over_r_r2(r * r) * r)
                    }),
                };
                let exact = eam_fields(&with_core, &hood, &state, &element, cutoff);
                let approx = eam_fields(&tables.lammps_eval()?, &hood, &state, &element, cutoff);
                record_initial_errors(&mut tables.errors, &mut notes, field_errors(&exact, &approx));
            }
            let text = tables.to_text(&format!("copied from {}", path.display()))?;
            let pair = tables.pair_section(&types, r_min, [f64::NAN, f64::NAN], setfl.cutoff);
            if types.len() > 1 || types[0] != setfl.mass {
                notes.push(format!(
                    "the setfl file's element has mass {}; the input script sets each atom type's mass from the scene after pair_coeff",
                    setfl.mass
                ));
            }
            (vec![(SETFL_FILE.to_string(), text)], pair, "eam/alloy".to_string())
        }
    };

    std::fs::create_dir_all(out_dir).map_err(|e| CoreError::io(out_dir.display().to_string(), e))?;
    let data = data_file(scene, &state, &bx, &types);
    let input = input_script(scene, &bx, &pair);
    let mut all = vec![("atoms.data".to_string(), data)];
    all.extend(files);
    all.push(("in.isomorph".to_string(), input));
    let mut written = Vec::new();
    for (name, text) in all {
        let path = out_dir.join(&name);
        write_file_atomically(&path, &text)?;
        written.push(path.display().to_string());
    }
    Ok(ExportReport {
        files: written,
        n_particles: state.len(),
        atom_types: types.len(),
        type_masses: types.clone(),
        pair_style,
        interpolation_error_bound: max_error(&pair.errors),
        interpolation_errors: pair.errors,
        interpolation_range: pair.interpolation_range,
        initial_range: pair.initial_range,
        setfl_grid: pair.grid,
        close_approach,
        energy_offset,
        notes,
    })
}

fn max_error(errors: &BTreeMap<String, f64>) -> f64 {
    errors.values().fold(0.0f64, |a, &b| a.max(b))
}

/// The input script's pair section and what the export reports about it.
struct PairSection {
    lines: String,
    errors: BTreeMap<String, f64>,
    interpolation_range: BTreeMap<String, [f64; 2]>,
    initial_range: BTreeMap<String, [f64; 2]>,
    grid: Option<SetflGridReport>,
    comment: String,
}

fn data_file<const D: usize>(scene: &Scene, state: &ParticleState<D>, bx: &SimulationBox<D>, types: &[f64]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "LAMMPS data file written by isomorph export-lammps (scene {})\n",
        scene.name.as_deref().unwrap_or("unnamed")
    );
    let _ = writeln!(out, "{} atoms\n{} atom types\n", state.len(), types.len());
    let names = ["x", "y", "z"];
    for a in 0..3 {
        let (lo, hi) = if a < D { (bx.lower()[a], bx.upper()[a]) } else { (-0.5, 0.5) };
        let _ = writeln!(out, "{lo:?} {hi:?} {0}lo {0}hi", names[a]);
    }
    let _ = writeln!(out, "\nMasses\n");
    for (t, m) in types.iter().enumerate() {
        let _ = writeln!(out, "{} {m:?}", t + 1);
    }
    let _ = writeln!(out, "\nAtoms # atomic\n");
    for i in 0..state.len() {
        let mut x = state.positions[i];
        bx.wrap(&mut x);
        let t = types.iter().position(|&m| m == state.masses[i]).unwrap_or(0) + 1;
        let _ = write!(out, "{} {t}", i + 1);
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { x[a] } else { 0.0 });
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(out, "\nVelocities\n");
    for i in 0..state.len() {
        let v = state.velocities[i];
        let _ = write!(out, "{}", i + 1);
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { v[a] } else { 0.0 });
        }
        let _ = writeln!(out);
    }
    out
}

// ---------------------------------------------------------------------------------------
// pair_style table (Lucy)
// ---------------------------------------------------------------------------------------

/// The table's r for point `k` (RSQ spacing, as LAMMPS recomputes it on reading).
fn table_r(k: usize, h: f64) -> f64 {
    let lo2 = TABLE_INNER * TABLE_INNER;
    let hi2 = h * h;
    (lo2 + (hi2 - lo2) * k as f64 / (TABLE_POINTS - 1) as f64).sqrt()
}

fn table_file(kernel: &Lucy, types: &[f64]) -> String {
    let h = kernel.h();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Lucy pair potential phi(r) = m_i m_j w(r), w = C_D (1+3x)(1-x)^3, x = r/h, h = {h}\n\
         # written by isomorph export-lammps. Style `table linear {TABLE_POINTS}`, RSQ spacing, the same N in file and\n\
         # command: LAMMPS then uses these points as written (no re-spline) and interpolates e and f/r\n\
         # linearly in r^2. Why this length: the error falls as 1/N^2 where f/r is smooth in r^2 (about\n\
         # 2e-9 of the largest force at this N), but f/r = 12 C_D/h^2 (1 - r/h)^2 goes as sqrt(r^2) near\n\
         # r = 0, where a table in r^2 is poor; Lucy particles pass through each other, and this N keeps\n\
         # the force error below 1e-6 of the largest force down to r of about 0.006 h (isomorph\n\
         # export-lammps --json states both). The table starts at r = {TABLE_INNER} because LAMMPS aborts\n\
         # on a pair inside the table's start."
    );
    for (a, &ma) in types.iter().enumerate() {
        for (b, &mb) in types.iter().enumerate().skip(a) {
            let mm = ma * mb;
            let _ = writeln!(out, "\nLUCY_{}_{}\nN {TABLE_POINTS} RSQ {TABLE_INNER:?} {h:?}\n", a + 1, b + 1);
            for k in 0..TABLE_POINTS {
                let r = table_r(k, h);
                let e = mm * kernel.value(r);
                let f = -mm * kernel.derivative(r);
                let _ = writeln!(out, "{} {r:?} {e:?} {f:?}", k + 1);
            }
        }
    }
    out
}

fn lucy_pair_lines(types: &[f64], h: f64) -> String {
    let mut out = format!("pair_style table linear {TABLE_POINTS}\n");
    for a in 0..types.len() {
        for b in a..types.len() {
            let _ = writeln!(out, "pair_coeff {} {} lucy.table LUCY_{}_{} {h:?}", a + 1, b + 1, a + 1, b + 1);
        }
    }
    out
}

/// Sample points inside each interval (fractions of it).
const SAMPLES: [f64; 7] = [0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875];

/// LAMMPS's linear table (`PairTable::compute_table`, style LINEAR, file points used as
/// written): the energy and the force at distance `r`.
struct LinearTable {
    innersq: f64,
    invdelta: f64,
    rsq: Vec<f64>,
    e: Vec<f64>,
    f: Vec<f64>,
}

impl LinearTable {
    fn lucy(kernel: &Lucy) -> Self {
        let h = kernel.h();
        let innersq = TABLE_INNER * TABLE_INNER;
        let delta = (h * h - innersq) / (TABLE_POINTS - 1) as f64;
        let mut rsq = Vec::with_capacity(TABLE_POINTS);
        let mut e = Vec::with_capacity(TABLE_POINTS);
        let mut f = Vec::with_capacity(TABLE_POINTS);
        for k in 0..TABLE_POINTS {
            let a = innersq + k as f64 * delta;
            let r_file = table_r(k, h);
            rsq.push(a);
            e.push(kernel.value(r_file));
            f.push(-kernel.derivative(r_file) / a.sqrt());
        }
        Self { innersq, invdelta: 1.0 / delta, rsq, e, f }
    }

    /// (energy, force / r) at `r`, as `PairTable::compute` interpolates them.
    fn eval(&self, r: f64) -> (f64, f64) {
        let rsq = r * r;
        let itable = (((rsq - self.innersq) * self.invdelta) as usize).min(self.rsq.len() - 2);
        let fraction = (rsq - self.rsq[itable]) * self.invdelta;
        let e = self.e[itable] + fraction * (self.e[itable + 1] - self.e[itable]);
        let f_over_r = self.f[itable] + fraction * (self.f[itable + 1] - self.f[itable]);
        (e, f_over_r)
    }
}

/// What a table in r^2 cannot resolve: pairs closer than `resolved_from` (Lucy particles
/// pass through each other), where the force error exceeds 1e-6 of the largest force.
#[derive(Clone, Debug, Serialize)]
pub struct CloseApproach {
    /// From this distance on, the table's force error is at most 1e-6 of the largest force.
    pub resolved_from: f64,
    /// The largest force error below it (over r >= the table's start), relative to the
    /// largest force.
    pub relative_force_error_below: f64,
}

/// The interpolation errors of the Lucy table, energy and force each relative to its largest
/// magnitude, for r in [r_min/2, h] (`r_min` the initial state's smallest pair distance);
/// that range; and what happens closer.
fn table_interpolation_errors(
    kernel: &Lucy,
    table: &LinearTable,
    r_min: f64,
) -> (BTreeMap<String, f64>, [f64; 2], CloseApproach) {
    let h = kernel.h();
    let lo = if r_min.is_finite() { (0.5 * r_min).max(TABLE_INNER) } else { TABLE_INNER };
    // Per interval: largest energy and force errors; then scales over the whole table.
    let mut intervals = Vec::with_capacity(TABLE_POINTS - 1);
    let (mut se, mut sf) = (0.0f64, 0.0f64);
    for k in 0..TABLE_POINTS - 1 {
        let (a0, a1) = (table.rsq[k], table.rsq[k + 1]);
        let (mut de, mut df) = (0.0f64, 0.0f64);
        for p in SAMPLES {
            let r = (a0 + p * (a1 - a0)).sqrt();
            if r >= h {
                continue;
            }
            let (e, f_over_r) = table.eval(r);
            let (e0, f0) = (kernel.value(r), -kernel.derivative(r));
            de = de.max((e - e0).abs());
            df = df.max((f_over_r * r - f0).abs());
            se = se.max(e0.abs());
            sf = sf.max(f0.abs());
        }
        intervals.push((a0.sqrt(), a1.sqrt(), de, df));
    }
    let (se, sf) = (se.max(f64::MIN_POSITIVE), sf.max(f64::MIN_POSITIVE));
    let (mut de, mut df) = (0.0f64, 0.0f64);
    let mut resolved_from = TABLE_INNER;
    let mut below = 0.0f64;
    for &(r0, r1, e, f) in &intervals {
        if r1 >= lo {
            de = de.max(e);
            df = df.max(f);
        }
        if f > 1e-6 * sf {
            resolved_from = r1;
        }
        if r0 < lo {
            below = below.max(f);
        }
    }
    let errors = BTreeMap::from([("pair_energy".to_string(), de / se), ("pair_force".to_string(), df / sf)]);
    let close = CloseApproach { resolved_from, relative_force_error_below: below / sf };
    (errors, [lo, h], close)
}

// ---------------------------------------------------------------------------------------
// pair_style eam/alloy
// ---------------------------------------------------------------------------------------

/// The tables of an `eam/alloy` file with one element per atom type.
#[derive(Clone, Debug)]
struct EamTables {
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
    errors: BTreeMap<String, f64>,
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

fn relative(err: f64, scale: f64) -> f64 {
    if scale > 0.0 { err / scale } else { err }
}

fn radial_grid(cutoff: f64, nr: usize) -> f64 {
    cutoff / (nr as f64 - 1.0)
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
    fn from_embedding(
        embedding: &dyn Embedding,
        types: &[f64],
        kernel: &Lucy,
        core: Option<&CorePotential>,
        r_min: f64,
        rho_bar: [f64; 2],
    ) -> Result<Self> {
        let w0 = kernel.value(0.0);
        let cutoff = kernel.h().max(core.map_or(0.0, |c| c.sigma()));
        let r_lo = if r_min.is_finite() { 0.5 * r_min } else { 0.0 };
        // The host densities the run may visit: the initial range widened by half on both
        // sides; the table goes to twice the largest initial one (LAMMPS extrapolates F
        // linearly beyond its last point, which would be a silent error).
        let scale = rho_bar[1].max(types.iter().fold(0.0f64, |a, &m| a.max(m * w0)));
        let rho_range = [0.5 * rho_bar[0], 1.5 * rho_bar[1].max(scale)];
        let rho_max = 2.0 * scale;
        let (lo_dom, hi_dom) = embedding.domain();

        // F_a(rho_bar) = F(m_a, rho_bar + m_a w0), continued linearly outside the EOS's domain.
        let f_embed = |m: f64, bar: f64| -> f64 {
            let rho = bar + m * w0;
            let edge = if rho < lo_dom || rho <= 0.0 {
                Some(lo_dom.max(f64::MIN_POSITIVE))
            } else if rho > hi_dom {
                Some(hi_dom)
            } else {
                None
            };
            match edge {
                None => embedding.energy(m, rho),
                Some(e) => embedding.energy(m, e) + embedding.derivative(m, e) * (rho - e),
            }
        };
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
        let embed_table = |m: f64, n: usize| -> Vec<f64> {
            let drho = rho_max / (n as f64 - 1.0);
            (0..n).map(|k| f_embed(m, k as f64 * drho)).collect()
        };
        let embed_errors = |n: usize| -> Result<[f64; 2]> {
            let drho = rho_max / (n as f64 - 1.0);
            let mut worst = [0.0f64; 2];
            for &m in types {
                let spline = LammpsSpline::new(&embed_table(m, n), drho)?;
                let e = spline_errors(&spline, rho_range[0], rho_range[1], &exact_embed(m));
                worst[0] = worst[0].max(relative(e[0], e[2]));
                worst[1] = worst[1].max(relative(e[1], e[3]));
            }
            Ok(worst)
        };
        let nrho = refine(|n| embed_errors(n).map(|e| e[0].max(e[1])))?;
        let e_embed = embed_errors(nrho)?;

        let density_table = |m: f64, n: usize| -> Vec<f64> {
            let dr = radial_grid(cutoff, n);
            (0..n).map(|k| m * kernel.value(k as f64 * dr)).collect()
        };
        let pair_value = |r: f64| -> f64 { core.map_or(0.0, |c| r * c.energy_r2(r * r)) };
        let pair_table = |n: usize| -> Vec<f64> {
            let dr = radial_grid(cutoff, n);
            (0..n).map(|k| pair_value(k as f64 * dr)).collect()
        };
        let radial_errors = |n: usize| -> Result<[f64; 4]> {
            let dr = radial_grid(cutoff, n);
            let spline = LammpsSpline::new(&density_table(1.0, n), dr)?;
            let h = kernel.h();
            let d = spline_errors(&spline, r_lo, h, &|r| (r < h).then(|| (kernel.value(r), kernel.derivative(r))));
            let mut out = [relative(d[0], d[2]), relative(d[1], d[3]), 0.0, 0.0];
            if let Some(c) = core {
                // LAMMPS: phi = z2/r, phi' = z2'/r - phi/r; errors of phi and phi' over r >= r_lo.
                let spline = LammpsSpline::new(&pair_table(n), dr)?;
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
            embedding: types.iter().map(|&m| embed_table(m, nrho)).collect(),
            density: types.iter().map(|&m| density_table(m, nr)).collect(),
            r_phi: pair_table(nr),
            drho: rho_max / (nrho as f64 - 1.0),
            dr: radial_grid(cutoff, nr),
            cutoff,
            errors,
            range: BTreeMap::from([("r".to_string(), [r_lo, cutoff]), ("rho_bar".to_string(), rho_range)]),
            shared: false,
        })
    }

    /// A copied setfl file, with the core potential added to its pair part; its one
    /// element serves every atom type. Our engine interpolates the file exactly as LAMMPS
    /// does, so the file contributes no interpolation difference; a folded-in core does.
    fn from_setfl(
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

    /// The model as LAMMPS interpolates these tables (`PairEAM::compute`): densities and
    /// `F` from [`LammpsSpline`]s, `F` continued linearly beyond the last host density,
    /// `phi = z2/r`, `phi' = z2'/r - phi/r` from the spline `z2` of `r phi`.
    fn lammps_eval(&self) -> Result<EamEval<'static>> {
        let embedding: Vec<LammpsSpline> =
            self.embedding.iter().map(|t| LammpsSpline::new(t, self.drho)).collect::<Result<_>>()?;
        let density: Vec<LammpsSpline> =
            self.density.iter().map(|t| LammpsSpline::new(t, self.dr)).collect::<Result<_>>()?;
        let pair = LammpsSpline::new(&self.r_phi, self.dr)?;
        let zero = self.r_phi.iter().all(|&v| v == 0.0);
        let shared = self.shared;
        let cutoff = self.cutoff;
        Ok(EamEval {
            density: Box::new(move |a, r| {
                if r < cutoff { density[if shared { 0 } else { a }].value_and_derivative(r) } else { (0.0, 0.0) }
            }),
            embedding: Box::new(move |a, bar| {
                let s = &embedding[if shared { 0 } else { a }];
                let (f, fp) = s.value_and_derivative(bar);
                let extra = if bar > s.x_max() { fp * (bar - s.x_max()) } else { 0.0 };
                (f + extra, fp)
            }),
            pair: Box::new(move |r| {
                if zero || r >= cutoff {
                    return (0.0, 0.0);
                }
                let (z2, z2p) = pair.value_and_derivative(r);
                let phi = z2 / r;
                (phi, z2p / r - phi / r)
            }),
        })
    }

    /// The element names of the file (one, for a shared element).
    fn file_elements(&self) -> Vec<String> {
        if self.shared { vec![self.elements[0].clone()] } else { self.elements.clone() }
    }

    /// The file's text. One element is written by [`Setfl::to_text`]; several follow the
    /// same layout (eam/alloy: per element its header line, F and f; then r*phi for every
    /// pair i >= j).
    fn to_text(&self, comment: &str) -> Result<String> {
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
        let elements = self.file_elements();
        if elements.len() == 1 {
            let setfl = Setfl {
                comments,
                element: elements[0].clone(),
                atomic_number: 0,
                mass: self.masses[0],
                lattice_constant: 0.0,
                lattice_type: "none".into(),
                drho: self.drho,
                dr: self.dr,
                cutoff: self.cutoff,
                embedding: self.embedding[0].clone(),
                density: self.density[0].clone(),
                r_phi: self.r_phi.clone(),
            };
            return setfl.to_text();
        }
        let mut out = String::new();
        for c in &comments {
            out.push_str(c);
            out.push('\n');
        }
        let _ = writeln!(out, "{} {}", elements.len(), elements.join(" "));
        let _ = writeln!(
            out,
            "{} {:e} {} {:e} {:e}",
            self.embedding[0].len(),
            self.drho,
            self.density[0].len(),
            self.dr,
            self.cutoff
        );
        let push_table = |out: &mut String, table: &[f64]| {
            for row in table.chunks(5) {
                let line: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
                out.push_str(&line.join(" "));
                out.push('\n');
            }
        };
        for a in 0..elements.len() {
            let _ = writeln!(out, "0 {:e} {:e} none", self.masses[a], 0.0);
            push_table(&mut out, &self.embedding[a]);
            push_table(&mut out, &self.density[a]);
        }
        for a in 0..elements.len() {
            for _b in 0..=a {
                push_table(&mut out, &self.r_phi);
            }
        }
        Ok(out)
    }

    fn pair_section(&self, types: &[f64], r_min: f64, rho_bar: [f64; 2], cutoff: f64) -> PairSection {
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

fn input_script<const D: usize>(scene: &Scene, bx: &SimulationBox<D>, pair: &PairSection) -> String {
    let mut out = String::new();
    let boundary: Vec<&str> = (0..3).map(|a| if a < D { bx.boundaries()[a].lammps_letter() } else { "p" }).collect();
    let _ = writeln!(
        out,
        "# LAMMPS input written by isomorph export-lammps for scene {}\n\
         # Runs unchanged with `lmp -in in.isomorph` or `mpirun -np K lmp -in in.isomorph`.\n",
        scene.name.as_deref().unwrap_or("unnamed")
    );
    let _ = writeln!(out, "units lj\ndimension {D}\nboundary {}\natom_style atomic", boundary.join(" "));
    let _ =
        writeln!(out, "# Keep atoms in input order, so dumps compare line by line.\natom_modify map array sort 0 0.0");
    let _ = writeln!(out, "read_data atoms.data\n");
    let _ = writeln!(out, "{}", pair.comment);
    out.push_str(&pair.lines);
    let _ = writeln!(out, "\nneighbor {:?} bin\nneigh_modify every 1 delay 0 check yes\n", scene.neighbour.skin);
    let _ = writeln!(out, "timestep {:?}\nfix integrate all nve", scene.dt);
    if D == 2 {
        let _ = writeln!(out, "fix plane all enforce2d");
    }
    for a in 0..D {
        let kind = bx.boundaries()[a];
        let axis = ["x", "y", "z"][a];
        let faces: Vec<String> = [(kind.has_lower_wall(), "lo"), (kind.has_upper_wall(), "hi")]
            .iter()
            .filter(|(wall, _)| *wall)
            .map(|(_, end)| format!("{axis}{end} EDGE"))
            .collect();
        if !faces.is_empty() {
            let _ = writeln!(out, "fix wall_{axis} all wall/reflect {}", faces.join(" "));
        }
    }
    let every = scene.output.thermo_every;
    let frames = if scene.output.every > 0 { scene.output.every } else { scene.steps.max(1) };
    let _ = writeln!(
        out,
        "\n# LAMMPS's temp uses D N - D degrees of freedom (isomorph's D N); press is (2 KE + virial)/(D V) in both,\n\
         # V the box's volume (shrink-wrapped along open axes here, the scene's box in isomorph).\n\
         compute pe_atom all pe/atom\nthermo_style custom step temp pe ke etotal press vol\nthermo_modify norm no format float %20.15g\nthermo {every}\n\
         dump frames all custom {frames} dump.lammpstrj id type x y z vx vy vz fx fy fz c_pe_atom\n\
         dump_modify frames format float %20.15g sort id\n\nrun {}",
        scene.steps
    );
    out
}
