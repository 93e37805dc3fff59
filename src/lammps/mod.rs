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

mod deck;
mod eam_tables;
mod lucy_table;
mod reference;

pub use lucy_table::{CloseApproach, LammpsTablePair, LucyTable};

use lucy_table::table_interpolation_errors;

use crate::registry::{LammpsPotential as Potential, distinct_masses, refuse};
use deck::{data_file, input_script};
use eam_tables::EamTables;
use isomorph_core::addons::{AddOns, CorePotential};
use isomorph_core::eos::AnyEos;
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::IntegratorKind;
use isomorph_core::io::write_file_atomically;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::setfl::Setfl;
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use isomorph_md::eam::{EamEngine, Embedding, EmbeddingForm, EosEmbedding, KernelDensity, NoPair, setfl_engine};
use isomorph_md::{DensityFunction, LucyPair, MdEngine, PairPotential};
use reference::{engine_fields, field_errors, full_neighbourhood, gross_pair_force, record_initial_errors};
use serde::Serialize;
use std::collections::BTreeMap;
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

/// A full neighbour list over the initial state (whatever list the scene asks for, so that
/// every particle sees all its pairs), and the smallest pair distance within `cutoff`
/// (infinite without pairs).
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

/// The gross pair-force scale of an embedded-atom engine's last evaluation of `s`:
/// `max_i sum_j |F_i' f_j'(r) + F_j' f_i'(r) + phi'(r) + core'(r)|`, with the engine's own
/// embedding, density function, pair term and core add-on.
fn eam_gross<const D: usize, F: Embedding, R: DensityFunction, P: PairPotential>(
    engine: &EamEngine<D, F, R, P>,
    s: &ParticleState<D>,
) -> f64 {
    let fp: Vec<f64> =
        s.density.iter().zip(&s.masses).map(|(&rho, &m)| engine.embedding().derivative(m, rho)).collect();
    let (density, pair, m) = (engine.density_function(), engine.pair(), &s.masses);
    let core = engine.addons().core().copied();
    gross_pair_force(engine.neighbourhood(), s, |i, j, r2| {
        density.force_over_r_r2(fp[i], fp[j], m[i], m[j], r2)
            + pair.force_over_r_r2(m[i], m[j], r2)
            + core.map_or(0.0, |c| c.force_over_r_r2(r2))
    })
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
            let (hood, r_min) = full_neighbourhood(scene, &state, &bx, *h)?;
            let lucy = LucyTable::new(&kernel);
            let table = lucy.file_text(&types);
            let (mut errors, range, close) = table_interpolation_errors(&kernel, &lucy.as_lammps_reads_it(), r_min);
            notes.push(format!(
                "Lucy particles pass through each other; the r^2 table resolves forces to 1e-6 of the largest one only for r >= {:.3} (f/r goes as sqrt(r^2) near 0); closer pairs see up to {:.1e}",
                close.resolved_from, close.relative_force_error_below
            ));
            close_approach = Some(close);
            // The MD engine with the analytic potential, and with LAMMPS's reading of the table.
            let masses = &state.masses;
            let gross = |md: &MdEngine<D, LucyPair>, s: &ParticleState<D>| {
                let p = md.potential();
                gross_pair_force(md.neighbourhood(), s, |i, j, r2| p.force_over_r_r2(masses[i], masses[j], r2))
            };
            let exact = engine_fields(&mut MdEngine::new(LucyPair::new(kernel.clone()), hood.clone())?, &state, gross)?;
            let approx = engine_fields(&mut MdEngine::new(LammpsTablePair::new(&lucy), hood)?, &state, |_, _| 0.0)?;
            record_initial_errors(&mut errors, &mut notes, field_errors(&exact, &approx));
            let comment = format!(
                "# Lucy pair potential phi = m_i m_j w(r) from lucy.table (RSQ, N = {TABLE_POINTS} as in the file, so LAMMPS\n\
                 # uses the points as written); interpolation error of energy and force <= {:.2e} of their largest values.",
                max_error(&errors)
            );
            let pair = PairSection {
                lines: lucy.pair_lines(&types),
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
            let (hood, r_min) = full_neighbourhood(scene, &state, &bx, cutoff)?;
            let rho_bar = host_density_range(scene, &state, &bx, &kernel, &eos)?;
            let embedding = EosEmbedding::new(eos.clone(), spec.form());
            let mut tables = EamTables::from_embedding(&embedding, &types, &kernel, core.as_ref(), r_min, rho_bar)?;
            // The embedded-atom engine with the model, and with the tables as LAMMPS reads them.
            let exact_engine =
                EamEngine::new(embedding.clone(), KernelDensity::new(kernel.clone()), NoPair, hood.clone())?
                    .with_addons(AddOns::new(core, None))?;
            let exact = engine_fields(&mut { exact_engine }, &state, eam_gross)?;
            let approx = engine_fields(&mut tables.engine(hood)?, &state, |_, _| 0.0)?;
            record_initial_errors(&mut tables.errors, &mut notes, field_errors(&exact, &approx));
            let text = tables.to_text(&format!(
                "scene {}, {}",
                scene.name.as_deref().unwrap_or("unnamed"),
                Embedding::describe(&embedding)
            ))?;
            let pair = tables.pair_section(&types, r_min, rho_bar, cutoff);
            (vec![(SETFL_FILE.to_string(), text)], pair, "eam/alloy".to_string())
        }
        Potential::SetflFile { path, core } => {
            let setfl = Setfl::read(path)?;
            let core = core.as_ref().map(CorePotential::from_spec).transpose()?;
            let cutoff = setfl.cutoff.max(core.map_or(0.0, |c| c.sigma()));
            let (hood, r_min) = full_neighbourhood(scene, &state, &bx, cutoff)?;
            let mut tables = EamTables::from_setfl(&setfl, path, core.as_ref(), types.len(), r_min)?;
            if let Some(c) = core {
                // The file's own tables interpolate alike in both codes; the folded-in core does
                // not: the file's engine with the core add-on against the folded tables.
                let file_engine = setfl_engine(&setfl, &path.display().to_string(), hood.clone())?
                    .with_addons(AddOns::new(Some(c), None))?;
                let exact = engine_fields(&mut { file_engine }, &state, eam_gross)?;
                let approx = engine_fields(&mut tables.engine(hood)?, &state, |_, _| 0.0)?;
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

/// The largest of the errors.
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

/// Sample points inside each table interval (fractions of it).
const SAMPLES: [f64; 7] = [0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875];
