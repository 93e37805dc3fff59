//! The opt-in options of the continuum engine made for the Rayleigh-Benard problem
//! (papers/rayleigh-benard): the difference form of the pressure force, one-pass conduction,
//! the positive image-temperature rule.
//!
//! - A disordered arrangement under a uniform pressure: Hoover's symmetric form pushes its
//!   particles about (the force behind the arrangement's shear stiffness), the difference form
//!   not at all (to rounding).
//! - Off costs nothing: `PressureForce::Symmetric` (the default) gives the default engine's
//!   numbers bit for bit.
//! - One-pass conduction moves heat without creating it: the energy rates sum to zero on a
//!   periodic box with a temperature wave.
//! - The positive image rule joins `2 T_w - T` with the same value and slope at `T = 3 T_w/2`
//!   and stays positive beyond.

use isomorph_core::Vector;
use isomorph_core::eos::{AnyThermalEos, IdealGas};
use isomorph_core::geometry::SimulationBox;
use isomorph_core::integrator::{Dynamics, Rates};
use isomorph_core::kernel::Lucy;
use isomorph_core::lattice::{Lattice, LatticeKind};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::state::ParticleState;
use isomorph_spam::continuum::{
    ContinuumEngine, ContinuumPhysics, InitialEnergy, PressureForce, ViscousOperator, image_temperature,
    image_temperature_slope,
};

const H: f64 = 2.5;

fn engine(bx: &SimulationBox<2>, physics: ContinuumPhysics<2>) -> ContinuumEngine<2, AnyThermalEos, Lucy> {
    let hood = Neighbourhood::new(bx.clone(), H, 0.3, ListKind::Full, None).expect("neighbourhood");
    let eos = AnyThermalEos::IdealGas(IdealGas { gamma: 2.0 });
    ContinuumEngine::new(eos, Lucy::new(2, H).expect("kernel"), hood, physics, InitialEnergy::AsGiven).expect("engine")
}

/// A triangular lattice, its positions displaced by a deterministic pseudo-random amount up to
/// `jitter`, on its periodic box.
fn disordered(cells: [usize; 2], jitter: f64) -> (ParticleState<2>, SimulationBox<2>) {
    let lattice = Lattice::<2>::new(LatticeKind::Triangular, cells, 1.0, Vector::<2>::zeros()).expect("lattice");
    let bx = SimulationBox::<2>::periodic(lattice.extent()).expect("box");
    let mut positions = lattice.positions();
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let extent = lattice.extent();
    for x in &mut positions {
        x[0] = (x[0] + 2.0 * jitter * next()).rem_euclid(extent[0]);
        x[1] = (x[1] + 2.0 * jitter * next()).rem_euclid(extent[1]);
    }
    let n = positions.len();
    (ParticleState::new(positions, vec![1.0; n]).expect("state"), bx)
}

fn rates(engine: &mut ContinuumEngine<2, AnyThermalEos, Lucy>, state: &mut ParticleState<2>) -> Rates<2> {
    let mut rates = Rates::<2>::new(state.len(), true);
    engine.compute_rates(state, &mut rates).expect("rates");
    rates
}

/// Specific energies that make `P = rho e = 1` at every particle of `state` (densities from
/// one evaluation).
fn uniform_pressure(state: &mut ParticleState<2>, bx: &SimulationBox<2>) {
    state.specific_energy = vec![1.0; state.len()];
    let _ = rates(&mut engine(bx, ContinuumPhysics::default()), state);
    state.specific_energy = state.density.iter().map(|rho| 1.0 / rho).collect();
}

#[test]
fn difference_form_exerts_no_force_under_a_uniform_pressure() {
    let (mut state, bx) = disordered([12, 20], 0.15);
    uniform_pressure(&mut state, &bx);
    let largest = |r: &Rates<2>| r.accelerations.iter().map(|a| a.norm()).fold(0.0, f64::max);
    let symmetric = rates(&mut engine(&bx, ContinuumPhysics::default()), &mut state.clone());
    let difference = ContinuumPhysics { pressure: PressureForce::Difference, ..Default::default() };
    let difference = rates(&mut engine(&bx, difference), &mut state.clone());
    let (s, d) = (largest(&symmetric), largest(&difference));
    assert!(s > 1e-2, "the symmetric form pushes a disordered arrangement about: max |a| = {s:e}");
    assert!(d < 1e-12, "the difference form under a uniform pressure: max |a| = {d:e}");
}

#[test]
fn symmetric_form_spelled_out_is_the_default_bit_for_bit() {
    let (mut state, bx) = disordered([10, 12], 0.1);
    for (e, x) in state.specific_energy.iter_mut().zip(&state.positions) {
        *e = 1.0 + 0.2 * (x[0] / 3.0).sin();
    }
    let default = rates(&mut engine(&bx, ContinuumPhysics::default()), &mut state.clone());
    let spelled = ContinuumPhysics { pressure: PressureForce::Symmetric, ..Default::default() };
    let spelled = rates(&mut engine(&bx, spelled), &mut state.clone());
    assert_eq!(default.accelerations, spelled.accelerations);
    assert_eq!(default.energy_rates, spelled.energy_rates);
}

