//! Energy conservation of the continuum engine where it is hardest: velocity Verlet with
//! rates that depend on the velocities (the energy equation), and a liquid falling onto a
//! floor of image particles. With the energy equation on (here a little viscosity), a
//! free-slip image floor makes reals and images one mirror-symmetric fluid, so the drift
//! falls as dt^2; a no-slip floor does work on the fluid that nothing pays for, and the drift
//! does not fall with dt at all.

use isomorph::core::scene::Scene;
use isomorph::run::run_scene;
use serde_json::json;
use std::path::Path;

/// Largest |E(t) - E(0)| of a 60-time-unit run of `scene` at `dt`.
fn drift(scene: &serde_json::Value, dt: f64, name: &str) -> f64 {
    let mut value = scene.clone();
    value["dt"] = json!(dt);
    value["steps"] = json!((60.0 / dt).round() as u64);
    let scene = Scene::from_value(value, name).expect("scene");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("walls-energy").join(format!("{name}-{dt}"));
    let summary = run_scene(&scene, &out, &mut |_| {}).expect("run");
    let e0 = summary.thermo[0].total;
    summary.thermo.iter().map(|t| (t.total - e0).abs()).fold(0.0, f64::max)
}

fn falling_block(walls: serde_json::Value, viscosity: serde_json::Value) -> serde_json::Value {
    json!({
        "dimension": 2,
        "lattice": {"kind": "square", "cells": [12, 10], "origin": [0.0, 3.0]},
        "box": {"lower": [0, 0], "lengths": [12, 30]},
        "boundaries": ["periodic", "reflecting-lower"],
        "temperature": 0.01,
        "engine": "spam",
        "model": {"kind": "continuum", "h": 3.0,
                  "eos": {"kind": "barotropic", "eos": {"kind": "cubic", "rho0": 1.0}, "c_v": 1.0},
                  "viscosity": viscosity,
                  "gravity": [0, -0.01], "walls": walls, "initial_temperature": 0.0},
        "integrator": "velocity-verlet",
        "output": {"formats": [], "thermo_every": 10, "max_relative_energy_drift": 1.0}
    })
}

#[test]
fn a_viscous_liquid_falling_on_a_slip_image_floor_conserves_energy_to_second_order() {
    let scene = falling_block(json!({"axis": 1, "lower": {"slip": true}}), json!({"shear": 0.01}));
    let drifts: Vec<f64> = [0.1, 0.05, 0.025].iter().map(|&dt| drift(&scene, dt, "slip")).collect();
    // The block's kinetic energy at the floor is about 4; the total about 10.
    assert!(drifts[2] < 1e-3, "drift {drifts:?}");
    for pair in drifts.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(ratio > 3.0, "halving dt should cut the drift about 4x (or more), got {ratio} from {drifts:?}");
    }
}

#[test]
fn a_no_slip_image_floor_does_work_on_a_liquid_with_an_energy_equation() {
    let scene = falling_block(json!({"axis": 1, "lower": {}}), json!({"shear": 0.01}));
    let coarse = drift(&scene, 0.1, "no-slip");
    let fine = drift(&scene, 0.025, "no-slip");
    // Not an integration error: the images' reversed tangential velocity feeds the energy
    // equation work that no real particle pays for.
    assert!(coarse > 0.05 && fine > 0.05, "drifts {coarse}, {fine}");
    assert!((coarse / fine - 1.0).abs() < 0.5, "the drift should not fall with dt: {coarse}, {fine}");
}

#[test]
fn an_inviscid_liquid_with_inert_heat_conserves_energy_on_either_floor() {
    // No viscosity: heat is inert, e follows the density and the energy is the barotropic
    // Hamiltonian, which image velocities do not enter. What is left is the hard reflection
    // of the few particles that reach the floor under gravity (first order in dt per event).
    for walls in [json!({"axis": 1, "lower": {"slip": true}}), json!({"axis": 1, "lower": {}})] {
        let scene = falling_block(walls.clone(), serde_json::Value::Null);
        let coarse = drift(&scene, 0.1, "inert");
        let fine = drift(&scene, 0.025, "inert");
        assert!(coarse < 3e-3 && fine < coarse / 4.0, "{walls}: drifts {coarse}, {fine}");
    }
}

#[test]
fn velocity_verlet_is_second_order_for_the_energy_equation() {
    // An ideal gas expanding in a periodic box: the energy rates depend on the velocities,
    // which velocity Verlet predicts at the end of the step (without the prediction the
    // drift is first order: 1.2, 0.60, 0.30).
    let scene = json!({
        "dimension": 2,
        "lattice": {"kind": "square", "cells": [12, 10], "origin": [0.0, 0.5]},
        "box": {"lower": [0, 0], "lengths": [12, 30]},
        "temperature": 0.05,
        "engine": "spam",
        "model": {"kind": "continuum", "h": 3.0, "eos": {"kind": "ideal-gas", "gamma": 2.0},
                  "viscosity": {"shear": 0.05}, "initial_temperature": 0.3},
        "integrator": "velocity-verlet",
        "output": {"formats": [], "thermo_every": 10, "max_relative_energy_drift": 1.0}
    });
    let drifts: Vec<f64> = [0.1, 0.05, 0.025].iter().map(|&dt| drift(&scene, dt, "gas")).collect();
    assert!(drifts[0] < 0.05, "drift {drifts:?} (total energy about 40)");
    for pair in drifts.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(ratio > 3.0, "halving dt should cut the drift about 4x, got {ratio} from {drifts:?}");
    }
}
