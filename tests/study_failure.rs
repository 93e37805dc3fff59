//! Where smooth particles fail (issue 13): the tensile instability's measured growth against
//! its linear theory (the chain in closed form, `isomorph::study::tensile`, and the lattice
//! sums), the core potential as its cure, and pairing. Quick versions of the studies in
//! `papers/studies/tensile/` and `papers/studies/pairing/`.

// A test reports a missing metric or a wrong outcome by panicking with what it found.
#![allow(clippy::panic)]

use isomorph::study::tensile::Chain;
use isomorph::study::{Outcome, RunRecord, Study, StudyOptions, StudyResults, run_study};
use std::path::Path;

fn papers(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("papers/studies").join(name)
}

/// The study of `spec` with `set` overrides applied to its JSON (top-level fields replaced).
fn study(spec: &Path, replace: serde_json::Value) -> Study {
    let text = std::fs::read_to_string(spec).expect("spec");
    let mut value: serde_json::Value = serde_json::from_str(&text).expect("spec JSON");
    if let (Some(map), Some(extra)) = (value.as_object_mut(), replace.as_object()) {
        for (k, v) in extra {
            map.insert(k.clone(), v.clone());
        }
    }
    let dir = spec.parent().expect("folder");
    Study::from_json(&value.to_string(), dir, &spec.display().to_string()).expect("a valid study")
}

fn run(study: &Study) -> StudyResults {
    run_study(study, &StudyOptions { jobs: 2 }, &|_| {}).expect("the study runs")
}

fn metric(run: &RunRecord, name: &str) -> f64 {
    *run.metrics.get(name).unwrap_or_else(|| panic!("run {} ({:?}) has no {name}", run.index, run.values))
}

fn value(run: &RunRecord, name: &str) -> f64 {
    run.values.get(name).and_then(serde_json::Value::as_f64).unwrap_or_else(|| panic!("no axis {name}"))
}

fn label(run: &RunRecord, name: &str) -> String {
    run.values.get(name).and_then(|v| v.as_str()).unwrap_or_default().to_string()
}

/// Growth rates below this are the rounding of a zero mode (`sqrt` of `-1e-46`, say).
const ROUNDING: f64 = 1e-6;

/// A run with a growing mode grew by a rate within `tolerance` of `predicted`; a run without
/// one ended at the amplitude it was seeded with.
fn assert_growth(run: &RunRecord, predicted: f64, tolerance: f64) {
    assert_eq!(run.outcome, Outcome::Completed, "{:?}", run.values);
    if predicted > ROUNDING {
        let measured = metric(run, "probe_rate");
        assert!(
            (measured - predicted).abs() <= tolerance * predicted,
            "{:?}: measured growth {measured}, predicted {predicted}",
            run.values
        );
    } else {
        let (first, last) = (metric(run, "probe_initial"), metric(run, "probe_final"));
        assert!(last < 2.0 * first, "{:?}: a stable lattice's perturbation grew from {first} to {last}", run.values);
    }
}

