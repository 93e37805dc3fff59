//! `isomorph study` (issue 13): the product of axes over a base scene, measured, written and
//! charted; failing runs as data points; the bit-reversible leapfrog's exact return; and the
//! headlines of the integrator, stability and predictability studies on small grids.

// A test reports a missing metric or a wrong outcome by panicking with what it found.
#![allow(clippy::panic)]

mod common;

use isomorph::study::output::write_results;
use isomorph::study::{Outcome, Study, StudyOptions, StudyResults, StudySpec, run_study};
use std::path::Path;

fn study_of(json: serde_json::Value, dir: &Path) -> Study {
    let spec: StudySpec = serde_json::from_value(json).expect("a valid spec");
    Study::new(spec, dir).expect("a valid study")
}

fn run(study: &Study, jobs: usize) -> StudyResults {
    run_study(study, &StudyOptions { jobs }, &|_| {}).expect("the study runs")
}

fn metric(results: &StudyResults, index: usize, name: &str) -> f64 {
    *results.runs[index].metrics.get(name).unwrap_or_else(|| panic!("run {index} has no {name}"))
}

/// Every metric but the wall-clock ones.
fn deterministic(results: &StudyResults) -> Vec<(usize, String, u64)> {
    let clock = ["seconds", "atom_steps_per_second", "seconds_per_time"];
    results
        .runs
        .iter()
        .flat_map(|r| {
            r.metrics
                .iter()
                .filter(|(k, _)| !clock.contains(&k.as_str()))
                .map(|(k, v)| (r.index, k.clone(), v.to_bits()))
        })
        .collect()
}

#[test]
fn a_sweep_is_measured_written_and_charted_and_a_failing_run_is_a_data_point() {
    let dir = common::fresh_dir("study", "sweep");
    let study = study_of(
        serde_json::json!({
            "name": "tiny",
            "scene": "lucy",
            "set": ["n=64"],
            "axes": [
                {"key": "integrator", "values": ["velocity-verlet", "rk4"]},
                {"key": "dt", "values": [0.2, 0.1, 50.0]}
            ],
            "duration": 0.8,
            "time_step_policy": false,
            "reference": {"set": ["dt=0.05", "integrator=rk4"]},
            "charts": [{"kind": "error-cost", "file": "error_cost.png", "y": "reference_error", "curves": ["integrator"]}]
        }),
        &dir,
    );
    let mut results = run(&study, 2);
    assert_eq!(results.runs.len(), 6);
    assert_eq!(results.references.len(), 1, "the one distinct reference scene runs once");
    for (k, run) in results.runs.iter().enumerate() {
        let dt = run.values["dt"].as_f64().expect("dt");
        if dt == 50.0 {
            // dt = 50 on a fluid whose sound limit is ~0.7: the run's own checks stop it, at
            // load (speeds that cross the interaction range in one step) or while stepping.
            match &run.outcome {
                Outcome::Unstable { step, reason, .. } => assert!(*step >= 1 && !reason.is_empty()),
                Outcome::Failed { reason } => assert!(reason.contains("dt"), "run {k}: {reason}"),
                other => panic!("run {k} at dt = 50 should be stopped, got {other:?}"),
            }
        } else {
            assert_eq!(run.outcome, Outcome::Completed, "run {k}");
            for name in
                ["seconds", "evaluations", "atom_steps_per_second", "particle_evaluations_per_time", "energy_drift"]
            {
                assert!(metric(&results, k, name).is_finite(), "run {k}: {name}");
            }
            assert!(metric(&results, k, "reference_error") > 0.0, "run {k} is not its reference");
        }
    }
    assert_eq!(results.failed_runs, 2);
    // Cost: RK4 evaluates the forces four times a step, velocity Verlet once.
    // (one more evaluation at most, of the starting state).
    for (k, per_step) in [(0, 1.0), (3, 4.0)] {
        let extra = metric(&results, k, "evaluations") - per_step * metric(&results, k, "steps_completed");
        assert!((0.0..=1.0).contains(&extra), "run {k}: {extra} evaluations beyond {per_step} a step");
    }
    // Accuracy: a smaller step is closer to the reference.
    assert!(metric(&results, 1, "reference_error") < metric(&results, 0, "reference_error"));
    // The same numbers for one run at a time.
    assert_eq!(deterministic(&results), deterministic(&run(&study, 1)));
    let files = write_results(&mut results, &dir).expect("results written");
    for name in ["results.csv", "results.json", "error_cost.png"] {
        assert!(files.iter().any(|f| f.ends_with(name)), "{name} in {files:?}");
        assert!(std::fs::metadata(dir.join(name)).expect(name).len() > 100, "{name} is empty");
    }
    let csv = std::fs::read_to_string(dir.join("results.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 1 + 6, "header, reference, runs");
    assert!(csv.contains("unstable") || csv.contains("failed"), "the stopped run is a row");
    let pareto = &results.charts[0].pareto;
    assert!(!pareto.is_empty() && pareto.iter().all(|&i| results.runs[i].outcome.is_stable()));
}

#[test]
fn the_study_command_runs_a_sweep_from_the_command_line() {
    let dir = common::fresh_dir("study", "cli");
    let out = common::binary()
        .args(["study", "--scene", "lucy", "--set", "n=64", "--vary", "dt=0.1,0.2", "--duration", "0.4", "--jobs", "1"])
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("binary");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.join("results.json").is_file() && dir.join("error_cost.png").is_file());
    let bad = common::binary().args(["study", "--scene", "lucy", "--vary", "dt"]).arg("--out").arg(&dir).output();
    let bad = bad.expect("binary");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--vary"));
}

/// Forward, velocities reversed, back: bit for bit with the integer leapfrog, for the MD Lucy
/// fluid and (through the twin) the SPAM one; the floating-point leapfrog does not return.
#[test]
fn the_reversible_leapfrog_returns_the_start_bit_for_bit() {
    let dir = common::fresh_dir("study", "reversal");
    let study = study_of(
        serde_json::json!({
            "name": "reversal",
            "scene": "lucy",
            "set": ["n=64", "steps=400", "temperature=0.1"],
            "axes": [
                {"key": "integrator", "values": ["reversible-leapfrog", "leapfrog"]},
                {"key": "engine", "values": ["md", "spam"]}
            ],
            "experiment": {"kind": "reversal"}
        }),
        &dir,
    );
    let results = run(&study, 2);
    for (k, r) in results.runs.iter().enumerate() {
        assert_eq!(r.outcome, Outcome::Completed, "run {k}");
        let exact = metric(&results, k, "returned_exactly") == 1.0;
        let error = metric(&results, k, "return_phase_error");
        if r.values["integrator"] == "reversible-leapfrog" {
            assert!(exact && error == 0.0, "run {k} ({:?}) did not return exactly: {error}", r.values);
        } else {
            assert!(!exact && error > 0.0, "the floating-point leapfrog returned exactly: run {k}");
        }
    }
}

/// The integrator study's headline on a small grid: on the shear-wave problem (no pair
/// crosses the cutoff) velocity Verlet is second order and RK4 fourth.
#[test]
fn integrator_orders_on_the_shear_wave() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("papers/studies/integrators");
    let text = std::fs::read_to_string(folder.join("shear-wave.json")).expect("the study's spec");
    let mut spec: StudySpec = serde_json::from_str(&text).expect("a valid spec");
    spec.axes[0].values = vec!["velocity-verlet".into(), "rk4".into()];
    spec.axes[1].values = vec![0.5.into(), 0.25.into()];
    spec.reference = Some(isomorph::study::spec::Reference { set: vec!["dt=0.05".into(), "integrator=rk4".into()] });
    spec.charts.clear();
    let results = run(&Study::new(spec, &folder).expect("study"), 2);
    let order =
        |a: usize, b: usize| (metric(&results, a, "reference_error") / metric(&results, b, "reference_error")).log2();
    let (verlet, rk4) = (order(0, 1), order(2, 3));
    assert!((verlet - 2.0).abs() < 0.3, "velocity Verlet's order {verlet}");
    assert!((rk4 - 4.0).abs() < 0.3, "RK4's order {rk4}");
}

