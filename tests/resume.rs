//! Restart bit for bit (issue 10): a run stopped part way (`--stop-at`, SIGINT) and continued
//! with `isomorph run --resume DIR` writes the bytes of a run that never stopped, for MD and
//! SPAM, periodic and walled boxes, each integrator, staged scenes (stopped within a stage and
//! at a stage's boundary) and a continuum model; a stopped run leaves a checkpoint, a summary
//! marked `interrupted`, and no other file.

#![allow(clippy::panic)] // a test reports an unreadable file by failing
mod common;

use common::binary;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("resume", name)
}

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("scenes")
}

fn run(args: &[&str]) -> Output {
    binary().arg("--threads").arg("1").args(args).output().expect("the binary starts")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A summary without what differs between two runs of one computation: timings and paths.
fn summary_without_timings(dir: &Path) -> Value {
    fn strip(value: &mut Value) {
        match value {
            Value::Object(map) => {
                for key in ["seconds", "time_seconds", "atom_steps_per_second", "files", "checkpoint", "resume"] {
                    map.remove(key);
                }
                map.values_mut().for_each(strip);
            }
            Value::Array(list) => list.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let path = dir.join("summary.json");
    let mut value: Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("summary.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    strip(&mut value);
    value
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    names.sort();
    names
}

/// Asserts that `a` and `b` hold the same files with the same bytes (summaries compared
/// without timings), recursing into folders.
fn assert_same_outputs(case: &str, a: &Path, b: &Path) {
    let (names_a, names_b) = (names_in(a), names_in(b));
    assert_eq!(names_a, names_b, "{case}: different files");
    for name in &names_a {
        let (pa, pb) = (a.join(name), b.join(name));
        if pa.is_dir() {
            assert_same_outputs(case, &pa, &pb);
        } else if name == "summary.json" {
            assert_eq!(summary_without_timings(a), summary_without_timings(b), "{case}: summaries differ");
        } else {
            let (x, y) = (std::fs::read(&pa).expect("file"), std::fs::read(&pb).expect("file"));
            assert!(x == y, "{case}: {name} differs ({} and {} bytes)", x.len(), y.len());
        }
    }
}

fn assert_no_partials(case: &str, dir: &Path) {
    for name in names_in(dir) {
        let path = dir.join(&name);
        assert!(!name.ends_with(".partial") && name != ".isomorph-partial", "{case}: left {}", path.display());
        if path.is_dir() {
            assert_no_partials(case, &path);
        }
    }
}

/// Runs `scene` whole, and stopped at `stop_at` then resumed; asserts identical outputs.
fn assert_resume_is_bitwise(case: &str, scene: &Path, stop_at: u64, extra: &[&str]) {
    let dir = fresh_dir(case);
    let (whole, split) = (dir.join("whole"), dir.join("split"));
    let scene = scene.to_str().expect("a UTF-8 path");
    let r = run(&[&["run", scene, "--out", whole.to_str().expect("path")], extra].concat());
    assert!(r.status.success(), "{case} whole: {}", text(&r.stderr));
    let stop = stop_at.to_string();
    let r = run(&[&["run", scene, "--out", split.to_str().expect("path"), "--stop-at", &stop], extra].concat());
    assert!(r.status.success(), "{case} stopped: {}", text(&r.stderr));
    assert_eq!(names_in(&split), ["checkpoint", "summary.json"], "{case}: a stopped run leaves these only");
    let summary = summary_without_timings(&split);
    assert_eq!(summary["interrupted"]["step"], Value::from(stop_at), "{case}: {summary}");
    assert_eq!(summary["steps"], Value::from(stop_at), "{case}");
    let r = run(&["run", "--resume", split.to_str().expect("path")]);
    assert!(r.status.success(), "{case} resumed: {}", text(&r.stderr));
    assert_no_partials(case, &split);
    assert_same_outputs(case, &whole, &split);
}

/// A small lattice scene, as a file in `dir`.
fn small_scene(dir: &Path, name: &str, engine: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"{{
          "dimension": 2,
          "lattice": {{ "kind": "triangular", "cells": [8, 8] }},
          "temperature": 0.1,
          "seed": 5,
          "engine": "{engine}",
          "model": {{ "kind": "lucy", "h": 3.0 }},
          "dt": 0.05,
          "steps": 120,
          "output": {{ "every": 25, "thermo_every": 7, "formats": ["extxyz", "lammps-dump"] }}{extra}
        }}"#
    );
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write scene");
    path
}

#[test]
fn stopped_and_resumed_runs_write_the_bytes_of_one_run() {
    let dir = fresh_dir("scenes");
    let md = small_scene(&dir, "md.json", "md", "");
    let spam = small_scene(&dir, "spam.json", "spam", "");
    let walled = small_scene(
        &dir,
        "walled.json",
        "spam",
        r#", "boundaries": ["reflecting", "reflecting"], "box": { "lengths": [12.0, 12.0] }"#,
    );
    assert_resume_is_bitwise("md-periodic", &md, 60, &[]);
    assert_resume_is_bitwise("md-leapfrog-half-list", &md, 61, &["--set", "integrator=leapfrog", "--set", "list=half"]);
    assert_resume_is_bitwise("spam-periodic-rk4", &spam, 59, &["--set", "integrator=rk4"]);
    // The reversible leapfrog's integers (positions, half-step velocities, kicks) are not
    // recoverable from the floating-point state: the checkpoint keeps them.
    assert_resume_is_bitwise("md-reversible-leapfrog", &md, 57, &["--set", "integrator=reversible-leapfrog"]);
    assert_resume_is_bitwise("spam-reversible-leapfrog", &spam, 58, &["--set", "integrator=reversible-leapfrog"]);
    assert_resume_is_bitwise("spam-walled", &walled, 60, &[]);
    let stages = scenes_dir().join("stages").join("free_expansion_stages.json");
    assert_resume_is_bitwise("stages-within-second", &stages, 100, &["--set", "every=10"]);
    assert_resume_is_bitwise("stages-at-boundary", &stages, 40, &["--set", "every=10"]);
    let continuum = scenes_dir().join("continuum").join("viscous_conducting.json");
    assert_resume_is_bitwise("continuum", &continuum, 13, &["--set", "steps=40"]);
}

#[test]
fn resume_refuses_what_it_cannot_continue() {
    let dir = fresh_dir("refuse");
    let r = run(&["run", "--resume", dir.join("nothing").to_str().expect("path")]);
    assert!(!r.status.success());
    assert!(text(&r.stderr).contains("checkpoint.json"), "{}", text(&r.stderr));
    let scene = small_scene(&dir, "md.json", "md", "");
    let out = dir.join("done");
    let r = run(&["run", scene.to_str().expect("path"), "--out", out.to_str().expect("path"), "--set", "steps=5"]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    let r = run(&["run", "--resume", out.to_str().expect("path")]);
    assert!(!r.status.success());
    assert!(text(&r.stderr).contains("nothing to resume"), "{}", text(&r.stderr));
}

#[cfg(unix)]
#[test]
fn sigint_leaves_a_checkpoint_that_resumes_bitwise() {
    let dir = fresh_dir("sigint");
    // Far more steps than run in the test's time: the run is stopped by the signal.
    let scene = small_scene(&dir, "md.json", "md", "");
    let scene_text = std::fs::read_to_string(&scene).expect("scene").replace("\"steps\": 120", "\"steps\": 100000000");
    std::fs::write(&scene, scene_text).expect("write scene");
    let scene = scene.to_str().expect("path");
    let (stopped, whole) = (dir.join("stopped"), dir.join("whole"));
    let child = binary()
        .args(["--threads", "1", "run", scene, "--out", stopped.to_str().expect("path")])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary starts");
    std::thread::sleep(std::time::Duration::from_secs(2));
    let status = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill");
    assert!(status.success());
    let output = child.wait_with_output().expect("the run ends");
    assert_eq!(output.status.code(), Some(130), "exit status after SIGINT: {}", text(&output.stderr));
    assert_eq!(names_in(&stopped), ["checkpoint", "summary.json"], "a stopped run leaves these only");
    assert_no_partials("sigint", &stopped);
    let summary = summary_without_timings(&stopped);
    assert_eq!(summary["interrupted"]["reason"], "SIGINT", "{summary}");
    let step = summary["interrupted"]["step"].as_u64().expect("the step it stopped at");
    assert!(step > 0, "stopped at step 0");
    // Continue 25 steps further and stop again; a run that was never interrupted, stopped at
    // the same step, must have written the same checkpoint and trajectory bytes.
    let target = (step + 25).to_string();
    let r = run(&["run", "--resume", stopped.to_str().expect("path"), "--stop-at", &target]);
    assert!(r.status.success(), "resume: {}", text(&r.stderr));
    let r = run(&["run", scene, "--out", whole.to_str().expect("path"), "--stop-at", &target]);
    assert!(r.status.success(), "uninterrupted: {}", text(&r.stderr));
    assert_same_outputs("sigint", &whole, &stopped);
}
