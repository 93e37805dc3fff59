//! Two colliding streams of an ideal gas against Rankine-Hugoniot: the shocks that
//! Monaghan's artificial viscosity is for.

use crate::registry::build_engine;
use isomorph_core::run::{Flow, Simulation, run_single};
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use serde::Serialize;
use serde_json::json;

/// The two colliding streams' measurements against their Rankine-Hugoniot values.
#[derive(Clone, Debug, Serialize)]
pub struct CollidingStreams {
    /// Particles.
    pub n_particles: usize,
    /// Shock speed in the lab (the post-shock gas is at rest), fitted between half time and
    /// the end, and its analytic value.
    pub shock_speed: (f64, f64),
    /// Mean pressure within 0.7 of the shock distance from the centre, and its analytic value.
    pub pressure: (f64, f64),
    /// Mean density between 0.3 and 0.7 of the shock distance (the centre itself is
    /// "wall-heated": low density, high energy, the right pressure), and its analytic value.
    pub density: (f64, f64),
    /// The rms velocity in the pressure's window over the inflow speed (0 in the analytic
    /// state: how much the post-shock gas still rings).
    pub velocity_scatter: f64,
}

impl CollidingStreams {
    /// The largest relative error of the three.
    pub fn worst_error(&self) -> f64 {
        [self.shock_speed, self.pressure, self.density].iter().map(|(m, e)| ((m - e) / e).abs()).fold(0.0, f64::max)
    }
}

/// Two streams of the 1D ideal gas `gamma = 2`, `rho = 1` (the lattice's summed density),
/// `e = 1`, moving at `+-u` towards the middle of a periodic line of `8 L` particles
/// (they part at the ends: a rarefaction, which does not reach the shocks in the run), run
/// until the shocks are `L` spacings from the centre. `artificial` is the `model`'s
/// `artificial_viscosity` (`null`: off).
pub fn colliding_streams_run(resolution: usize, artificial: serde_json::Value) -> Result<CollidingStreams> {
    let (gamma, e1, u, h) = (2.0, 1.0, 1.5, 3.0);
    let n = 8 * resolution;
    let length = n as f64;
    // Below the artificial viscosity's limit at the inflow (0.044).
    let dt = 0.04;
    let mut model = json!({"kind": "continuum", "h": h, "eos": {"kind": "ideal-gas", "gamma": gamma}, "initial_specific_energy": e1});
    if !artificial.is_null()
        && let Some(m) = model.as_object_mut()
    {
        m.insert("artificial_viscosity".into(), artificial);
    }
    let scene = Scene::from_value(
        json!({
            "name": "colliding-streams",
            "dimension": 1,
            "lattice": {"kind": "square", "cells": [n], "number_density": 1.0, "origin": [0.0]},
            "box": {"lower": [0.0], "lengths": [length]},
            "boundaries": ["periodic"],
            "mass": 1.0,
            "engine": "spam",
            "model": model,
            "integrator": "rk4",
            "dt": dt,
            "steps": 0,
            "output": {"formats": []}
        }),
        "validation problem colliding-streams",
    )?;
    let (mut state, bx) = scene.initial_state::<1>()?;
    let centre = 0.5 * length;
    for (v, x) in state.velocities.iter_mut().zip(&state.positions) {
        v[0] = if x[0] < centre { u } else { -u };
    }
    let engine = build_engine::<1>(&scene, EngineKind::Spam, &bx)?;
    let mut sim = Simulation::new(engine, scene.integrator, state, bx);
    sim.measure()?;
    let state = &sim.state;
    // The inflow state from the lattice's own summed density.
    let rho1 = state.density[0];
    let p1 = (gamma - 1.0) * rho1 * e1;
    let c1 = (gamma * p1 / rho1).sqrt();
    let a = 0.25 * (gamma + 1.0) * u;
    let w = a + (a * a + c1 * c1).sqrt();
    let (speed, rho2, p2) = (w - u, rho1 * w / (w - u), p1 + rho1 * w * u);
    let end = resolution as f64 / speed;
    let steps = (end / dt).ceil() as u64;
    // The shock: where the density, coming in from the inflow, first exceeds the mean of the
    // two states, interpolated between particles; the mean of both sides' distances.
    let shock_distance = |state: &ParticleState<1>| -> f64 {
        let threshold = 0.5 * (rho1 + rho2);
        let mut points: Vec<(f64, f64)> =
            state.positions.iter().zip(&state.density).map(|(x, &r)| (x[0] - centre, r)).collect();
        points.sort_by(|p, q| p.0.total_cmp(&q.0));
        let mut total = 0.0;
        for side in [1.0, -1.0] {
            let mut inflow: Vec<(f64, f64)> =
                points.iter().filter(|p| side * p.0 > 0.0).map(|p| (side * p.0, p.1)).collect();
            inflow.sort_by(|p, q| q.0.total_cmp(&p.0));
            let mut previous = inflow.first().copied().unwrap_or((0.0, rho1));
            for &(d, r) in &inflow {
                if r > threshold {
                    total += if r > previous.1 { d + (previous.0 - d) * (r - threshold) / (r - previous.1) } else { d };
                    break;
                }
                previous = (d, r);
            }
        }
        0.5 * total
    };
    let half = steps / 2;
    let mut halfway = (0.0, 0.0);
    run_single(&mut sim, scene.dt, steps, |sim, info| {
        if info.k == half {
            sim.measure()?;
            halfway = (sim.state.time, shock_distance(&sim.state));
        }
        Ok(Flow::Continue)
    })?;
    sim.measure()?;
    let state = &sim.state;
    let distance = shock_distance(state);
    let measured_speed = (distance - halfway.1) / (state.time - halfway.0);
    let (mut p_sum, mut v2_sum, mut count) = (0.0, 0.0, 0usize);
    let (mut rho_sum, mut rho_count) = (0.0, 0usize);
    for ((x, v), (&rho, &e)) in
        state.positions.iter().zip(&state.velocities).zip(state.density.iter().zip(&state.specific_energy))
    {
        let d = (x[0] - centre).abs();
        if d < 0.7 * distance {
            p_sum += (gamma - 1.0) * rho * e;
            v2_sum += v[0] * v[0];
            count += 1;
            if d > 0.3 * distance {
                rho_sum += rho;
                rho_count += 1;
            }
        }
    }
    if rho_count == 0 {
        return Err(CoreError::invalid(
            "--resolution",
            format!("shocks far enough apart to hold a post-shock plateau, got {resolution}"),
        ));
    }
    Ok(CollidingStreams {
        n_particles: state.len(),
        shock_speed: (measured_speed, speed),
        pressure: (p_sum / count as f64, p2),
        density: (rho_sum / rho_count as f64, rho2),
        velocity_scatter: (v2_sum / count as f64).sqrt() / u,
    })
}

pub(super) fn colliding_streams(resolution: usize) -> Result<(f64, f64, usize)> {
    let run = colliding_streams_run(resolution, json!({"alpha": 1.0, "beta": 2.0}))?;
    Ok((1.0 + run.worst_error(), 1.0, run.n_particles))
}
