//! The embedded-atom twin through the scene registry: one scene with a SPAM `barotropic`
//! model (or an MD `eam` one) builds both engines (`build_engine` maps the model to its
//! twin); the twins' accelerations at t = 0, their energies (offset 0), short runs that stay
//! together, setfl and tabulated models from files, and bad models and files.

use isomorph::core::eos::Polytrope;
use isomorph::core::integrator::Integrator;
use isomorph::core::model::{LucyModel, Model};
use isomorph::core::observables::kinetic_energy;
use isomorph::core::run::Engine;
use isomorph::core::scene::{EngineKind, Scene};
use isomorph::core::state::ParticleState;
use isomorph::core::{CoreError, Vector};
use isomorph::md::eam::{EmbeddingForm, setfl_from_embedding};
use isomorph::md::{EosEmbedding, SetflGrid};
use isomorph::registry::{build_engine, energy_offset, md_model, spam_model};
use std::path::PathBuf;

fn try_scene(model: &str) -> Result<Scene, CoreError> {
    Scene::from_json(&scene_text(model, 1.0, "velocity-verlet"), "test")
}

fn scene(model: &str, mass: f64, integrator: &str, dir: Option<&PathBuf>) -> Scene {
    let mut s = Scene::from_json(&scene_text(model, mass, integrator), "test").expect("scene");
    if let Some(d) = dir {
        s.base_dir = d.clone();
    }
    s
}

fn scene_text(model: &str, mass: f64, integrator: &str) -> String {
    format!(
        r#"{{
  "name": "eam-twin-test",
  "dimension": 2,
  "lattice": {{ "kind": "triangular", "count": 144, "jitter": 0.1 }},
  "mass": {mass},
  "temperature": 0.01,
  "seed": 4,
  "engine": "spam",
  "model": {model},
  "integrator": "{integrator}",
  "dt": 0.05,
  "steps": 40
}}"#
    )
}

struct Run {
    engine: Engine<2>,
    integrator: Integrator<2>,
    state: ParticleState<2>,
}

fn start(scene: &Scene, kind: EngineKind) -> Run {
    let (state, bx) = scene.initial_state::<2>().expect("initial state");
    let engine = build_engine::<2>(scene, kind, &bx).expect("engine");
    Run { engine, integrator: Integrator::new(scene.integrator), state }
}

impl Run {
    fn energy(&mut self) -> f64 {
        let e = self.integrator.evaluate(self.engine.dynamics.as_mut(), &mut self.state).expect("evaluate");
        kinetic_energy(&self.state) + e.potential_energy
    }
    fn accelerations(&self) -> Vec<Vector<2>> {
        self.integrator.current_rates().expect("rates").accelerations.clone()
    }
    fn step(&mut self, dt: f64) {
        self.integrator.step(self.engine.dynamics.as_mut(), &mut self.state, dt).expect("step");
    }
}

fn relative<const D: usize>(a: &[Vector<D>], b: &[Vector<D>]) -> f64 {
    let scale = a.iter().map(|v| v.norm()).fold(0.0, f64::max);
    a.iter().zip(b).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max) / scale
}

/// Accelerations at t = 0, energy offset, and the largest position difference and relative
/// energy drift over the scene's steps.
fn compare(scene: &Scene) -> (f64, f64, f64, f64) {
    let mut spam = start(scene, EngineKind::Spam);
    let mut md = start(scene, EngineKind::Md);
    let (e_spam0, e_md0) = (spam.energy(), md.energy());
    let force = relative(&spam.accelerations(), &md.accelerations());
    let mut dx = 0.0f64;
    let mut drift = 0.0f64;
    for _ in 0..scene.steps {
        spam.step(scene.dt);
        md.step(scene.dt);
        for (a, b) in spam.state.positions.iter().zip(&md.state.positions) {
            dx = dx.max((a - b).norm());
        }
    }
    let (e_spam, e_md) = (spam.energy(), md.energy());
    drift = drift.max(((e_md - e_md0) / e_md0).abs());
    let offset = (e_spam0 - e_md0).abs().max((e_spam - e_md).abs()) / e_md0.abs();
    (force, offset, dx, drift)
}

