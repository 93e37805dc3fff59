//! `isomorph::session`: a simulation stepped a chunk at a time (the Python package's) takes the
//! same steps as `isomorph run` on the same scene, bit for bit, whatever the chunks; and it
//! applies the run's policies (time-step refusal, drift limit, warnings) in the run's words.

mod common;

use isomorph::run::run_scene;
use isomorph::scenes;
use isomorph::session::{AnySession, compare_scene, scene_by_name_or_file};
use isomorph_core::run::relative_energy_drift;
use isomorph_core::scene::{EngineKind, Scene};
use std::path::Path;

fn scene_file(path: &str) -> Scene {
    Scene::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("scene")
}

/// Steps `scene` in chunks of `chunks` (cycled) and checks the final frame and the samples on
/// the run's sampling steps against `run_scene`.
fn assert_same_as_run(scene: &Scene, chunks: &[u64], name: &str) {
    let out = common::fresh_dir("session", name);
    let summary = run_scene(scene, &out, &mut |_| {}).expect("run");
    let final_xyz = std::fs::read_to_string(out.join("final.xyz")).expect("final.xyz");
    let mut session = AnySession::new(scene, None).expect("session");
    let mut taken = 0;
    for &c in chunks.iter().cycle() {
        let c = c.min(scene.steps - taken);
        session.step(c).expect("step");
        taken += c;
        if taken == scene.steps {
            break;
        }
    }
    assert_eq!(session.step_count(), scene.steps);
    assert_eq!(session.extxyz(), final_xyz, "{name}: the final frames differ");
    let every = scene.output.thermo_every;
    let ours: Vec<_> =
        session.history().iter().filter(|t| t.step % every == 0 || t.step == scene.steps).copied().collect();
    assert_eq!(ours.len(), summary.thermo.len(), "{name}: sample count");
    for (a, b) in ours.iter().zip(&summary.thermo) {
        assert_eq!(a.step, b.step);
        assert_eq!(a.total.to_bits(), b.total.to_bits(), "{name}: energy at step {}", a.step);
        assert_eq!(a.pressure.to_bits(), b.pressure.to_bits(), "{name}: pressure at step {}", a.step);
    }
    // The session also samples the end of every chunk, so its largest drift is over a
    // superset of the run's samples; over the run's own it is the run's number.
    let first = session.initial();
    let over_runs_samples = ours.iter().map(|t| relative_energy_drift(&first, t.total)).fold(0.0, f64::max);
    assert_eq!(over_runs_samples.to_bits(), summary.max_relative_energy_drift.to_bits(), "{name}: drift");
    assert!(session.max_relative_energy_drift() >= over_runs_samples);
}

#[test]
fn lucy_md_and_spam_in_uneven_chunks_match_the_run() {
    let lucy =
        scenes::builtin("lucy").expect("lucy").with_overrides(&["n=300".into(), "steps=173".into()]).expect("set");
    assert_same_as_run(&lucy, &[7, 13, 100], "lucy-md");
    let spam = lucy.with_overrides(&["engine=spam".into(), "integrator=leapfrog".into()]).expect("set");
    assert_same_as_run(&spam, &[1, 50], "lucy-spam-leapfrog");
}

#[test]
fn eam_and_continuum_in_uneven_chunks_match_the_run() {
    let eam = scenes::builtin("eam").expect("eam").with_overrides(&["n=300".into(), "steps=91".into()]).expect("set");
    assert_same_as_run(&eam, &[9, 4], "eam");
    let continuum =
        scene_file("tests/scenes/continuum/viscous_conducting.json").with_overrides(&["steps=57".into()]).expect("set");
    assert_same_as_run(&continuum, &[3, 11], "continuum-rk4");
    let verlet = continuum.with_overrides(&["integrator=velocity-verlet".into()]).expect("set");
    assert_same_as_run(&verlet, &[6], "continuum-verlet");
}

