//! The setfl-driven EAM engine against LAMMPS `pair_style eam/alloy` itself on the same file
//! and configuration (2D and 3D, with a pair part): energies and forces agree to round-off,
//! which shows that the interpolation replicates LAMMPS's (measured 3e-16 in energy, 1e-15
//! in forces, relative). Needs the validation environment: runs when
//! `ISOMORPH_VALIDATION_PYTHON` names a Python with the `lammps` module (as
//! `tests/run-all.sh` sets it), and says it skipped otherwise.

use isomorph_core::Vector;
use isomorph_core::addons::CorePotential;
use isomorph_core::eos::CubicFluid;
use isomorph_core::geometry::SimulationBox;
use isomorph_core::integrator::{Dynamics, Rates};
use isomorph_core::kernel::Lucy;
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::rng::Rng;
use isomorph_core::state::ParticleState;
use isomorph_md::eam::EmbeddingForm;
use isomorph_md::eam::{setfl_engine, setfl_from_embedding};
use isomorph_md::{EosEmbedding, SetflGrid};
use std::path::{Path, PathBuf};

const SCRIPT: &str = r#"
import json, sys
import lammps
d = json.load(open(sys.argv[1]))
D, L = d["dim"], d["L"]
lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
zlo, zhi = (0.0, L) if D == 3 else (-0.5, 0.5)
lmp.commands_list(["units lj", f"dimension {D}", "atom_style atomic", "atom_modify map array sort 0 0.0",
                   "boundary p p p", f"region box block 0 {L} 0 {L} {zlo} {zhi}", "create_box 1 box"])
for p in d["positions"]:
    z = p[2] if D == 3 else 0.0
    lmp.command(f"create_atoms 1 single {p[0]:.17g} {p[1]:.17g} {z:.17g} units box")
lmp.commands_list(["pair_style eam/alloy", f"pair_coeff * * {d['file']} X", "neighbor 0.3 bin",
                   "thermo_modify norm no", "run 0"])
n = lmp.get_natoms()
f = lmp.extract_atom("f")
forces = [[f[i][k] for k in range(D)] for i in range(n)]
json.dump({"pe": lmp.get_thermo("pe"), "forces": forces}, open(sys.argv[2], "w"))
lmp.close()
"#;

fn python() -> Option<PathBuf> {
    std::env::var_os("ISOMORPH_VALIDATION_PYTHON").map(PathBuf::from).filter(|p| p.exists())
}

fn compare<const D: usize>(py: &Path, dir: &Path, cells: usize, n_points: usize) -> (f64, f64) {
    let kernel = Lucy::new(D, 3.0).expect("kernel");
    let core = CorePotential::new(0.05, 0.9).expect("core");
    let grid = SetflGrid { nrho: n_points, rho_max: 3.0, nr: n_points };
    let setfl = setfl_from_embedding(
        &EosEmbedding::new(CubicFluid { rho0: 0.55 }, EmbeddingForm::PressureOverRho2),
        0.7,
        &kernel,
        Some(&core),
        &grid,
        "lammps check",
    )
    .expect("tables");
    let file = dir.join(format!("check{D}.eam.alloy"));
    setfl.write(&file).expect("write");

    let l = cells as f64;
    let bx = SimulationBox::<D>::periodic(Vector::<D>::from_element(l)).expect("box");
    let mut rng = Rng::new(3);
    let n = cells.pow(D as u32);
    let positions: Vec<Vector<D>> = (0..n)
        .map(|mut k| {
            Vector::<D>::from_fn(|_, _| {
                let c = (k % cells) as f64;
                k /= cells;
                (c + 0.5 + 0.3 * (2.0 * rng.uniform() - 1.0)).rem_euclid(l)
            })
        })
        .collect();
    let mut state = ParticleState::new(positions.clone(), vec![0.7; n]).expect("state");
    let hood = Neighbourhood::new(bx, setfl.cutoff, 0.3, ListKind::Full, None).expect("hood");
    let mut md = setfl_engine(&setfl, "check", hood).expect("engine");
    let mut rates = Rates::<D>::new(n, false);
    md.compute_rates(&mut state, &mut rates).expect("rates");
    let pe = md.observe(&mut state).expect("observe").potential_energy;

    let input = dir.join(format!("config{D}.json"));
    let output = dir.join(format!("lammps{D}.json"));
    let config = serde_json::json!({
        "dim": D, "L": l, "file": file.display().to_string(),
        "positions": positions.iter().map(|x| (0..D).map(|k| x[k]).collect::<Vec<f64>>()).collect::<Vec<_>>(),
    });
    std::fs::write(&input, config.to_string()).expect("write config");
    let script = dir.join("check.py");
    std::fs::write(&script, SCRIPT).expect("write script");
    let lib = py.parent().and_then(|b| b.parent()).map(|v| v.join("lib")).unwrap_or_default();
    let ld = match std::env::var("LD_LIBRARY_PATH") {
        Ok(old) if !old.is_empty() => format!("{}:{old}", lib.display()),
        _ => lib.display().to_string(),
    };
    let status = std::process::Command::new(py)
        .arg(&script)
        .arg(&input)
        .arg(&output)
        .env("LD_LIBRARY_PATH", ld)
        .status()
        .expect("run python");
    assert!(status.success(), "the LAMMPS check script failed");
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&output).expect("read output")).expect("json");
    let lammps_pe = result["pe"].as_f64().expect("pe");
    let forces = result["forces"].as_array().expect("forces");
    let scale = rates.accelerations.iter().map(|a| a.norm() * 0.7).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (a, f) in rates.accelerations.iter().zip(forces) {
        for k in 0..D {
            let theirs = f[k].as_f64().expect("force");
            worst = worst.max((a[k] * 0.7 - theirs).abs() / scale);
        }
    }
    ((pe - lammps_pe).abs() / lammps_pe.abs(), worst)
}

#[test]
fn setfl_engine_matches_lammps_eam_alloy() {
    let Some(py) = python() else {
        eprintln!("skipped: ISOMORPH_VALIDATION_PYTHON is not set (tests/run-all.sh sets it)");
        return;
    };
    let dir = std::env::temp_dir().join(format!("isomorph-eam-lammps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (d, (e, f)) in [(2, compare::<2>(&py, &dir, 12, 2000)), (3, compare::<3>(&py, &dir, 7, 2000))] {
        eprintln!("{d}D setfl engine vs LAMMPS eam/alloy: energy {e:.1e}, forces {f:.1e} (relative)");
        assert!(e < 1e-13 && f < 1e-13, "{d}D: energy {e:e}, forces {f:e}");
    }
}
