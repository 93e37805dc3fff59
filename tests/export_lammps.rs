//! `isomorph export-lammps`: the deck's files exist, the data file holds the initial state's
//! exact doubles, the pair table and the setfl file hold the analytic model's values, the
//! interpolation bound is stated and small, unequal masses become atom types (and elements),
//! and scenes LAMMPS cannot represent are refused with the reason.

mod common;

use isomorph::core::eos::CubicFluid;
use isomorph::core::kernel::{Lucy, WeightFunction};
use isomorph::core::scene::Scene;
use isomorph::core::setfl::{LammpsSpline, Setfl};
use isomorph::lammps::{SETFL_FILE, TABLE_INNER, TABLE_POINTS, export_lammps};
use isomorph::md::eam::{Embedding, EmbeddingForm, EosEmbedding, SetflGrid, setfl_from_embedding};
use isomorph::scenes;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("export_lammps", name)
}

fn scene(name: &str, overrides: &[&str]) -> Scene {
    let base = scenes::builtin(name).expect("built-in scene");
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    base.with_overrides(&overrides).expect("overrides")
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).expect(name)
}

/// The numbers of a data-file section (`Atoms # atomic`, `Velocities`, `Masses`), by line.
fn section(data: &str, title: &str) -> Vec<Vec<f64>> {
    let mut lines = data.lines().skip_while(|l| l.trim() != title).skip(1);
    let mut out = Vec::new();
    let mut started = false;
    for line in lines.by_ref() {
        if line.trim().is_empty() {
            if started {
                break;
            }
            continue;
        }
        started = true;
        out.push(line.split_whitespace().map(|t| t.parse::<f64>().expect("a number")).collect());
    }
    out
}

/// A 2D extended-XYZ initial state with two masses (1 and 0.7, alternating), a jittered
/// square lattice at number density 1.
fn two_mass_state(dir: &Path, side: usize) -> PathBuf {
    let n = side * side;
    let mut text = format!(
        "{n}\nLattice=\"{side}.0 0.0 0.0 0.0 {side}.0 0.0 0.0 0.0 1.0\" Properties=species:S:1:pos:R:3:masses:R:1:vel:R:3 pbc=\"T T F\"\n"
    );
    for k in 0..n {
        let (i, j) = ((k % side) as f64, (k / side) as f64);
        let x = i + 0.5 + 0.1 * (1.7 * k as f64).sin();
        let y = j + 0.5 + 0.1 * (2.3 * k as f64).cos();
        let m = if k % 2 == 0 { 1.0 } else { 0.7 };
        text.push_str(&format!("X {x:?} {y:?} 0.0 {m:?} 0.0 0.0 0.0\n"));
    }
    let path = dir.join("two_masses.xyz");
    std::fs::write(&path, text).expect("write xyz");
    path
}

fn two_mass_scene(dir: &Path, model: &str) -> Scene {
    two_mass_state(dir, 16);
    let text = format!(
        r#"{{"name": "two-masses", "dimension": 2, "initial_state": "two_masses.xyz", "temperature": 0.05, "velocities": "thermal", "seed": 7,
            "engine": "md", "model": {model}, "dt": 0.05, "steps": 10}}"#
    );
    let path = dir.join("scene.json");
    std::fs::write(&path, text).expect("write scene");
    Scene::read(&path).expect("scene")
}