#[test]
fn the_other_engine_runs_the_twin() {
    let lucy = scenes::builtin("lucy").expect("lucy").with_overrides(&["n=200".into()]).expect("set");
    let mut md = AnySession::new(&lucy, Some(EngineKind::Md)).expect("md");
    let mut spam = AnySession::new(&lucy, Some(EngineKind::Spam)).expect("spam");
    md.step(40).expect("md");
    spam.step(40).expect("spam");
    assert_eq!(md.positions(), spam.positions());
    assert_eq!(md.velocities(), spam.velocities());
    assert_eq!(spam.engine(), EngineKind::Spam);
}

#[test]
fn a_time_step_above_a_limit_is_refused_at_the_start_and_warned_about_later() {
    let refused = scene_file("tests/scenes/continuum/bad_dt_above_sound_limit.json");
    let err = AnySession::new(&refused, None).expect_err("refused").to_string();
    assert!(err.contains("invalid `dt`") && err.contains("sound"), "{err}");
    let warned = scene_file("tests/scenes/continuum/warn_dt_after_heating.json");
    let mut session = AnySession::new(&warned, None).expect("session");
    for _ in 0..10 {
        session.step(10).expect("step");
    }
    assert_eq!(session.warnings().len(), 1, "{:?}", session.warnings());
    assert!(session.warnings()[0].contains("exceeds the sound stability limit"), "{:?}", session.warnings());
}

#[test]
fn the_drift_limit_is_measured_from_the_start_not_from_each_chunk() {
    let lucy = scenes::builtin("lucy")
        .expect("lucy")
        .with_overrides(&["n=200".into(), "dt=1.2".into(), "output.max_relative_energy_drift=1e-3".into()])
        .expect("set");
    let mut session = AnySession::new(&lucy, None).expect("session");
    let mut failure = None;
    for _ in 0..200 {
        if let Err(e) = session.step(5) {
            failure = Some(e.to_string());
            break;
        }
    }
    let message = failure.expect("a drift over the limit");
    assert!(message.contains("the run became unstable") && message.contains("reduce dt"), "{message}");
    assert!(session.max_relative_energy_drift() > 1e-3);
    assert!(!session.history().is_empty());
}

#[test]
fn states_set_from_outside_are_checked() {
    let lucy = scenes::builtin("lucy").expect("lucy").with_overrides(&["n=100".into()]).expect("set");
    let mut session = AnySession::new(&lucy, None).expect("session");
    let err = session.set_velocities(&[0.0; 3]).expect_err("wrong length").to_string();
    assert!(err.contains("invalid `velocities`"), "{err}");
    let mut v = session.velocities();
    v[0] = f64::NAN;
    let err = session.set_velocities(&v).expect_err("not finite").to_string();
    assert!(err.contains("velocity of particle 0"), "{err}");
    let reversed: Vec<f64> = session.velocities().iter().map(|x| -x).collect();
    session.set_velocities(&reversed).expect("reversed");
    assert_eq!(session.velocities(), reversed);
    assert!(session.set_dt(0.0).is_err());
}

#[test]
fn scenes_by_name_and_the_compare_scene() {
    assert_eq!(scene_by_name_or_file("lucy").expect("lucy").name.as_deref(), Some("lucy"));
    let err = scene_by_name_or_file("no-such-scene").expect_err("unknown").to_string();
    assert!(err.contains("a built-in scene name"), "{err}");
    let (scene, lyapunov) = compare_scene(None, Some("tait"), None, &["n=100".into()], false).expect("tait");
    assert!(lyapunov, "eam twins measure the Lyapunov exponent");
    assert_eq!(scene.to_value()["model"]["embedding"]["eos"]["kind"], "tait");
    let err = compare_scene(Some("water"), None, None, &[], false).expect_err("bad twin").to_string();
    assert!(err.contains("lucy or eam"), "{err}");
    assert!(compare_scene(None, None, None, &[], false).is_err());
}
