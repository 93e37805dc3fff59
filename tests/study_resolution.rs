//! The headlines of the resolution and viscous-operator studies (issue 13,
//! papers/studies/resolution and papers/studies/viscous-operators) on small grids, and the
//! term times that now cover a small MD scene's list upkeep.

// A test reports a missing metric or a wrong outcome by panicking with what it found.
#![allow(clippy::panic)]

use isomorph::study::{Outcome, Study, StudyOptions, StudyResults, StudySpec, run_study};
use std::f64::consts::PI;
use std::path::Path;

fn folder(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("papers/studies").join(name)
}

fn spec_of(study: &str, file: &str) -> StudySpec {
    let text = std::fs::read_to_string(folder(study).join(file)).expect("the study's spec");
    serde_json::from_str(&text).expect("a valid spec")
}

fn run(spec: StudySpec, study: &str) -> StudyResults {
    let study = Study::new(spec, &folder(study)).expect("a valid study");
    run_study(&study, &StudyOptions { jobs: 2 }, &|_| {}).expect("the study runs")
}

fn metric(results: &StudyResults, index: usize, name: &str) -> f64 {
    let run = &results.runs[index];
    assert_eq!(run.outcome, Outcome::Completed, "run {index} ({:?})", run.values);
    *run.metrics.get(name).unwrap_or_else(|| panic!("run {index} ({:?}) has no {name}", run.values))
}

/// The Lucy kernel's lattice sum `sum_j w(|j|)` over the unit square lattice: the summed
/// density of the study's lattice, computed here independently of the engines.
fn square_lattice_density(h: f64) -> f64 {
    let reach = h.ceil() as i64;
    let mut sum = 0.0;
    for i in -reach..=reach {
        for j in -reach..=reach {
            let x = ((i * i + j * j) as f64).sqrt() / h;
            if x < 1.0 {
                sum += 5.0 / (PI * h * h) * (1.0 + 3.0 * x) * (1.0 - x).powi(3);
            }
        }
    }
    sum
}

/// The resolution study's headline on the shear wave: the relative error of the decay rate is
/// `B(h) + A (h/L)^2`. `A` is the kernel's transform, `W(k)^2 ~ 1 - (kh)^2 <x^2>/2` with
/// `<x^2> = 10/56`, so `A = -2 pi^2 10/56 = -3.53`; `B` is the lattice sums' error, which no `L`
/// removes: several percent at h = 2 spacings, under 1% at h = 3 (talk 2.3: "h ~ 3 lattice
/// spacings, error ~ 0.2%"), where the summed density is off by the same few tenths of a
/// percent.
#[test]
fn the_shear_wave_error_is_a_lattice_floor_plus_the_kernels_h_over_l_squared() {
    let mut spec = spec_of("resolution", "shear.json");
    spec.axes[0].values = vec![2.0.into(), 3.0.into()];
    spec.axes[1].values.retain(|v| [16, 32].contains(&v["label"].as_i64().unwrap_or(0)));
    assert_eq!(spec.axes[1].values.len(), 2, "the spec has L = 16 and 32");
    spec.charts.clear();
    let results = run(spec, "resolution");
    let signed = |k: usize| {
        let (rate, expected) = (metric(&results, k, "probe_rate"), metric(&results, k, "probe_expected"));
        (rate - expected) / expected
    };
    // Runs in order (h = 2: L = 16, 32), (h = 3: L = 16, 32).
    let fit = |h: f64, first: usize| {
        let (x16, x32) = ((h / 16.0).powi(2), (h / 32.0).powi(2));
        let a = (signed(first) - signed(first + 1)) / (x16 - x32);
        (signed(first + 1) - a * x32, a)
    };
    let (floor2, _) = fit(2.0, 0);
    let (floor3, coefficient3) = fit(3.0, 2);
    let kernel = -2.0 * PI * PI * 10.0 / 56.0;
    assert!((coefficient3 / kernel - 1.0).abs() < 0.15, "A at h = 3: {coefficient3}, the kernel's {kernel}");
    assert!(floor2.abs() > 0.02, "h = 2 should leave a lattice error of several percent, got {floor2}");
    assert!(floor3.abs() < 0.01, "h = 3 should bring the lattice error under 1%, got {floor3}");
    for (k, h) in [(0, 2.0), (2, 3.0)] {
        let summed = metric(&results, k, "initial_density");
        let independent = square_lattice_density(h);
        assert!((summed / independent - 1.0).abs() < 1e-12, "h = {h}: engine {summed}, lattice sum {independent}");
        assert!(
            (metric(&results, k, "density_sum_error") - (independent - 1.0).abs()).abs() < 1e-12,
            "h = {h}: density_sum_error"
        );
    }
    let error3 = metric(&results, 2, "density_sum_error");
    assert!((0.001..0.005).contains(&error3), "the summed density's error at h = 3: {error3}");
}