#[test]
fn lucy_deck_has_exact_state_and_analytic_table() {
    let dir = fresh_dir("lucy");
    let scene = scene("lucy", &["n=300", "lattice.jitter=0.05", "steps=50"]);
    let report = export_lammps(&scene, &dir).expect("export");
    for f in ["atoms.data", "lucy.table", "in.isomorph"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    assert_eq!(report.pair_style, format!("table linear {TABLE_POINTS}"));
    assert_eq!(report.energy_offset, 0.0, "MD Lucy: LAMMPS's pair energy is ours");
    assert!(report.interpolation_error_bound > 0.0 && report.interpolation_error_bound <= 1e-8, "{report:?}");
    let close = report.close_approach.as_ref().expect("the Lucy table states its close-approach limit");
    assert!(close.resolved_from < 0.05, "{close:?}");

    // Data file: the initial state's doubles, exactly.
    let (state, bx) = scene.initial_state::<2>().expect("state");
    let data = read(&dir, "atoms.data");
    assert!(data.contains(&format!("{} atoms", state.len())) && data.contains("1 atom types"));
    assert!(data.contains(&format!("0.0 {:?} xlo xhi", bx.upper()[0])));
    let atoms = section(&data, "Atoms # atomic");
    let vels = section(&data, "Velocities");
    assert_eq!(atoms.len(), state.len());
    for (i, row) in atoms.iter().enumerate() {
        let mut x = state.positions[i];
        bx.wrap(&mut x);
        assert_eq!(row[0] as usize, i + 1);
        assert_eq!(row[1], 1.0);
        assert_eq!((row[2], row[3], row[4]), (x[0], x[1], 0.0), "atom {i}");
        assert_eq!((vels[i][1], vels[i][2]), (state.velocities[i][0], state.velocities[i][1]), "velocity {i}");
    }
    assert_eq!(section(&data, "Masses"), vec![vec![1.0, 1.0]]);

    // Table: N points in r^2 from TABLE_INNER to h, e = w(r), f = -w'(r) at each point.
    let kernel = Lucy::new(2, 3.0).expect("kernel");
    let table = read(&dir, "lucy.table");
    assert!(table.contains(&format!("LUCY_1_1\nN {TABLE_POINTS} RSQ {TABLE_INNER:?} 3.0")));
    let rows: Vec<Vec<f64>> = table
        .lines()
        .filter(|l| l.split_whitespace().count() == 4 && !l.starts_with('#') && !l.starts_with('N'))
        .map(|l| l.split_whitespace().map(|t| t.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), TABLE_POINTS);
    assert_eq!(rows[0][1], TABLE_INNER);
    assert_eq!(rows[TABLE_POINTS - 1][1], 3.0);
    for row in rows.iter().step_by(997) {
        let r = row[1];
        let expected_r2 = TABLE_INNER * TABLE_INNER
            + (9.0 - TABLE_INNER * TABLE_INNER) * (row[0] - 1.0) / (TABLE_POINTS as f64 - 1.0);
        assert!((r * r - expected_r2).abs() <= 1e-15 * 9.0, "r^2 spacing at {row:?}");
        assert_eq!(row[2], kernel.value(r));
        assert_eq!(row[3], -kernel.derivative(r));
    }

    // Input script: the settings the issue lists.
    let input = read(&dir, "in.isomorph");
    for needle in [
        "units lj",
        "dimension 2",
        "boundary p p p",
        "atom_modify map array sort 0 0.0",
        "read_data atoms.data",
        &format!("pair_style table linear {TABLE_POINTS}"),
        "pair_coeff 1 1 lucy.table LUCY_1_1 3.0",
        "timestep 0.05",
        "fix integrate all nve",
        "fix plane all enforce2d",
        "format float %20.15g",
        "run 50",
    ] {
        assert!(input.contains(needle), "in.isomorph lacks {needle:?}:\n{input}");
    }
}

#[test]
fn eam_setfl_matches_the_analytic_model() {
    let dir = fresh_dir("eam");
    let scene = scene("eam", &["n=300"]);
    let report = export_lammps(&scene, &dir).expect("export");
    assert_eq!(report.pair_style, "eam/alloy");
    assert!(report.interpolation_error_bound <= 1e-6, "{report:?}");
    let grid = report.setfl_grid.as_ref().expect("grid");
    let setfl = Setfl::read(dir.join(SETFL_FILE)).expect("the setfl file parses");
    assert_eq!((setfl.nrho(), setfl.nr()), (grid.nrho, grid.nr));
    assert_eq!(setfl.cutoff, 3.0);
    assert_eq!(setfl.mass, 1.0);
    assert_eq!((setfl.nr() as f64 - 1.0) * setfl.dr, 3.0, "the radial grid ends at the cutoff");

    // The same numbers as the model crate's own writer for that grid.
    let kernel = Lucy::new(2, 3.0).expect("kernel");
    let embedding = EosEmbedding::new(CubicFluid { rho0: 1.0 }, EmbeddingForm::ClosedForm);
    let reference = setfl_from_embedding(
        &embedding,
        1.0,
        &kernel,
        None,
        &SetflGrid { nrho: setfl.nrho(), rho_max: setfl.rho_max(), nr: setfl.nr() },
        "reference",
    )
    .expect("reference tables");
    assert_eq!(setfl.embedding, reference.embedding);
    assert_eq!(setfl.density, reference.density);
    assert!(setfl.r_phi.iter().all(|&v| v == 0.0));

    // LAMMPS's interpolation of the tables against the analytic functions, within the bound.
    let w0 = kernel.value(0.0);
    let f = LammpsSpline::new(&setfl.embedding, setfl.drho).expect("spline");
    let rho = &report.interpolation_range["rho_bar"];
    for k in 0..200 {
        let bar = rho[0] + (rho[1] - rho[0]) * (k as f64 + 0.37) / 200.0;
        let (v, d) = f.value_and_derivative(bar);
        assert!((v - embedding.energy(1.0, bar + w0)).abs() <= 1e-12, "F at {bar}");
        assert!((d - embedding.derivative(1.0, bar + w0)).abs() <= 1e-10, "F' at {bar}");
    }
    let dens = LammpsSpline::new(&setfl.density, setfl.dr).expect("spline");
    let scale = kernel.value(0.0);
    let dscale = (0..1000).map(|k| kernel.derivative(3.0 * k as f64 / 1000.0).abs()).fold(0.0f64, f64::max);
    for k in 0..500 {
        let r = 0.5 + 2.49 * (k as f64 + 0.41) / 500.0;
        let (v, d) = dens.value_and_derivative(r);
        assert!((v - kernel.value(r)).abs() <= report.interpolation_error_bound * scale, "f at {r}");
        assert!((d - kernel.derivative(r)).abs() <= report.interpolation_error_bound * dscale, "f' at {r}");
    }

    let input = read(&dir, "in.isomorph");
    for needle in
        ["pair_style eam/alloy", &format!("pair_coeff * * {SETFL_FILE} X"), "mass 1 1.0", "fix plane all enforce2d"]
    {
        assert!(input.contains(needle), "in.isomorph lacks {needle:?}:\n{input}");
    }
}

#[test]
fn spam_barotropic_scene_exports_its_eam_twin() {
    let md = fresh_dir("twin-md");
    let spam = fresh_dir("twin-spam");
    export_lammps(&scene("eam", &["n=300"]), &md).expect("md export");
    let twin = scene(
        "eam",
        &["n=300", "engine=spam", r#"model={"kind":"barotropic","h":3.0,"eos":{"kind":"cubic","rho0":1.0}}"#],
    );
    let report = export_lammps(&twin, &spam).expect("spam export");
    assert_eq!(report.pair_style, "eam/alloy");
    assert_eq!(report.energy_offset, 0.0, "an embedded-atom twin has the SPAM energy term by term");
    let (a, b) = (Setfl::read(md.join(SETFL_FILE)).expect("md"), Setfl::read(spam.join(SETFL_FILE)).expect("spam"));
    assert_eq!((a.embedding, a.density, a.r_phi), (b.embedding, b.density, b.r_phi), "one Hamiltonian, one file");
    assert_eq!(read(&md, "atoms.data"), read(&spam, "atoms.data"));
}

#[test]
fn spam_lucy_scene_states_its_energy_offset() {
    let dir = fresh_dir("spam-lucy");
    let report = export_lammps(&scene("lucy", &["n=300", "engine=spam"]), &dir).expect("export");
    let w0 = Lucy::new(2, 3.0).expect("kernel").value(0.0);
    let expected = 0.5 * w0 * report.n_particles as f64;
    assert!((report.energy_offset - expected).abs() <= 1e-12 * expected, "{} vs {expected}", report.energy_offset);
    assert!(read(&dir, "in.isomorph").contains("pair_style table linear"));
}

#[test]
fn unequal_masses_become_types_and_elements() {
    let dir = fresh_dir("two-masses-eam");
    let scene = two_mass_scene(
        &dir,
        r#"{"kind": "eam", "h": 3.0, "embedding": {"kind": "eos", "eos": {"kind": "cubic", "rho0": 1.0}}, "core": {"eps": 0.05, "sigma": 1.0}}"#,
    );
    let out = dir.join("deck");
    let report = export_lammps(&scene, &out).expect("export");
    assert_eq!(report.atom_types, 2);
    assert_eq!(report.type_masses, vec![1.0, 0.7]);
    assert!(report.interpolation_error_bound <= 1e-6, "{report:?}");
    assert!(report.interpolation_errors.contains_key("pair_force phi'"), "{report:?}");
    let input = read(&out, "in.isomorph");
    assert!(input.contains(&format!("pair_coeff * * {SETFL_FILE} X1 X2")), "{input}");
    assert!(input.contains("mass 1 1.0") && input.contains("mass 2 0.7"), "{input}");
    let data = read(&out, "atoms.data");
    assert_eq!(section(&data, "Masses"), vec![vec![1.0, 1.0], vec![2.0, 0.7]]);
    for (i, row) in section(&data, "Atoms # atomic").iter().enumerate() {
        assert_eq!(row[1], if i % 2 == 0 { 1.0 } else { 2.0 }, "type of atom {}", i + 1);
    }

    // The file: "2 X1 X2", then per element its line, F and f; then r*phi for 11, 21, 22.
    let text = read(&out, SETFL_FILE);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[3], "2 X1 X2");
    let header: Vec<&str> = lines[4].split_whitespace().collect();
    let (nrho, drho, nr, dr): (usize, f64, usize, f64) = (
        header[0].parse().expect("Nrho"),
        header[1].parse().expect("drho"),
        header[2].parse().expect("Nr"),
        header[3].parse().expect("dr"),
    );
    let mut tokens = Tokens { words: lines[5..].iter().flat_map(|l| l.split_whitespace()).collect(), at: 0 };
    let kernel = Lucy::new(2, 3.0).expect("kernel");
    let w0 = kernel.value(0.0);
    let eos = CubicFluid { rho0: 1.0 };
    let core = isomorph::core::addons::CorePotential::new(0.05, 1.0).expect("core");
    for m in [1.0, 0.7] {
        let head = tokens.take(3); // Z, mass, lattice constant; then the lattice type, a word
        assert_eq!(head[1], m, "element mass");
        tokens.skip();
        let f = tokens.take(nrho);
        let dens = tokens.take(nr);
        for k in (0..nrho).step_by(137) {
            let rho = k as f64 * drho + m * w0;
            assert_eq!(
                f[k],
                m * isomorph::core::eos::EquationOfState::specific_energy(&eos, rho),
                "F of mass {m} at {k}"
            );
        }
        for k in (0..nr).step_by(113) {
            assert_eq!(dens[k], m * kernel.value(k as f64 * dr), "f of mass {m} at {k}");
        }
    }
    for _pair in 0..3 {
        let z = tokens.take(nr);
        for k in (0..nr).step_by(101) {
            let r = k as f64 * dr;
            assert_eq!(z[k], r * core.energy_r2(r * r), "r phi at {k}");
        }
    }
    assert_eq!(tokens.at, tokens.words.len(), "no values after the last table");

    // The Lucy table: one per pair of types, phi = m_i m_j w.
    let lucy_dir = dir.join("lucy");
    let lucy = two_mass_scene(&dir, r#"{"kind": "lucy", "h": 3.0}"#);
    export_lammps(&lucy, &lucy_dir).expect("lucy export");
    let input = read(&lucy_dir, "in.isomorph");
    for needle in [
        "pair_coeff 1 1 lucy.table LUCY_1_1",
        "pair_coeff 1 2 lucy.table LUCY_1_2",
        "pair_coeff 2 2 lucy.table LUCY_2_2",
    ] {
        assert!(input.contains(needle), "{input}");
    }
    let table = read(&lucy_dir, "lucy.table");
    let block = table.split("LUCY_1_2\n").nth(1).expect("LUCY_1_2");
    let row: Vec<f64> =
        block.lines().nth(2).expect("first row").split_whitespace().map(|t| t.parse().expect("number")).collect();
    assert_eq!(row[2], 0.7 * kernel.value(row[1]));
}

/// The values of a setfl file after its header, read in order.
struct Tokens<'a> {
    words: Vec<&'a str>,
    at: usize,
}

impl Tokens<'_> {
    fn take(&mut self, n: usize) -> Vec<f64> {
        let out = self.words[self.at..self.at + n].iter().map(|t| t.parse().expect("number")).collect();
        self.at += n;
        out
    }
    fn skip(&mut self) {
        self.at += 1;
    }
}

