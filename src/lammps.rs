//! `isomorph export-lammps`: a complete, runnable LAMMPS deck for the MD side of a scene.
//!
//! The deck is a data file with the exact initial state (every number in shortest
//! round-trip form, so LAMMPS reads the same doubles), an input script (`units lj`,
//! `dimension 2` and `fix enforce2d` in 2D, `fix nve`, the scene's dt, sorting off, dumps at
//! `%20.15g`), and the potential file. It runs unchanged with `lmp -in in.isomorph` or
//! `mpirun -np K lmp -in in.isomorph`.

use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::IntegratorKind;
use isomorph_core::io::write_file_atomically;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use isomorph_md::model::MdModel;
use isomorph_spam::model::SpamModel;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Points of the `pair_style table` file, spaced evenly in r^2 (`RSQ`), from
/// [`TABLE_INNER`] to the cutoff.
///
/// LAMMPS interpolates tables linearly in r^2. `w'(r)/r` is smooth in r^2 except near
/// r = 0 (where it goes as sqrt(r^2)), so the linear error is about
/// `(delta r^2)^2/8 |d^2/d(r^2)^2 (F/r)|`: 40 000 points keep it below 1e-8 relative where
/// particles actually are (r > 0.5); the exported report states the bound measured on the
/// table itself.
pub const TABLE_POINTS: usize = 40_000;

/// Inner end of the table. Lucy particles can pass through each other (the potential is
/// finite at r = 0), and LAMMPS aborts on a pair closer than the table's start, so it starts
/// far below any spacing.
pub const TABLE_INNER: f64 = 1e-6;

/// What `export-lammps` wrote.
#[derive(Clone, Debug, Serialize)]
pub struct ExportReport {
    /// Files written.
    pub files: Vec<String>,
    /// Particles.
    pub n_particles: usize,
    /// Atom types (one per distinct mass).
    pub atom_types: usize,
    /// Pair style used.
    pub pair_style: String,
    /// Largest relative error of the table's linear interpolation against the analytic
    /// force and energy, for r in [0.5, cutoff - 0.05] (where the force is not near zero).
    pub interpolation_error_bound: f64,
    /// Notes (e.g. the integrator LAMMPS uses instead of the scene's).
    pub notes: Vec<String>,
}

/// Writes the deck for `scene` into `out_dir`.
pub fn export_lammps(scene: &Scene, out_dir: &Path) -> Result<ExportReport> {
    crate::with_dimension!(scene.dimension, export_d(scene, out_dir))
}

/// The pair model LAMMPS can run for a scene, or a refusal that says why.
fn lammps_model(scene: &Scene) -> Result<f64> {
    match scene.engine {
        EngineKind::Md => match MdModel::from_value(&scene.model)? {
            MdModel::Lucy { h } => Ok(h),
        },
        EngineKind::Spam => match SpamModel::from_value(&scene.model)? {
            // SPAM with P = rho^2/2 is MD with phi = m_i m_j w: export that twin.
            SpamModel::Lucy { h } => Ok(h),
        },
    }
}