/// The viscous-operator study's headline: on the periodic lattice at rest the one-pass
/// operator damps the velocity row mode at the lattice sums' rate (THEORY.md 8.6), the
/// two-pass operator not at all (`G(k) = 0` there, 8.5), whatever the viscosity (only rounding
/// in `G` is left of it: the rates at eta = 0.3 and 3 agree to ~1e-7).
#[test]
fn the_one_pass_operator_damps_the_row_mode_at_its_lattice_rate_and_the_two_pass_does_not() {
    let mut spec = spec_of("viscous-operators", "decay.json");
    spec.axes[1].values = vec![0.3.into(), 3.0.into()];
    spec.charts.clear();
    let results = run(spec, "viscous-operators");
    // (one-pass: 0.3, 3), (two-pass: 0.3, 3)
    for k in [0, 1] {
        let (rate, expected) = (metric(&results, k, "probe_rate"), metric(&results, k, "probe_expected"));
        assert!((rate / expected - 1.0).abs() < 0.02, "one-pass run {k}: decay {rate}, lattice sums {expected}");
    }
    let one_pass = metric(&results, 0, "probe_rate");
    for k in [2, 3] {
        let rate = metric(&results, k, "probe_rate");
        assert!(metric(&results, k, "probe_expected").abs() < 1e-12, "two-pass run {k}: G(k) = 0 on the row mode");
        assert!(rate.abs() < 0.01 * one_pass, "two-pass run {k} damps the row mode at {rate}");
    }
    let (low, high) = (metric(&results, 2, "probe_rate"), metric(&results, 3, "probe_rate"));
    assert!(
        ((low - high) / low).abs() < 1e-5,
        "the two-pass operator does nothing to the row mode, so a 10x viscosity should not change its rate: {low}, {high}"
    );
}

/// The row mode under the two-pass operator grows at the rate of the lattice's own `omega^2`
/// for that mode (pressure above zero makes the square lattice's shear stiffness negative):
/// here on a small lattice with a larger pressure (rho0 = 0.97, so the growth is fast).
#[test]
fn the_two_pass_row_mode_grows_at_the_lattice_sums_rate() {
    let mut spec = spec_of("viscous-operators", "growth.json");
    spec.set = vec!["lattice.cells=[8,8]".into(), "model.eos.eos.rho0=0.97".into(), "dt=0.5".into()];
    spec.axes[0].values = vec!["two-pass".into()];
    spec.axes[1].values = vec![1.0.into()];
    spec.duration = Some(200.0);
    spec.charts.clear();
    let results = run(spec, "viscous-operators");
    let (rate, expected) = (metric(&results, 0, "probe_rate"), metric(&results, 0, "probe_expected"));
    assert!(expected > 0.0, "the lattice sums should predict growth");
    assert!((rate / expected - 1.0).abs() < 0.05, "growth {rate}, lattice sums {expected}");
    assert!(metric(&results, 0, "probe_final") > 1e-3, "stopped once above 1e-3");
}

/// The run summary's term times of a small MD scene name the list upkeep and the energy
/// samples (before, both were in "other", 75-98% of a small scene's time).
#[test]
fn a_study_runs_term_times_include_list_upkeep_and_energy_samples() {
    let spec: StudySpec = serde_json::from_value(serde_json::json!({
        "name": "terms", "scene": "lucy", "set": ["n=64", "steps=50"]
    }))
    .expect("a valid spec");
    let results =
        run_study(&Study::new(spec, Path::new(".")).expect("study"), &StudyOptions { jobs: 1 }, &|_| {}).expect("runs");
    let names: Vec<&str> = results.runs[0].terms.terms.iter().map(|t| t.term.as_str()).collect();
    for name in [isomorph::study::counted::UPKEEP, isomorph::study::counted::SAMPLES, "pair forces"] {
        assert!(names.contains(&name), "{name} in {names:?}");
    }
    let text = results.runs[0].terms.to_text().expect("timed terms");
    assert!(text.contains("end of step") && text.contains("thread hand-offs"), "{text}");
}