#[test]
fn refusals_say_why() {
    let dir = fresh_dir("refusals");
    let cases: Vec<(Scene, &[&str])> = vec![
        (
            Scene::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/good/md_1d.json")).expect("1d scene"),
            &["dimension", "no 1D"],
        ),
        (
            scene(
                "eam",
                &[
                    r#"model={"kind":"eam","h":3.0,"embedding":{"kind":"eos","eos":{"kind":"cubic","rho0":1.0}},"gradient":{"c":0.5}}"#,
                ],
            ),
            &["density-gradient", "no equivalent", "model.gradient"],
        ),
        (
            Scene::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/continuum/viscous_conducting.json"))
                .expect("continuum scene"),
            &["viscosity", "`model.viscosity`, `model.conduction`", "no MD twin"],
        ),
        (
            Scene::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/continuum/viscous_conducting.json"))
                .expect("continuum scene")
                .with_overrides(&["model.viscosity=null".into(), "model.conduction=null".into()])
                .expect("inviscid continuum"),
            &["kind: continuum", "P(rho, e)", "no MD twin"],
        ),
    ];
    // Viscosity or conduction on a barotropic or Lucy model are not even scenes: the typed
    // model has no such fields (only `kind: continuum` has them, refused below).
    for model in [
        r#"model={"kind":"barotropic","h":3.0,"eos":{"kind":"cubic","rho0":1.0},"viscosity":0.1}"#,
        r#"model={"kind":"lucy","h":3.0,"conductivity":1.0}"#,
    ] {
        let err = scenes::builtin("lucy").expect("scene").with_overrides(&[model.to_string()]).expect_err(model);
        assert!(err.to_string().contains("unknown field"), "{model}: {err}");
    }
    for (k, (scene, needles)) in cases.into_iter().enumerate() {
        let out = dir.join(format!("case{k}"));
        let err = export_lammps(&scene, &out).expect_err("a refusal").to_string();
        for n in needles {
            assert!(err.contains(n), "case {k}: {err:?} lacks {n:?}");
        }
        assert!(!out.join("in.isomorph").exists(), "case {k}: a refused export wrote a deck");
    }
}