#[test]
fn cubic_twins_from_one_scene() {
    for (mass, rho0) in [(1.0, 1.0), (0.7, 0.55)] {
        for model in [
            format!(r#"{{"kind": "barotropic", "h": 3, "eos": {{"kind": "cubic", "rho0": {rho0}}}}}"#),
            format!(
                r#"{{"kind": "eam", "h": 3, "embedding": {{"kind": "closed-form", "eos": {{"kind": "cubic", "rho0": {rho0}}}}}}}"#
            ),
            format!(
                r#"{{"kind": "barotropic", "h": 3, "eos": {{"kind": "cubic", "rho0": {rho0}}}, "core": {{"eps": 0.02, "sigma": 0.8}}, "gradient": {{"c": 0.3}}}}"#
            ),
        ] {
            for integrator in ["velocity-verlet", "rk4"] {
                let s = scene(&model, mass, integrator, None);
                let (force, offset, dx, drift) = compare(&s);
                eprintln!(
                    "m = {mass}, rho0 = {rho0}, {integrator}, {model}: a {force:.1e}, E offset {offset:.1e}, max |dx| {dx:.1e}, MD drift {drift:.1e}"
                );
                assert!(force < 1e-13, "accelerations differ by {force:e}");
                assert!(offset < 1e-13, "E_SPAM - E_MD = {offset:e} of E");
                assert!(dx < 1e-10, "positions differ by {dx:e} after {} steps", s.steps);
                assert!(drift < 1e-3, "energy drift {drift:e}");
            }
        }
    }
}

#[test]
fn model_mapping_round_trips() {
    let spam = Model::from_value(&serde_json::json!({
        "kind": "barotropic", "h": 3.0, "eos": {"kind": "tait", "b": 1.0, "rho0": 1.0, "gamma": 7.0},
        "core": {"eps": 0.1, "sigma": 1.0}
    }))
    .expect("model");
    let md = md_model(&spam).expect("md twin");
    assert!(matches!(md, Model::Eam(_)));
    assert_eq!(spam_model(&md).expect("converse"), spam);
    assert_eq!(md_model(&md).expect("md"), md);
    assert_eq!(spam_model(&spam).expect("spam"), spam);
    let lucy = Model::Lucy(LucyModel { h: 3.0 });
    assert_eq!(md_model(&lucy).expect("lucy"), lucy);
    // The energy constants: N m^2 w(0)/2 for the Lucy pair twin, 0 for every EAM twin.
    let masses = vec![0.7; 10];
    let w0 = 5.0 / (std::f64::consts::PI * 9.0);
    assert!((energy_offset(&lucy, &masses, 2).expect("offset") - 10.0 * 0.49 * w0 / 2.0).abs() < 1e-15);
    assert_eq!(energy_offset(&spam, &masses, 2).expect("offset"), 0.0);
    // A setfl model's SPAM twin needs the kernel's h.
    let no_h = Model::from_value(&serde_json::json!({"kind": "eam", "setfl": "x"})).expect("model");
    assert!(spam_model(&no_h).expect_err("no h").to_string().contains("model.h"));
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("isomorph-eam-twin-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn setfl_scene_and_its_spam_twin() {
    let dir = temp_dir("setfl");
    let kernel = isomorph::core::kernel::Lucy::new(2, 3.0).expect("kernel");
    let eos = Polytrope { k: 1.0, gamma: 2.0 };
    let grid = SetflGrid { nrho: 10_000, rho_max: 3.0, nr: 10_000 };
    setfl_from_embedding(&EosEmbedding::new(eos, EmbeddingForm::PressureOverRho2), 0.8, &kernel, None, &grid, "test")
        .expect("tables")
        .write(dir.join("poly.eam.alloy"))
        .expect("write");
    // The file-driven MD against the SPAM twin of the file, and against SPAM with the
    // analytic EOS (through the file's interpolation accuracy).
    let file = scene(r#"{"kind": "eam", "h": 3, "setfl": "poly.eam.alloy"}"#, 0.8, "velocity-verlet", Some(&dir));
    let (force, offset, _, _) = compare(&file);
    eprintln!("setfl MD vs SPAM with the file's EOS: a {force:.1e}, E offset {offset:.1e}");
    assert!(force < 1e-9 && offset < 1e-12, "{force:e} {offset:e}");
    let mut md = start(&file, EngineKind::Md);
    let analytic = scene(
        r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "polytrope", "k": 1.0, "gamma": 2.0}}"#,
        0.8,
        "velocity-verlet",
        None,
    );
    let mut spam = start(&analytic, EngineKind::Spam);
    let (e_md, e_spam) = (md.energy(), spam.energy());
    let force = relative(&spam.accelerations(), &md.accelerations());
    eprintln!("setfl MD vs analytic SPAM: a {force:.1e}, E {:.1e}", ((e_md - e_spam) / e_spam).abs());
    assert!(force < 1e-8 && ((e_md - e_spam) / e_spam).abs() < 1e-12);
    assert!(md.engine.description.contains("tabulated"), "{}", md.engine.description);

    // A setfl file whose density function is not m w(r) for the model's h has no SPAM twin.
    let wrong_h = scene(r#"{"kind": "eam", "h": 2.5, "setfl": "poly.eam.alloy"}"#, 0.8, "velocity-verlet", Some(&dir));
    let (_, bx) = wrong_h.initial_state::<2>().expect("state");
    let e = build_engine::<2>(&wrong_h, EngineKind::Spam, &bx).expect_err("mismatched kernel");
    assert!(e.to_string().contains("m w(r)"), "{e}");
}

#[test]
fn tabulated_scene_and_its_range() {
    let dir = temp_dir("tab");
    let mut table = String::from("# rho P for the cubic fluid, rho0 = 1\n");
    for k in 0..=1000 {
        let rho = 0.8 + 0.4 * k as f64 / 1000.0;
        table.push_str(&format!("{rho} {}\n", rho * rho * (rho - 1.0)));
    }
    std::fs::write(dir.join("cubic.dat"), table).expect("write");
    let tab = scene(
        r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "tabulated", "file": "cubic.dat"}}"#,
        1.0,
        "velocity-verlet",
        Some(&dir),
    );
    let (force, offset, dx, _) = compare(&tab);
    assert!(force < 1e-13 && offset < 1e-13 && dx < 1e-10, "{force:e} {offset:e} {dx:e}");
    // Against the closed-form cubic fluid: the table's interpolation error.
    let mut a = start(&tab, EngineKind::Spam);
    let mut b = start(
        &scene(
            r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "cubic", "rho0": 1.0}}"#,
            1.0,
            "velocity-verlet",
            None,
        ),
        EngineKind::Spam,
    );
    a.energy();
    b.energy();
    assert!(relative(&b.accelerations(), &a.accelerations()) < 1e-8);

    // Densities outside the table are an error naming the particle, not NaN.
    std::fs::write(dir.join("high.dat"), "1.5 0.5\n2.0 2.0\n").expect("write");
    let high = scene(
        r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "tabulated", "file": "high.dat"}}"#,
        1.0,
        "velocity-verlet",
        Some(&dir),
    );
    let mut run = start(&high, EngineKind::Spam);
    let e = run.integrator.evaluate(run.engine.dynamics.as_mut(), &mut run.state).expect_err("below the table");
    assert!(matches!(e, CoreError::Unstable { .. }) && e.to_string().contains("[1.5, 2]"), "{e}");
    let mut run = start(&high, EngineKind::Md);
    let e = run.integrator.evaluate(run.engine.dynamics.as_mut(), &mut run.state).expect_err("below the table");
    assert!(e.to_string().contains("particle 0"), "{e}");

    // A bad table is an error with its line, through the scene.
    std::fs::write(dir.join("bad.dat"), "1 0\n2 1\n3 0.5\n").expect("write");
    let bad = scene(
        r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "tabulated", "file": "bad.dat"}}"#,
        1.0,
        "velocity-verlet",
        Some(&dir),
    );
    let (_, bx) = bad.initial_state::<2>().expect("state");
    let e = build_engine::<2>(&bad, EngineKind::Spam, &bx).expect_err("non-monotonic");
    assert!(e.to_string().contains("bad.dat:3"), "{e}");
}