fn distinct_masses(masses: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &m in masses {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}

fn export_d<const D: usize>(scene: &Scene, out_dir: &Path) -> Result<ExportReport> {
    if D == 1 {
        return Err(CoreError::invalid("dimension", "2 or 3 for LAMMPS (it has no 1D), got 1"));
    }
    let h = lammps_model(scene)?;
    let (state, bx) = scene.initial_state::<D>()?;
    let kernel = Lucy::new(D, h)?;
    let types = distinct_masses(&state.masses);
    std::fs::create_dir_all(out_dir).map_err(|e| CoreError::io(out_dir.display().to_string(), e))?;
    let mut notes = Vec::new();
    if scene.integrator != IntegratorKind::VelocityVerlet {
        notes.push(format!(
            "the scene integrates with {}; LAMMPS's fix nve is velocity Verlet, so trajectories agree only to the integrators' truncation error",
            scene.integrator.name()
        ));
    }
    if bx.boundaries().contains(&Boundary::Open) {
        notes.push("open axes become shrink-wrapped (s) LAMMPS boundaries".into());
    }

    let data = data_file(scene, &state, &bx, &types);
    let table = table_file(&kernel, &types);
    let input = input_script(scene, &bx, &types, h);
    let files = [("atoms.data", data), ("lucy.table", table), ("in.isomorph", input)];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out_dir.join(name);
        write_file_atomically(&path, &text)?;
        written.push(path.display().to_string());
    }
    Ok(ExportReport {
        files: written,
        n_particles: state.len(),
        atom_types: types.len(),
        pair_style: format!("table linear {TABLE_POINTS}"),
        interpolation_error_bound: table_interpolation_error(&kernel),
        notes,
    })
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

/// The table's r for point `k` (RSQ spacing, as LAMMPS builds it).
fn table_r(k: usize, h: f64) -> f64 {
    let lo2 = TABLE_INNER * TABLE_INNER;
    let hi2 = h * h;
    (lo2 + (hi2 - lo2) * k as f64 / (TABLE_POINTS - 1) as f64).sqrt()
}

fn table_file(kernel: &Lucy, types: &[f64]) -> String {
    let h = kernel.support();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Lucy pair potential phi(r) = m_i m_j w(r), w = C_D (1+3x)(1-x)^3, x = r/h, h = {h}\n\
         # written by isomorph export-lammps. RSQ spacing with N equal to pair_style's N, so\n\
         # LAMMPS uses these points directly; it starts at r = {TABLE_INNER} because Lucy particles\n\
         # may come arbitrarily close and LAMMPS aborts on a pair inside the table's start."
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

/// The largest relative error of linear interpolation in r^2 between table points, for
/// energy and force, sampled between the points where r is in [0.5, h - 0.05].
fn table_interpolation_error(kernel: &Lucy) -> f64 {
    let h = kernel.support();
    let mut worst: f64 = 0.0;
    for k in 0..TABLE_POINTS - 1 {
        let (r0, r1) = (table_r(k, h), table_r(k + 1, h));
        if r0 < 0.5 || r1 > h - 0.05 {
            continue;
        }
        let rm2 = 0.5 * (r0 * r0 + r1 * r1);
        let rm = rm2.sqrt();
        let e_lin = 0.5 * (kernel.value(r0) + kernel.value(r1));
        // LAMMPS stores f/r per point and interpolates that in r^2.
        let g_lin = 0.5 * (kernel.derivative(r0) / r0 + kernel.derivative(r1) / r1);
        let e = kernel.value(rm);
        let g = kernel.derivative(rm) / rm;
        worst = worst.max(((e_lin - e) / e).abs()).max(((g_lin - g) / g).abs());
    }
    worst
}

fn input_script<const D: usize>(scene: &Scene, bx: &SimulationBox<D>, types: &[f64], h: f64) -> String {
    let mut out = String::new();
    let boundary: Vec<&str> =
        (0..3).map(|a| if a < D { bx.boundaries()[a].lammps_letter() } else { "p" }).collect();
    let _ = writeln!(
        out,
        "# LAMMPS input written by isomorph export-lammps for scene {}\n\
         # Runs unchanged with `lmp -in in.isomorph` or `mpirun -np K lmp -in in.isomorph`.\n",
        scene.name.as_deref().unwrap_or("unnamed")
    );
    let _ = writeln!(out, "units lj\ndimension {D}\nboundary {}\natom_style atomic", boundary.join(" "));
    let _ = writeln!(out, "# Keep atoms in input order, so dumps compare line by line.\natom_modify map array sort 0 0.0");
    let _ = writeln!(out, "read_data atoms.data\n");
    let _ = writeln!(out, "pair_style table linear {TABLE_POINTS}");
    for a in 0..types.len() {
        for b in a..types.len() {
            let _ = writeln!(out, "pair_coeff {} {} lucy.table LUCY_{}_{} {h:?}", a + 1, b + 1, a + 1, b + 1);
        }
    }
    let _ = writeln!(
        out,
        "\nneighbor {:?} bin\nneigh_modify every 1 delay 0 check yes\n",
        scene.neighbour.skin
    );
    let _ = writeln!(out, "timestep {:?}\nfix integrate all nve", scene.dt);
    if D == 2 {
        let _ = writeln!(out, "fix plane all enforce2d");
    }
    for a in 0..D {
        if bx.boundaries()[a] == Boundary::Reflecting {
            let axis = ["x", "y", "z"][a];
            let _ = writeln!(out, "fix wall_{axis} all wall/reflect {axis}lo EDGE {axis}hi EDGE");
        }
    }
    let every = scene.output.thermo_every;
    let frames = if scene.output.every > 0 { scene.output.every } else { scene.steps.max(1) };
    let _ = writeln!(
        out,
        "\ncompute pe_atom all pe/atom\nthermo_style custom step temp pe ke etotal press\nthermo_modify norm no format float %20.15g\nthermo {every}\n\
         dump frames all custom {frames} dump.lammpstrj id type x y z vx vy vz fx fy fz c_pe_atom\n\
         dump_modify frames format float %20.15g sort id\n\nrun {}",
        scene.steps
    );
    out
}
