//! The embedded-atom twins separate from round-off at the rate of the MD twin's largest
//! Lyapunov exponent (measured independently, by Benettin's method), and conserve energy
//! with the order of their integrator.

use isomorph::compare::{CompareOptions, compare_twins};
use isomorph::core::integrator::{Integrator, IntegratorKind};
use isomorph::core::observables::kinetic_energy;
use isomorph::core::scene::{EngineKind, Scene};
use isomorph::registry::build_engine;
use isomorph::scenes;

fn eam(overrides: &[&str]) -> Scene {
    let extra: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    scenes::builtin("eam").expect("built-in scene").with_overrides(&extra).expect("valid overrides")
}

fn check_growth_matches_lyapunov(overrides: &[&str]) {
    let report = compare_twins(&eam(overrides), &CompareOptions { lyapunov: true }, &mut |_| {}).expect("compare runs");
    let rate = report.separation_growth_rate.expect("the twins separate");
    let lambda = report.lyapunov_exponent.expect("measured");
    let error = report.lyapunov_uncertainty.expect("measured");
    eprintln!("{overrides:?}: growth {rate:.4}, lambda {lambda:.4} +- {error:.4}, ratio {:.3}", rate / lambda);
    assert!(report.force_max_relative_difference_t0 < 1e-13, "{:.2e}", report.force_max_relative_difference_t0);
    assert!((rate / lambda - 1.0).abs() < 0.15, "growth rate {rate:.4} vs Lyapunov exponent {lambda:.4} +- {error:.4}");
    // Positions agree to 1e-8 for about as long as the growth predicts from the first
    // differences (~1e-15 of the box), within a factor that allows for the transient.
    let predicted = (1e-8f64 / 1e-15).ln() / lambda;
    assert!(
        report.agreement_time_1e_8 > 0.5 * predicted,
        "positions agreed to 1e-8 until t = {}, growth predicts about {predicted:.1}",
        report.agreement_time_1e_8
    );
    assert!(report.energy_offset_relative_error < 1e-10, "{:.2e}", report.energy_offset_relative_error);
}

#[test]
fn unit_mass_and_density() {
    check_growth_matches_lyapunov(&[]);
}

#[test]
fn mass_07_density_055() {
    check_growth_matches_lyapunov(&["mass=0.7", "model.embedding.eos.rho0=0.55"]);
}

#[test]
fn two_species_of_unequal_mass() {
    check_growth_matches_lyapunov(&["species_masses=[0.7, 1.3]"]);
}

/// Largest |E(t) - E(0)| / |E(0)| of the MD embedded-atom twin over t = 10.
fn drift(integrator: &str, dt: f64) -> f64 {
    let scene = eam(&["n=400", "temperature=0.1", &format!("integrator={integrator}")]);
    let (mut state, bx) = scene.initial_state::<2>().expect("state");
    let mut engine = build_engine::<2>(&scene, EngineKind::Md, &bx).expect("engine");
    let mut int = Integrator::<2>::new(IntegratorKind::parse(integrator).expect("integrator"));
    let energy = |int: &mut Integrator<2>,
                  e: &mut isomorph::core::run::Engine<2>,
                  s: &mut isomorph::core::state::ParticleState<2>| {
        kinetic_energy(s) + int.evaluate(e.dynamics.as_mut(), s).expect("evaluates").potential_energy
    };
    let e0 = energy(&mut int, &mut engine, &mut state);
    let steps = (10.0 / dt).round() as u64;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        int.step(engine.dynamics.as_mut(), &mut state, dt).expect("steps");
        worst = worst.max(((energy(&mut int, &mut engine, &mut state) - e0) / e0).abs());
    }
    worst
}

#[test]
fn energy_drift_scales_with_the_integrator_order() {
    let (vv1, vv2) = (drift("velocity-verlet", 0.1), drift("velocity-verlet", 0.05));
    let (rk1, rk2) = (drift("rk4", 0.2), drift("rk4", 0.1));
    eprintln!("velocity Verlet {vv1:.3e} / {vv2:.3e} = {:.2}; rk4 {rk1:.3e} / {rk2:.3e} = {:.2}", vv1 / vv2, rk1 / rk2);
    assert!((2.5..6.0).contains(&(vv1 / vv2)), "velocity Verlet drift ratio {:.2}, expected ~4", vv1 / vv2);
    assert!((10.0..24.0).contains(&(rk1 / rk2)), "rk4 drift ratio {:.2}, expected ~16", rk1 / rk2);
}
