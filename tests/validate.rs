//! `isomorph validate`: every built-in problem passes its tolerance at its default
//! resolution, and the error falls with resolution.

use isomorph::verification::{PROBLEMS, colliding_streams_run, problem, run_problem};
use serde_json::json;

#[test]
fn every_problem_passes_at_its_default_resolution() {
    for p in PROBLEMS {
        let v = run_problem(p, None).expect("problem runs");
        println!("{}", v.to_text());
        assert!(v.passed, "{}", v.to_text());
        assert!(v.relative_error <= p.tolerance);
    }
}

#[test]
fn errors_fall_with_resolution() {
    for name in ["sound-ideal-gas", "sound-barotropic", "shear-wave", "heat-conduction"] {
        let p = problem(name).expect("known problem");
        let coarse = run_problem(p, Some(24)).expect("coarse");
        let fine = run_problem(p, Some(48)).expect("fine");
        println!("{}\n{}", coarse.to_text(), fine.to_text());
        assert!(
            fine.relative_error < 0.5 * coarse.relative_error,
            "{name}: {} then {}",
            coarse.relative_error,
            fine.relative_error
        );
    }
    // Steady conduction between image walls: the wall-temperature error falls as 1/L.
    let p = problem("steady-conduction").expect("known problem");
    let coarse = run_problem(p, Some(16)).expect("coarse");
    let fine = run_problem(p, Some(32)).expect("fine");
    println!("{}\n{}", coarse.to_text(), fine.to_text());
    assert!(fine.relative_error < 0.6 * coarse.relative_error);
}

#[test]
fn couette_holds_the_linear_profile_at_every_resolution() {
    // The linear profile is an exact steady state of the discrete equations (module docs), so
    // there is no truncation error to fall with L; what is tested is that the one-pass
    // operator keeps the flow on it at every resolution, far inside the tolerance.
    let p = problem("couette").expect("known problem");
    for resolution in [16, 32] {
        let v = run_problem(p, Some(resolution)).expect("couette");
        println!("{}", v.to_text());
        assert!(v.relative_error < 0.005, "{}", v.to_text());
    }
}

#[test]
fn artificial_viscosity_turns_colliding_streams_into_rankine_hugoniot_shocks() {
    let with = colliding_streams_run(24, json!({"alpha": 1.0, "beta": 2.0})).expect("with artificial viscosity");
    let without = colliding_streams_run(24, serde_json::Value::Null).expect("without");
    println!("with: {with:?}\nwithout: {without:?}");
    for (name, (measured, expected)) in
        [("shock speed", with.shock_speed), ("pressure", with.pressure), ("density", with.density)]
    {
        assert!(((measured - expected) / expected).abs() < 0.02, "{name}: {measured} against {expected}");
    }
    // The post-shock gas is at rest with it, and still rings (the streams interpenetrate and
    // bounce) without it.
    assert!(with.velocity_scatter < 0.01, "with: rms velocity {} u", with.velocity_scatter);
    assert!(without.velocity_scatter > 0.2, "without: rms velocity {} u", without.velocity_scatter);
    assert!(without.worst_error() > 0.05, "without: worst error {}", without.worst_error());
}