#[test]
fn other_integrators_are_a_note_and_the_cli_prints_json() {
    let dir = fresh_dir("cli");
    let out = Command::new(env!("CARGO_BIN_EXE_isomorph"))
        .args(["export-lammps", "lucy", "--set", "n=200", "--set", "integrator=rk4", "--json", "--out"])
        .arg(&dir)
        .output()
        .expect("the binary starts");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(report["interpolation_error_bound"].as_f64().expect("bound") <= 1e-6);
    let notes = report["notes"].as_array().expect("notes");
    assert!(
        notes.iter().any(|n| n.as_str().is_some_and(|s| s.contains("rk4") && s.contains("velocity Verlet"))),
        "{notes:?}"
    );

    let bad = Command::new(env!("CARGO_BIN_EXE_isomorph"))
        .args(["export-lammps", "lucy", "--set", "n=200", "--set", "engine=spam", "--set"])
        .arg(r#"model={"kind":"lucy","h":3.0,"viscosity":1.0}"#)
        .arg("--out")
        .arg(dir.join("bad"))
        .output()
        .expect("the binary starts");
    assert!(!bad.status.success());
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(msg.contains("unknown field `viscosity`"), "{msg}");
}

#[test]
fn a_setfl_model_is_copied_and_the_core_folded_in() {
    let dir = fresh_dir("setfl-copy");
    export_lammps(&scene("eam", &["n=300"]), &dir.join("first")).expect("export");
    std::fs::copy(dir.join("first").join(SETFL_FILE), dir.join("fluid.eam.alloy")).expect("copy");
    let write_scene = |model: &str| -> Scene {
        let text = format!(
            r#"{{"name": "setfl", "dimension": 2, "lattice": {{"kind": "triangular", "count": 300, "jitter": 0.05}},
                "temperature": 0.05, "seed": 3, "engine": "md", "model": {model}, "dt": 0.05, "steps": 10}}"#
        );
        let path = dir.join("scene.json");
        std::fs::write(&path, text).expect("write scene");
        Scene::read(&path).expect("scene")
    };
    let plain = write_scene(r#"{"kind": "eam", "setfl": "fluid.eam.alloy"}"#);
    let report = export_lammps(&plain, &dir.join("plain")).expect("export");
    assert_eq!(report.interpolation_error_bound, 0.0, "both codes interpolate the file alike: {report:?}");
    let original = Setfl::read(dir.join("fluid.eam.alloy")).expect("original");
    let copied = Setfl::read(dir.join("plain").join(SETFL_FILE)).expect("copy");
    assert_eq!(
        (&original.embedding, &original.density, &original.r_phi),
        (&copied.embedding, &copied.density, &copied.r_phi)
    );

    let cored = write_scene(r#"{"kind": "eam", "setfl": "fluid.eam.alloy", "core": {"eps": 0.05, "sigma": 1.0}}"#);
    let report = export_lammps(&cored, &dir.join("cored")).expect("export");
    assert!(report.interpolation_error_bound > 0.0 && report.interpolation_error_bound <= 1e-6, "{report:?}");
    let folded = Setfl::read(dir.join("cored").join(SETFL_FILE)).expect("folded");
    let core = isomorph::core::addons::CorePotential::new(0.05, 1.0).expect("core");
    for k in (0..folded.nr()).step_by(97) {
        let r = k as f64 * folded.dr;
        assert_eq!(folded.r_phi[k], original.r_phi[k] + r * core.energy_r2(r * r));
    }
    let too_wide = write_scene(r#"{"kind": "eam", "setfl": "fluid.eam.alloy", "core": {"eps": 0.05, "sigma": 4.0}}"#);
    let err = export_lammps(&too_wide, &dir.join("wide")).expect_err("refused").to_string();
    assert!(err.contains("cutoff") && err.contains("r*phi"), "{err}");
}