/// The stability study's headline on a small grid: for the cold Lucy fluid, velocity
/// Verlet's largest stable dt (bisection) is within 20% of its linear bound 2/omega_max from
/// the engine's own Hessian.
#[test]
fn the_cold_lucy_fluid_is_stable_up_to_the_linear_bound() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("papers/studies/stability");
    let text = std::fs::read_to_string(folder.join("lucy.json")).expect("the study's spec");
    let mut spec: StudySpec = serde_json::from_str(&text).expect("a valid spec");
    spec.axes[0].values = vec!["velocity-verlet".into()];
    spec.axes[1].values = vec![0.003.into()];
    spec.bisect = Some(isomorph::study::spec::Bisect { key: "dt".into(), low: 1.0, high: 4.0, iterations: 5 });
    spec.charts.clear();
    let results = run(&Study::new(spec, &folder).expect("study"), 1);
    let group = &results.groups[0];
    let stable = group.largest_stable.expect("dt = 1 is stable");
    let unstable = group.smallest_unstable.expect("dt = 4 is unstable");
    let bound = group.metrics["oscillation_bound"];
    for dt in [stable, unstable] {
        assert!((dt / bound - 1.0).abs() < 0.2, "stable {stable}, unstable {unstable}, bound {bound}");
    }
}

/// The predictability study's headline on a small grid (N = 396 instead of 1600, t = 100): the
/// embedded-atom twins part at the MD twin's Lyapunov rate, that rate does not depend on dt,
/// and the time they agree to 1e-8 is the round-off's start ln(1e-8/delta_0)/lambda (less a
/// prefactor), with no trend in dt.
#[test]
fn the_embedded_atom_twins_part_at_the_lyapunov_rate_whatever_the_time_step() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("papers/studies/predictability");
    let text = std::fs::read_to_string(folder.join("twins.json")).expect("the study's spec");
    let mut spec: StudySpec = serde_json::from_str(&text).expect("a valid spec");
    spec.set = vec!["n=400".into()];
    spec.axes[0].values = vec![0.04.into(), 0.02.into()];
    spec.duration = Some(100.0);
    spec.charts.clear();
    let results = run(&Study::new(spec, &folder).expect("study"), 2);
    let mut horizons = Vec::new();
    let mut exponents = Vec::new();
    for k in 0..2 {
        assert_eq!(results.runs[k].outcome, Outcome::Completed, "run {k}");
        let lambda = metric(&results, k, "lyapunov_exponent");
        let growth = metric(&results, k, "separation_growth_rate");
        assert!((growth / lambda - 1.0).abs() < 0.15, "run {k}: twins part at {growth}, lambda {lambda}");
        let start = metric(&results, k, "force_difference_t0");
        let horizon = metric(&results, k, "agreement_time_1e_8");
        let estimate = (1e-8 / start).ln() / lambda;
        assert!((0.6..1.1).contains(&(horizon / estimate)), "run {k}: horizon {horizon} against {estimate}");
        horizons.push(horizon);
        exponents.push(lambda);
    }
    assert!((exponents[1] / exponents[0] - 1.0).abs() < 0.1, "lambda against dt: {exponents:?}");
    assert!((horizons[1] / horizons[0] - 1.0).abs() < 0.2, "horizon against dt: {horizons:?}");
}