#[test]
fn one_pass_conduction_moves_heat_without_creating_it() {
    let (mut state, bx) = disordered([12, 20], 0.1);
    let width = bx.lengths()[0];
    for (e, x) in state.specific_energy.iter_mut().zip(&state.positions) {
        *e = 1.0 + 0.3 * (2.0 * std::f64::consts::PI * x[0] / width).cos();
    }
    let physics = ContinuumPhysics {
        conductivity: Some(0.5),
        conduction_operator: ViscousOperator::OnePass,
        ..Default::default()
    };
    let with = rates(&mut engine(&bx, physics), &mut state.clone());
    let without = rates(&mut engine(&bx, ContinuumPhysics::default()), &mut state.clone());
    let heat: Vec<f64> = with.energy_rates.iter().zip(&without.energy_rates).map(|(a, b)| a - b).collect();
    let total: f64 = heat.iter().zip(&state.masses).map(|(q, m)| q * m).sum();
    let scale: f64 = heat.iter().zip(&state.masses).map(|(q, m)| (q * m).abs()).sum();
    assert!(scale > 1e-3, "conduction moves heat: sum |m de/dt| = {scale:e}");
    assert!(total.abs() < 1e-12 * scale.max(1.0), "heat created: {total:e} of {scale:e}");
    // Heat flows from the hot stripe (x = 0) to the cold one (x = width/2).
    for (q, x) in heat.iter().zip(&state.positions) {
        let phase = (2.0 * std::f64::consts::PI * x[0] / width).cos();
        if phase.abs() > 0.9 {
            assert!(q * phase < 0.0, "at x = {}: de/dt = {q:e}", x[0]);
        }
    }
}

#[test]
fn positive_image_rule_joins_the_line_and_stays_positive() {
    let tw = 0.25;
    let join = 1.5 * tw;
    assert_eq!(image_temperature(tw, 0.3), 2.0 * tw - 0.3);
    assert!((image_temperature(tw, join) - tw / 2.0).abs() < 1e-15);
    assert!((image_temperature(tw, join + 1e-9) - tw / 2.0).abs() < 1e-8);
    assert!((image_temperature_slope(tw, join + 1e-12) + 1.0).abs() < 1e-9);
    for t in [0.5, 0.6, 1.0, 10.0, 1e6] {
        assert!(image_temperature(tw, t) > 0.0, "T = {t}: {}", image_temperature(tw, t));
        let numeric = (image_temperature(tw, t * (1.0 + 1e-6)) - image_temperature(tw, t)) / (t * 1e-6);
        assert!((numeric - image_temperature_slope(tw, t)).abs() < 1e-4 * numeric.abs().max(1e-12));
    }
}

/// The projection of `v_x` on `sin(k y)` (`k` the longest wave along y) against time, for a
/// shear wave of amplitude 1e-3 in an ideal gas at `P = 1` on a triangular lattice.
fn shear_wave(pressure: PressureForce, eta: f64, steps: usize, dt: f64) -> (Vec<(f64, f64)>, f64, f64) {
    use isomorph_core::integrator::{Integrator, IntegratorKind};
    use isomorph_spam::continuum::Viscosity;

    let (mut state, bx) = disordered([16, 48], 0.0);
    let k = 2.0 * std::f64::consts::PI / bx.lengths()[1];
    let mode: Vec<f64> = state.positions.iter().map(|x| (k * x[1]).sin()).collect();
    for (v, s) in state.velocities.iter_mut().zip(&mode) {
        v[0] = 1e-3 * s;
    }
    uniform_pressure(&mut state, &bx);
    let physics = ContinuumPhysics {
        pressure,
        viscosity: Some(Viscosity { shear: eta, bulk: 0.0, operator: ViscousOperator::OnePass }),
        ..Default::default()
    };
    let mut engine = engine(&bx, physics);
    let mut integrator = Integrator::<2>::new(IntegratorKind::Rk4);
    let norm: f64 = mode.iter().map(|m| m * m).sum();
    let project = |s: &ParticleState<2>| s.velocities.iter().zip(&mode).map(|(v, m)| v[0] * m).sum::<f64>() / norm;
    integrator.evaluate(&mut engine, &mut state).expect("evaluate");
    let mut samples = vec![(0.0, project(&state))];
    for step in 1..=steps {
        integrator.step(&mut engine, &mut state, dt).expect("step");
        if step % 10 == 0 {
            samples.push((state.time, project(&state)));
        }
    }
    (samples, k, eta * k * k)
}

/// The times where the series changes sign (linear interpolation).
fn zero_crossings(samples: &[(f64, f64)]) -> Vec<f64> {
    samples
        .windows(2)
        .filter(|w| w[0].1 * w[1].1 < 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
        .collect()
}

#[test]
fn a_lattice_under_pressure_has_a_shear_modulus_the_difference_form_has_none() {
    // THE finding behind papers/rayleigh-benard: a SPAM arrangement under pressure is an
    // elastic solid. A shear wave in the symmetric form rings at omega^2 = G_s k^2/rho - gamma^2
    // (gamma = nu k^2/2, Kelvin-Voigt); the measured G_s/P at h = 2.5 is ~0.08.
    let eta = 0.4;
    let (samples, k, nu_k2) = shear_wave(PressureForce::Symmetric, eta, 1500, 0.1);
    let crossings = zero_crossings(&samples);
    assert!(crossings.len() >= 2, "the symmetric form's shear wave rings: crossings {crossings:?}");
    let omega = std::f64::consts::PI / (crossings[1] - crossings[0]);
    let gamma = 0.5 * nu_k2;
    let modulus = (omega * omega + gamma * gamma) / (k * k);
    assert!((0.05..0.12).contains(&modulus), "G_s/P = {modulus} (omega {omega}, k {k})");
    // The difference form: no ringing, a plain viscous decay exp(-nu k^2 t).
    let (samples, _, nu_k2) = shear_wave(PressureForce::Difference, eta, 1500, 0.1);
    assert!(zero_crossings(&samples).is_empty(), "the difference form rings");
    let (t, a) = *samples.last().expect("samples");
    let viscous = 1e-3 * (-nu_k2 * t).exp();
    assert!((a / viscous - 1.0).abs() < 0.2, "a = {a:e} against the viscous decay {viscous:e} at t = {t}");
}
