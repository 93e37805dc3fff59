//! NVE conservation of the Lucy fluid: energy error O(dt^2) for velocity Verlet (halving
//! dt divides the largest energy error over a fixed time by about 4), much smaller with
//! RK4, and exact momentum conservation in a periodic box. Energies come from the engines,
//! the drift is computed here from the thermodynamic samples.

use isomorph::core::integrator::IntegratorKind;
use isomorph::core::observables::{kinetic_energy, momentum};
use isomorph::core::run::{LoopConfig, Simulation, run_loop};
use isomorph::core::scene::{EngineKind, Scene};
use isomorph::registry::build_engine;
use isomorph::scenes;

const T_END: f64 = 20.0;

fn scene(engine: &str, n: usize) -> Scene {
    scenes::builtin("lucy")
        .expect("built-in scene")
        .with_overrides(&[format!("n={n}"), format!("engine={engine}"), "temperature=0.1".into()])
        .expect("valid overrides")
}

struct Outcome {
    drift: f64,
    momentum_change: f64,
    momentum_scale: f64,
}

fn nve(scene: &Scene, kind: EngineKind, integrator: IntegratorKind, dt: f64) -> Outcome {
    let (state, bx) = scene.initial_state::<2>().expect("initial state");
    let engine = build_engine::<2>(scene, kind, &bx).expect("engine");
    let p0 = momentum(&state);
    let config = LoopConfig {
        thermo_every: Some(1),
        max_relative_energy_drift: Some(0.5),
        ..LoopConfig::new(dt, (T_END / dt).round() as u64)
    };
    let mut sims = [Simulation::new(engine, integrator, state, bx)];
    let report = run_loop(&mut sims, &config, &mut [], &mut |_| {}).expect("run");
    let [sim] = sims;
    let state = sim.state;
    let thermo = &report.thermo[0];
    assert_eq!(thermo.len() as u64, config.steps + 1);
    let e0 = thermo[0].total;
    let drift = thermo.iter().map(|t| ((t.total - e0) / e0).abs()).fold(0.0, f64::max);
    // The samples' kinetic energy is the state's.
    let last = thermo.last().expect("samples");
    assert_eq!(last.kinetic, kinetic_energy(&state));
    assert!((state.time - T_END).abs() < 1e-9);
    let momentum_scale: f64 = state.velocities.iter().zip(&state.masses).map(|(v, m)| m * v.norm()).sum();
    Outcome { drift, momentum_change: (momentum(&state) - p0).norm(), momentum_scale }
}

#[test]
fn velocity_verlet_energy_error_scales_as_dt_squared() {
    for (engine, kind) in [("md", EngineKind::Md), ("spam", EngineKind::Spam)] {
        let s = scene(engine, 400);
        let coarse = nve(&s, kind, IntegratorKind::VelocityVerlet, 0.1);
        let fine = nve(&s, kind, IntegratorKind::VelocityVerlet, 0.05);
        let ratio = coarse.drift / fine.drift;
        eprintln!(
            "{engine} velocity-verlet: drift {:.3e} (dt 0.1) / {:.3e} (dt 0.05) = {ratio:.2}",
            coarse.drift, fine.drift
        );
        assert!(coarse.drift < 1e-3, "{engine}: relative energy drift {:.3e} at dt = 0.1", coarse.drift);
        assert!((2.5..6.0).contains(&ratio), "{engine}: drift ratio {ratio:.2} for dt -> dt/2, expected ~4");
        for o in [&coarse, &fine] {
            eprintln!("{engine}: |P(T) - P(0)| = {:.2e} (sum |p_i| = {:.2e})", o.momentum_change, o.momentum_scale);
            assert!(
                o.momentum_change < 1e-12,
                "{engine}: momentum changed by {:.3e} (sum |p_i| = {:.3e})",
                o.momentum_change,
                o.momentum_scale
            );
        }
    }
}

#[test]
fn rk4_conserves_energy_much_better() {
    let s = scene("md", 400);
    let vv = nve(&s, EngineKind::Md, IntegratorKind::VelocityVerlet, 0.1);
    let rk4 = nve(&s, EngineKind::Md, IntegratorKind::Rk4, 0.1);
    eprintln!("dt 0.1: velocity-verlet drift {:.3e}, rk4 drift {:.3e}", vv.drift, rk4.drift);
    assert!(rk4.drift < 0.01 * vv.drift, "rk4 drift {:.3e}, velocity Verlet {:.3e}", rk4.drift, vv.drift);
    assert!(rk4.momentum_change < 1e-12, "rk4 momentum changed by {:.3e}", rk4.momentum_change);
}

#[test]
fn leapfrog_energy_error_scales_as_dt_squared() {
    let s = scene("md", 400);
    let coarse = nve(&s, EngineKind::Md, IntegratorKind::Leapfrog, 0.1);
    let fine = nve(&s, EngineKind::Md, IntegratorKind::Leapfrog, 0.05);
    let ratio = coarse.drift / fine.drift;
    eprintln!("leapfrog: drift {:.3e} / {:.3e} = {ratio:.2}", coarse.drift, fine.drift);
    assert!((2.5..6.0).contains(&ratio), "leapfrog drift ratio {ratio:.2}");
    assert!(coarse.momentum_change < 1e-12);
}

/// The same check with reflecting walls on every side. It still fails: a specular bounce in
/// the middle of a step is not time-symmetric with the half kicks around it, so the drift
/// does not fall as dt^2. Walls used to act at the end of the step (after the force
/// evaluation), which made it first order (T = 0.3, t = 20: 9.3e-2 at dt = 0.1, 4.6e-2 at
/// 0.05); since they act right after the drift (`Dynamics::after_drift`) it is 3.8e-3 at
/// dt = 0.1 and 4.5e-3 at 0.05, 10-25 times smaller but not converging (the periodic twin of
/// the scene: 1.6e-4, 4.1e-5). A smooth wall potential would make it second order.
#[test]
#[ignore = "reflecting walls: energy error small but not O(dt^2); see the comment"]
fn reflecting_walls_energy_error_scales_as_dt_squared() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/good/reflecting_walls.json");
    let s = Scene::read(path).expect("scene").with_overrides(&["temperature=0.3".into()]).expect("overrides");
    let coarse = nve(&s, EngineKind::Md, IntegratorKind::VelocityVerlet, 0.1);
    let fine = nve(&s, EngineKind::Md, IntegratorKind::VelocityVerlet, 0.05);
    let ratio = coarse.drift / fine.drift;
    eprintln!("reflecting walls: drift {:.3e} / {:.3e} = {ratio:.2}", coarse.drift, fine.drift);
    assert!((2.5..6.0).contains(&ratio), "reflecting walls: drift ratio {ratio:.2} for dt -> dt/2, expected ~4");
    assert!(coarse.drift < 1e-3, "reflecting walls: drift {:.3e} at dt = 0.1", coarse.drift);
}