#[test]
fn bad_models_are_clear_errors() {
    let (_, bx) =
        scene(r#"{"kind": "lucy", "h": 3}"#, 1.0, "velocity-verlet", None).initial_state::<2>().expect("state");
    for (model, expect) in [
        (r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "cubic", "rho0": 1.0}, "typo": 1}"#, "typo"),
        (r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "cubic", "rho0": -1.0}}"#, "model.eos.rho0"),
        (r#"{"kind": "barotropic", "h": -3, "eos": {"kind": "cubic", "rho0": 1.0}}"#, "model.h"),
        (r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "polytrope", "k": 1.0}}"#, "gamma"),
        (r#"{"kind": "eam", "h": 3}"#, "embedding"),
        (r#"{"kind": "eam", "h": 3, "setfl": "missing.eam.alloy"}"#, "missing.eam.alloy"),
        (r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "tabulated", "file": "missing.dat"}}"#, "missing.dat"),
        (
            r#"{"kind": "barotropic", "h": 3, "eos": {"kind": "cubic", "rho0": 1.0}, "core": {"eps": 1.0, "sigma": -1.0}}"#,
            "model.core.sigma",
        ),
    ] {
        // A bad parameter is an error when the scene loads; a missing file when the engine is built.
        match try_scene(model) {
            Err(e) => assert!(e.to_string().contains(expect), "{model}: {e}"),
            Ok(s) => {
                for kind in [EngineKind::Spam, EngineKind::Md] {
                    let e = build_engine::<2>(&s, kind, &bx).expect_err(model);
                    assert!(e.to_string().contains(expect), "{model}: {e}");
                }
            }
        }
    }
}

#[test]
fn setfl_of_a_spam_model() {
    use isomorph::core::model::BarotropicModel;
    use isomorph::registry::setfl_of_spam_model;
    let model: BarotropicModel = serde_json::from_value(serde_json::json!({
        "h": 3.0, "eos": {"kind": "cubic", "rho0": 1.0}, "core": {"eps": 0.05, "sigma": 0.9}
    }))
    .expect("model");
    let grid = SetflGrid { nrho: 100, rho_max: 3.0, nr: 100 };
    let setfl = setfl_of_spam_model(&model, 1.0, 2, &grid, std::path::Path::new(".")).expect("setfl");
    assert_eq!(setfl.cutoff, 3.0);
    assert!(setfl.r_phi.iter().any(|&v| v > 0.0), "the core potential is the pair part");
    let mut with_gradient = model.clone();
    with_gradient.gradient = Some(isomorph::core::addons::GradientSpec { c: 1.0 });
    let e = setfl_of_spam_model(&with_gradient, 1.0, 2, &grid, std::path::Path::new(".")).expect_err("no setfl form");
    assert!(e.to_string().contains("model.gradient"), "{e}");
}
