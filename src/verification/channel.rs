//! The channel problems: a hydrostatic column, and the steady states of Couette flow and of
//! conduction between image-particle walls.

use super::WIDTH;
use crate::registry::build_engine;
use isomorph_core::run::{Flow, Simulation, run_single};
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use serde_json::json;
use std::f64::consts::PI;

pub(super) fn hydrostatic(resolution: usize) -> Result<(f64, f64, usize)> {
    let (g, h) = (0.002, 3.0);
    let height = resolution as f64;
    let scene = Scene::from_value(
        json!({
            "name": "hydrostatic",
            "dimension": 2,
            "lattice": {"kind": "square", "cells": [WIDTH, resolution], "number_density": 1.0, "origin": [0.0, 0.0]},
            "box": {"lower": [0.0, 0.0], "lengths": [WIDTH as f64, height]},
            "boundaries": ["periodic", "reflecting"],
            "mass": 1.0,
            "engine": "spam",
            "model": {"kind": "continuum", "h": h,
                "eos": {"kind": "barotropic", "eos": {"kind": "cubic", "rho0": 1.0}, "c_v": 1.0},
                "gravity": [0.0, -g], "damping": {"time": 10.0}, "initial_temperature": 1.0},
            "integrator": "velocity-verlet",
            "dt": 0.2,
            "steps": 0,
            "output": {"formats": []}
        }),
        "validation problem hydrostatic",
    )?;
    let (state, bx) = scene.initial_state::<2>()?;
    let engine = build_engine::<2>(&scene, EngineKind::Spam, &bx)?;
    let mut sim = Simulation::new(engine, scene.integrator, state, bx);
    // Settle under damping for many sound-crossing and damping times.
    let settle = (20.0 * (height + 10.0 * 10.0) / scene.dt).ceil() as u64;
    run_single(&mut sim, scene.dt, settle, |_, _| Ok(Flow::Continue))?;
    sim.measure()?;
    let state = &sim.state;
    // Interior particles, more than h + 1 from either wall: least-squares slope of rho(y).
    let interior: Vec<(f64, f64)> = state
        .positions
        .iter()
        .zip(&state.density)
        .filter(|(x, _)| x[1] > h + 1.0 && x[1] < height - h - 1.0)
        .map(|(x, &rho)| (x[1], rho))
        .collect();
    if interior.len() < 2 * WIDTH {
        return Err(CoreError::invalid(
            "--resolution",
            format!("a column tall enough for an interior beyond h + 1 from both walls, got {resolution}"),
        ));
    }
    let n = interior.len() as f64;
    let (my, mr) = (interior.iter().map(|p| p.0).sum::<f64>() / n, interior.iter().map(|p| p.1).sum::<f64>() / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (y, r) in &interior {
        sxy += (y - my) * (r - mr);
        sxx += (y - my) * (y - my);
    }
    let measured = sxy / sxx;
    // dP/dy = -rho g with P = rho^3 - rho^2: drho/dy = -rho g/(3 rho^2 - 2 rho) = -g/(3 rho - 2).
    let expected = -g / (3.0 * mr - 2.0);
    Ok((measured, expected, state.len()))
}

/// A channel of `resolution` rows between image walls at y = 0 and y = L, periodic in x,
/// run from rest to a steady state (six e-folding times of its slowest mode, `L^2/(pi^2 D)`),
/// then the least-squares line through `(y_i, f_i)` of every particle, evaluated at the
/// two walls: returns `f(L) - f(0)` of the line.
pub(super) fn channel_difference(
    name: &str,
    resolution: usize,
    walls: serde_json::Value,
    extra: serde_json::Value,
    diffusivity: f64,
    field: fn(&ParticleState<2>, usize) -> f64,
) -> Result<(f64, usize)> {
    let height = resolution as f64;
    let mut model = json!({"kind": "continuum", "h": 3.0,
        "eos": {"kind": "barotropic", "eos": {"kind": "cubic", "rho0": 1.0}, "c_v": 1.0},
        "walls": walls, "initial_temperature": 1.0});
    if let (Some(m), Some(e)) = (model.as_object_mut(), extra.as_object()) {
        for (k, v) in e {
            m.insert(k.clone(), v.clone());
        }
    }
    let scene = Scene::from_value(
        json!({
            "name": name,
            "dimension": 2,
            "lattice": {"kind": "square", "cells": [WIDTH, resolution], "number_density": 1.0, "origin": [0.0, 0.0]},
            "box": {"lower": [0.0, 0.0], "lengths": [WIDTH as f64, height]},
            "boundaries": ["periodic", "reflecting"],
            "mass": 1.0,
            "engine": "spam",
            "model": model,
            "integrator": "rk4",
            "dt": 0.2,
            "steps": 0,
            "output": {"formats": []}
        }),
        &format!("validation problem {name}"),
    )?;
    let (state, bx) = scene.initial_state::<2>()?;
    let engine = build_engine::<2>(&scene, EngineKind::Spam, &bx)?;
    let mut sim = Simulation::new(engine, scene.integrator, state, bx);
    let steps = (6.0 * height * height / (PI * PI * diffusivity) / scene.dt).ceil() as u64;
    run_single(&mut sim, scene.dt, steps, |_, _| Ok(Flow::Continue))?;
    let state = &sim.state;
    let n = state.len() as f64;
    let ys: Vec<f64> = state.positions.iter().map(|x| x[1]).collect();
    let fs: Vec<f64> = (0..state.len()).map(|i| field(state, i)).collect();
    let (my, mf) = (ys.iter().sum::<f64>() / n, fs.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (y, f) in ys.iter().zip(&fs) {
        sxy += (y - my) * (f - mf);
        sxx += (y - my) * (y - my);
    }
    Ok((sxy / sxx * height, state.len()))
}

pub(super) fn couette(resolution: usize) -> Result<(f64, f64, usize)> {
    let u = 0.01;
    let walls = json!({"axis": 1, "lower": {"velocity": [0.0, 0.0]}, "upper": {"velocity": [u, 0.0]}});
    let (measured, n) = channel_difference(
        "couette",
        resolution,
        walls,
        // The two-pass operator lets the lattice's row mode grow in shear (module docs).
        json!({"viscosity": {"shear": 1.0, "operator": "one-pass"}}),
        1.0,
        |s, i| s.velocities[i][0],
    )?;
    Ok((measured, u, n))
}

pub(super) fn steady_conduction(resolution: usize) -> Result<(f64, f64, usize)> {
    let (t_lo, t_hi) = (1.1, 0.9);
    let walls = json!({"axis": 1, "lower": {"temperature": t_lo}, "upper": {"temperature": t_hi}});
    // With c_v = 1 and a uniform density at rest, e - e_baro(rho) is the temperature.
    let (measured, n) = channel_difference(
        "steady-conduction",
        resolution,
        walls,
        json!({"conduction": {"kappa": 1.0}}),
        1.0,
        |s, i| s.specific_energy[i] - 0.5 * (s.density[i] - 1.0) * (s.density[i] - 1.0),
    )?;
    Ok((measured, t_hi - t_lo, n))
}