#[test]
fn a_chain_in_tension_grows_at_the_closed_form_rate_and_the_core_cures_it() {
    let results = run(&study(&papers("tensile/chain.json"), serde_json::json!({"charts": []})));
    assert_eq!(results.runs.len(), 28);
    let mut unstable_in_tension = 0;
    for r in &results.runs {
        let (h, rho0) = (value(r, "h"), value(r, "rho0"));
        let core = (label(r, "core") == "core").then_some((0.05, 1.5));
        let chain = Chain::new(1.0, 1.0, h, core).expect("chain");
        let rho = chain.density();
        assert!((rho - metric(r, "lattice_density")).abs() < 1e-12, "the closed-form density");
        // The cubic fluid: p = P/rho^2 = rho - rho0, dp/drho = 1.
        let p = rho - rho0;
        let (closed_form, k) = chain.fastest_growth(64, p, 1.0);
        let sums = metric(r, "lattice_growth");
        assert!((closed_form - sums).abs() <= 1e-9 * sums.max(1e-3), "{:?}: {closed_form} against {sums}", r.values);
        assert_growth(r, closed_form, 0.08);
        if core.is_none() {
            // Compression is stable at both h, tension unstable. At the zone boundary the sines
            // vanish and, with h < 3a, Swegle's criterion is exact: omega^2 = 8 m p w''(a).
            // The fastest mode need not be there (at h = 2.5 the second neighbours' w'' > 0 and
            // the stabilising dp/drho term move it as far in as 0.625 pi/a at rho0 = 1.5).
            assert_eq!(closed_form > ROUNDING, p < 0.0, "{:?}", r.values);
            let zone = chain.omega2(std::f64::consts::PI, p, 1.0);
            if let Some(nearest) = chain.zone_boundary_nearest(p) {
                assert!((zone - nearest).abs() < 1e-12, "{:?}: {zone} against {nearest}", r.values);
                let (_, _, w2) = isomorph::study::tensile::lucy_1d(1.0, h);
                assert_eq!(zone < 0.0, p * w2 < 0.0, "{:?}: Swegle's criterion", r.values);
            }
            if p < 0.0 {
                unstable_in_tension += 1;
                assert!(k.is_some(), "{:?}: a growing mode", r.values);
                assert!(zone < 0.0, "{:?}: the zone-boundary mode grows too", r.values);
            }
        } else if rho0 <= 1.2 {
            assert!(
                closed_form < ROUNDING,
                "{:?}: the core should stabilise the chain, growth {closed_form}",
                r.values
            );
        }
    }
    assert_eq!(unstable_in_tension, 8);
}

#[test]
fn a_triangular_lattice_in_tension_grows_at_the_lattice_sums_rate_and_not_with_a_core() {
    let spec = study(
        &papers("tensile/lattice.json"),
        serde_json::json!({
            "axes": [
                {"name": "core", "values": [{"label": "none"}, {"label": "core", "model.core": {"eps": 0.05, "sigma": 1.3}}]},
                {"key": "model.eos.rho0", "name": "rho0", "values": [1.2]}
            ],
            "duration": 60,
            "charts": []
        }),
    );
    let results = run(&spec);
    let [bare, cured] = [&results.runs[0], &results.runs[1]];
    let predicted = metric(bare, "lattice_growth");
    assert!(predicted > 0.2, "tension should be unstable, got growth {predicted}");
    assert_growth(bare, predicted, 0.08);
    let left = metric(cured, "lattice_growth");
    assert!(left < ROUNDING, "the core's stiffness should stabilise every mode, growth {left}");
    assert_growth(cured, 0.0, 0.0);
}

#[test]
fn pairs_form_where_the_lattice_is_unstable_and_not_with_a_core() {
    let spec = study(
        &papers("pairing/pairing.json"),
        serde_json::json!({
            "axes": [
                {"name": "core", "values": [{"label": "none"}, {"label": "core", "model.core": {"eps": 0.05, "sigma": 1.0}}]},
                {"key": "model.h", "name": "h", "values": [2.5, 4]}
            ],
            "set": ["temperature=0.001"],
            "duration": 60,
            "charts": []
        }),
    );
    let results = run(&spec);
    for r in &results.runs {
        assert_eq!(r.outcome, Outcome::Completed, "{:?}", r.values);
        let (paired, growth) = (metric(r, "paired_fraction"), metric(r, "lattice_growth"));
        let cored = label(r, "core") == "core";
        match (cored, growth > ROUNDING) {
            (false, true) => assert!(paired > 0.05, "{:?}: unstable lattice, paired {paired}", r.values),
            (false, false) | (true, _) => assert_eq!(paired, 0.0, "{:?}: growth {growth}", r.values),
        }
    }
    let h4 = |core: &str| results.runs.iter().find(|r| label(r, "core") == core && value(r, "h") == 4.0);
    let (bare, cured) = (h4("none").expect("h = 4"), h4("core").expect("h = 4 with core"));
    assert!(metric(bare, "lattice_growth") > ROUNDING, "h = 4 is linearly unstable");
    assert!(metric(cured, "nearest_neighbour") > metric(bare, "nearest_neighbour"));
}
