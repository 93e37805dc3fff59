//! The wave problems on a periodic strip: sound speeds, the decay of a shear wave and of a
//! temperature profile. Each perturbation is one Fourier mode of the lattice, so the discrete
//! dynamics keeps it a single mode; its amplitude is measured by projection on the mode.

use super::WIDTH;
use crate::registry::build_engine;
use isomorph_core::run::{Flow, Simulation, run_single};
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use serde_json::json;
use std::f64::consts::PI;

/// A periodic strip of a `square` or `triangular` lattice at number density 1, `cells` per axis, with `model`, run by RK4.
pub(super) fn strip_scene(
    name: &str,
    lattice: &str,
    cells: [usize; 2],
    model: serde_json::Value,
    dt: f64,
) -> Result<Scene> {
    Scene::from_value(
        json!({
            "name": name,
            "dimension": 2,
            "lattice": {"kind": lattice, "cells": cells, "number_density": 1.0},
            "boundaries": ["periodic", "periodic"],
            "mass": 1.0,
            "engine": "spam",
            "model": model,
            "integrator": "rk4",
            "dt": dt,
            "steps": 0,
            "output": {"formats": []}
        }),
        &format!("validation problem {name}"),
    )
}

/// A running problem: the simulation, its time step, and the mode's wave number.
pub(super) struct Setup {
    pub(super) sim: Simulation<2>,
    pub(super) dt: f64,
    pub(super) k: f64,
    /// `sin(k s_i)` of each particle's initial coordinate along the wave vector.
    pub(super) mode: Vec<f64>,
    pub(super) mean_density: f64,
}

impl Setup {
    pub(super) fn new(
        name: &str,
        lattice: &str,
        along_x: bool,
        resolution: usize,
        model: serde_json::Value,
        dt: f64,
    ) -> Result<Self> {
        let cells = if along_x { [resolution, WIDTH] } else { [WIDTH, resolution] };
        let scene = strip_scene(name, lattice, cells, model, dt)?;
        let (state, bx) = scene.initial_state::<2>()?;
        let engine = build_engine::<2>(&scene, EngineKind::Spam, &bx)?;
        let axis = if along_x { 0 } else { 1 };
        let k = 2.0 * PI / bx.lengths()[axis];
        let mut sim = Simulation::new(engine, scene.integrator, state, bx);
        // Evaluate once: densities, and the model's initial specific energy.
        sim.measure()?;
        let state = &sim.state;
        let mode = state.positions.iter().map(|x| (k * x[axis]).sin()).collect();
        let mean_density = state.density.iter().sum::<f64>() / state.len() as f64;
        Ok(Self { sim, dt: scene.dt, k, mode, mean_density })
    }
}

/// `sum f_i m_i / sum m_i^2` of a mode `m`.
pub(super) fn project(mode: &[f64], f: impl Fn(usize) -> f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (i, s) in mode.iter().enumerate() {
        num += f(i) * s;
        den += s * s;
    }
    num / den
}

/// The wave speed of a standing wave `v = A sin(k x) cos(w t)` started from rest density:
/// zero crossings of the projected velocity at `t_n = (n + 1/2) pi/w`, fitted over two periods.
pub(super) fn standing_wave_speed(setup: &mut Setup, expected_speed: f64, amplitude: f64) -> Result<f64> {
    for (v, s) in setup.sim.state.velocities.iter_mut().zip(&setup.mode) {
        v[0] = amplitude * s;
    }
    setup.sim.reset();
    let period = 2.0 * PI / (setup.k * expected_speed);
    let steps = (2.1 * period / setup.dt).ceil() as u64;
    let dt = setup.dt;
    let mode = &setup.mode;
    let mut crossings = Vec::new();
    let mut previous = project(mode, |i| setup.sim.state.velocities[i][0]);
    run_single(&mut setup.sim, dt, steps, |sim, _| {
        let a = project(mode, |i| sim.state.velocities[i][0]);
        if a.signum() != previous.signum() {
            // Linear interpolation of the crossing within the step.
            let t0 = sim.state.time - dt;
            crossings.push(t0 + dt * previous / (previous - a));
        }
        previous = a;
        Ok(Flow::Continue)
    })?;
    if crossings.len() < 2 {
        return Err(CoreError::invalid(
            "validation",
            format!("at least two zero crossings of the wave, saw {}", crossings.len()),
        ));
    }
    // Least-squares slope of t_n against n is pi/w.
    let n = crossings.len() as f64;
    let mean_n = (n - 1.0) / 2.0;
    let mean_t = crossings.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, t) in crossings.iter().enumerate() {
        let dx = k as f64 - mean_n;
        sxy += dx * (t - mean_t);
        sxx += dx * dx;
    }
    let omega = PI / (sxy / sxx);
    Ok(omega / setup.k)
}

