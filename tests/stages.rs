//! Scene stages end to end: a staged scene runs its stages on one state, switches
//! boundaries and physics between them, checks energy only where it is conserved, builds
//! every stage before the first step, and names the stage in every error.

mod common;

use common::binary;
use isomorph::core::scene::Scene;
use isomorph::run::run_scene;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("scenes").join("stages")
}

fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("stages", name)
}

fn run_json(scene: &Path, out: &Path, set: &[&str]) -> Value {
    let mut cmd = binary();
    cmd.arg("run").arg(scene).arg("--out").arg(out).arg("--json");
    for s in set {
        cmd.arg("--set").arg(s);
    }
    let result = cmd.output().expect("binary");
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    serde_json::from_slice(&result.stdout).expect("summary JSON")
}

fn final_positions(out: &Path) -> Vec<[f64; 2]> {
    let text = std::fs::read_to_string(out.join("final.xyz")).expect("final.xyz");
    text.lines()
        .skip(2)
        .map(|l| {
            let f: Vec<f64> = l.split_whitespace().skip(1).take(2).map(|x| x.parse().expect("number")).collect();
            [f[0], f[1]]
        })
        .collect()
}

#[test]
fn opening_a_periodic_box_lets_the_gas_expand_with_energy_conserved() {
    let out = fresh_dir("free-expansion");
    let summary = run_json(&scenes().join("free_expansion_stages.json"), &out, &[]);
    let stages = summary["stages"].as_array().expect("stages");
    assert_eq!(stages.len(), 2);
    assert_eq!(stages[0]["boundaries"], json!(["periodic", "periodic"]));
    assert_eq!(stages[1]["boundaries"], json!(["open", "open"]));
    assert_eq!(summary["steps"], 160);
    // The second stage starts from the state the first left: same energies, same bits
    // (the internal energy is an evolved variable, so a boundary change does not move it).
    let end_of_first = stages[0]["thermo"].as_array().and_then(|t| t.last()).expect("thermo")["total"].clone();
    let start_of_second = stages[1]["thermo"][0]["total"].clone();
    assert_eq!(end_of_first, start_of_second);
    assert_eq!(stages[1]["thermo"][0]["step"], 40);
    // In the periodic stage the uniform gas stays at rest; once open it leaves the box.
    let positions = final_positions(&out);
    let outside = positions.iter().filter(|x| x.iter().any(|&c| !(0.0..=12.0).contains(&c))).count();
    assert!(outside > 20, "only {outside} of {} particles left the 12 x 12 box", positions.len());
    for stage in stages {
        assert_eq!(stage["conserves_energy"], true);
        let drift = stage["max_relative_energy_drift"].as_f64().expect("drift");
        assert!(drift < 1e-6, "{}: drift {drift}", stage["name"]);
    }
    // The trajectory has the first frame and one every 40 steps, across the stages.
    let trajectory = std::fs::read_to_string(out.join("trajectory.xyz")).expect("trajectory");
    let frames: Vec<&str> = trajectory.lines().filter(|l| l.contains("Step=")).collect();
    assert_eq!(frames.len(), 5, "frames at steps 0, 40, 80, 120, 160");
    assert!(frames[4].contains("Step=160"));
    // The field map of the last frame covers the gas beyond the old box, with all its mass.
    let maps = out.join("maps");
    let result = binary()
        .args(["fields", "--frame", "-1", "--grid", "40,40", "--out"])
        .arg(&maps)
        .arg(out.join("trajectory.xyz"))
        .output()
        .expect("binary");
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    let csv = std::fs::read_to_string(maps.join("fields_4.csv")).expect("csv");
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').take(3).map(|x| x.parse().expect("number")).collect()).collect();
    let (lo, hi) =
        positions.iter().flatten().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &c| (a.min(c), b.max(c)));
    let node_lo = rows.iter().map(|r| r[0].min(r[1])).fold(f64::INFINITY, f64::min);
    let node_hi = rows.iter().map(|r| r[0].max(r[1])).fold(f64::NEG_INFINITY, f64::max);
    assert!(
        node_lo < 0.0 && node_hi > 12.0 && node_lo >= lo - 1.0 && node_hi <= hi + 1.0,
        "mesh {node_lo}..{node_hi}, gas {lo}..{hi}"
    );
    // Mass on the mesh: sum rho dA is the number of particles (up to the mesh's quadrature
    // of the kernel and what falls off its edges).
    let (dx, dy) = ((hi - lo) / 40.0, (hi - lo) / 40.0);
    let mass: f64 = rows.iter().map(|r| r[2]).sum::<f64>() * dx * dy;
    assert!((mass / positions.len() as f64 - 1.0).abs() < 0.15, "mass on the mesh {mass}");
}