/// The decay rate of a mode amplitude sampled each step over one expected e-folding time:
/// minus the least-squares slope of `ln a(t)`.
pub(super) fn decay_rate(
    setup: &mut Setup,
    expected_rate: f64,
    amplitude: impl Fn(&[f64], &ParticleState<2>) -> f64,
) -> Result<f64> {
    let steps = (1.0 / (expected_rate * setup.dt)).ceil() as u64;
    let mode = &setup.mode;
    let mut samples = vec![(setup.sim.state.time, amplitude(mode, &setup.sim.state))];
    run_single(&mut setup.sim, setup.dt, steps, |sim, _| {
        samples.push((sim.state.time, amplitude(mode, &sim.state)));
        Ok(Flow::Continue)
    })?;
    if samples.iter().any(|(_, a)| !(a.is_finite() && *a > 0.0)) {
        return Err(CoreError::invalid("validation", "a mode amplitude that stays positive while it decays"));
    }
    let n = samples.len() as f64;
    let mean_t = samples.iter().map(|s| s.0).sum::<f64>() / n;
    let mean_l = samples.iter().map(|s| s.1.ln()).sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (t, a) in &samples {
        sxy += (t - mean_t) * (a.ln() - mean_l);
        sxx += (t - mean_t) * (t - mean_t);
    }
    Ok(-sxy / sxx)
}

pub(super) fn sound_ideal_gas(resolution: usize) -> Result<(f64, f64, usize)> {
    let (gamma, e0) = (2.0, 1.0);
    let model = json!({"kind": "continuum", "h": 3.0, "eos": {"kind": "ideal-gas", "gamma": gamma}, "initial_specific_energy": e0});
    let mut setup = Setup::new("sound-ideal-gas", "triangular", true, resolution, model, 0.1)?;
    let rho = setup.mean_density;
    let pressure = (gamma - 1.0) * rho * e0;
    let expected = (gamma * pressure / rho).sqrt();
    let measured = standing_wave_speed(&mut setup, expected, 1e-4 * expected)?;
    Ok((measured, expected, setup.sim.state.len()))
}

pub(super) fn sound_barotropic(resolution: usize) -> Result<(f64, f64, usize)> {
    let rho0 = 1.0;
    let model = json!({"kind": "barotropic", "h": 3.0, "eos": {"kind": "cubic", "rho0": rho0}});
    let mut setup = Setup::new("sound-barotropic", "square", true, resolution, model, 0.1)?;
    let rho = setup.mean_density;
    // P = rho^3 - rho0 rho^2, dP/drho = 3 rho^2 - 2 rho0 rho.
    let expected = (3.0 * rho * rho - 2.0 * rho0 * rho).sqrt();
    let measured = standing_wave_speed(&mut setup, expected, 1e-4 * expected)?;
    Ok((measured, expected, setup.sim.state.len()))
}

pub(super) fn shear_wave(resolution: usize) -> Result<(f64, f64, usize)> {
    let eta = 1.0;
    let model = json!({"kind": "continuum", "h": 3.0,
        "eos": {"kind": "barotropic", "eos": {"kind": "cubic", "rho0": 1.0}, "c_v": 1.0},
        "viscosity": {"shear": eta, "bulk": 0.0}, "initial_temperature": 1.0});
    let mut setup = Setup::new("shear-wave", "square", false, resolution, model, 0.2)?;
    let amplitude = 1e-3;
    for (v, s) in setup.sim.state.velocities.iter_mut().zip(&setup.mode) {
        v[0] = amplitude * s;
    }
    setup.sim.reset();
    let expected = eta / setup.mean_density * setup.k * setup.k;
    let measured = decay_rate(&mut setup, expected, |m, s| project(m, |i| s.velocities[i][0]))?;
    Ok((measured, expected, setup.sim.state.len()))
}

pub(super) fn heat_conduction(resolution: usize) -> Result<(f64, f64, usize)> {
    let (kappa, c_v) = (1.0, 1.0);
    let model = json!({"kind": "continuum", "h": 3.0,
        "eos": {"kind": "barotropic", "eos": {"kind": "cubic", "rho0": 1.0}, "c_v": c_v},
        "conduction": {"kappa": kappa}, "initial_temperature": 1.0});
    let mut setup = Setup::new("heat-conduction", "square", true, resolution, model, 0.25)?;
    // T = 1 + A sin(k x): the caloric fluid's pressure does not depend on T, so it stays at rest.
    let amplitude = 0.01;
    for (e, s) in setup.sim.state.specific_energy.iter_mut().zip(&setup.mode) {
        *e += c_v * amplitude * s;
    }
    setup.sim.reset();
    let expected = kappa * setup.k * setup.k / (setup.mean_density * c_v);
    // The mode of e is the mode of c_v T (the density, hence e_baro, is uniform at rest).
    let measured = decay_rate(&mut setup, expected, |m, s| project(m, |i| s.specific_energy[i]))?;
    Ok((measured, expected, setup.sim.state.len()))
}

/// The standing-wave speed of a SPAM `model` on the validation strip at `resolution`, with
/// `expected_speed` setting the run length and amplitude (for exploring other models).
pub fn measure_sound_speed(
    model: serde_json::Value,
    lattice: &str,
    resolution: usize,
    expected_speed: f64,
    dt: f64,
) -> Result<f64> {
    let mut setup = Setup::new("sound", lattice, true, resolution, model, dt)?;
    standing_wave_speed(&mut setup, expected_speed, 1e-4 * expected_speed)
}