#[test]
fn a_damped_stage_is_not_checked_for_drift_and_the_release_is() {
    let out = fresh_dir("column");
    let summary = run_json(&scenes().join("staged_column.json"), &out, &[]);
    let stages = summary["stages"].as_array().expect("stages");
    assert_eq!(stages[0]["conserves_energy"], false);
    assert_eq!(stages[1]["conserves_energy"], true);
    assert!(stages[0]["engine"].as_str().expect("engine").contains("damping"));
    assert!(!stages[1]["engine"].as_str().expect("engine").contains("damping"), "the release has no drag");
    // The drag took energy out; the release keeps it (to the reflecting floor's accuracy).
    let total = |s: &Value, k: usize| s["thermo"][k]["total"].as_f64().expect("total");
    let n0 = stages[0]["thermo"].as_array().expect("thermo").len();
    assert!(total(&stages[0], n0 - 1) < total(&stages[0], 0) - 0.1);
    assert!(stages[1]["max_relative_energy_drift"].as_f64().expect("drift") < 0.02);
}

#[test]
fn stage_overrides_reach_one_stage() {
    let out = fresh_dir("override");
    let summary =
        run_json(&scenes().join("staged_column.json"), &out, &["stages.1.steps=10", "stages.0.model.damping.time=2"]);
    assert_eq!(summary["steps"], 410);
    assert_eq!(summary["stages"][1]["steps"], 10);
    assert!(summary["stages"][0]["engine"].as_str().expect("engine").contains("damping time 2"));
}

#[test]
fn two_identical_stages_move_like_one() {
    let base = json!({
        "dimension": 2,
        "lattice": {"kind": "square", "cells": [10, 10], "jitter": 0.1},
        "engine": "spam", "integrator": "rk4", "dt": 0.05,
        "model": {"kind": "continuum", "h": 3.0, "eos": {"kind": "ideal-gas", "gamma": 2.0},
                  "viscosity": {"shear": 0.2}, "conduction": {"kappa": 0.2}, "initial_temperature": 1.0},
        "output": {"formats": []}
    });
    let mut one = base.clone();
    one["steps"] = json!(60);
    let mut two = base;
    two["stages"] = json!([{"steps": 25}, {"steps": 35}]);
    let (a, b) = (fresh_dir("one-stage"), fresh_dir("two-stages"));
    run_scene(&Scene::from_value(one, "one").expect("scene"), &a, &mut |_| {}).expect("run");
    let summary = run_scene(&Scene::from_value(two, "two").expect("scene"), &b, &mut |_| {}).expect("run");
    assert_eq!(summary.stages.len(), 2);
    assert_eq!(summary.stages[0].name, "stage 1");
    let (pa, pb) = (final_positions(&a), final_positions(&b));
    // The second stage's engine lists neighbours afresh, so sums may be ordered otherwise:
    // rounding-level differences only.
    let worst = pa.iter().zip(&pb).map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs())).fold(0.0, f64::max);
    assert!(worst < 1e-11, "positions differ by {worst:e}");
}

#[test]
fn bad_stages_name_the_stage_and_leave_no_output() {
    let cases = [
        ("bad_stage_unknown_field.json", "stages[1]`: expected a stage (unknown field `dampnig`"),
        ("bad_stage_model.json", "stages[1].model.viscosity.shear"),
        ("bad_stage_model_unknown_field.json", "unknown field `viscosty`"),
        ("bad_stage_steps_sum.json", "the sum of the stages' steps (4)"),
        ("bad_stage_dt.json", "stages[1].dt"),
        ("bad_stage_boundaries.json", "stages[1].boundaries"),
        ("bad_stage_images_on_periodic.json", "stages[1].model.walls.axis"),
        ("bad_stage_gravity_periodic.json", "stages[1].model.gravity[1]"),
        ("bad_stage_outside_new_wall.json", "stages[1].position of particle"),
    ];
    for (file, needle) in cases {
        common::assert_run_fails_naming(&scenes().join(file), &fresh_dir(file), needle);
    }
}

#[test]
fn a_late_stage_error_comes_before_any_step() {
    // Stage 2 is wrong; stage 1 would take a long time. The error must come at once.
    // The stages' models are parsed and validated when the scene loads, so the error comes
    // before any engine is built.
    let error = Scene::read(scenes().join("bad_stage_model.json"))
        .and_then(|s| s.with_overrides(&["stages.0.steps=100000000".into()]))
        .expect_err("stage 2 is invalid");
    assert!(error.to_string().contains("stages[1].model.viscosity.shear"), "{error}");
}

#[test]
fn one_engine_commands_refuse_staged_scenes() {
    for command in ["compare", "lyapunov", "export-lammps"] {
        let mut cmd = binary();
        if command == "compare" {
            cmd.arg(command).arg("lucy").arg("--scene");
        } else {
            cmd.arg(command);
        }
        cmd.arg(scenes().join("free_expansion_stages.json"));
        if command != "compare" {
            cmd.arg("--out").arg(fresh_dir(command));
        }
        let result = cmd.output().expect("binary");
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(!result.status.success(), "{command} should refuse");
        assert!(stderr.contains("a scene without stages"), "{command}: {stderr}");
    }
}
