//! The one-pass viscous operator and Monaghan's artificial viscosity: total energy and
//! momentum conserved pairwise in closed runs (the drift is the integrator's), the one-pass
//! operator's continuum limit (a shear wave's decay rate) and its damping of the lattice's
//! row mode (which the two-pass operator leaves alone), the artificial viscosity's off path
//! untouched, and bad coefficients refused by name.

use isomorph_core::Vector;
use isomorph_core::eos::{AnyEos, CubicFluid};
use isomorph_core::eos::{AnyThermalEos, CaloricBarotrope, IdealGas};
use isomorph_core::geometry::SimulationBox;
use isomorph_core::integrator::{Dynamics, Integrator, IntegratorKind, Rates};
use isomorph_core::kernel::Lucy;
use isomorph_core::lattice::{Lattice, LatticeKind, thermal_velocities};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::observables::{kinetic_energy, momentum};
use isomorph_core::run::{Engine, LoopConfig, Simulation, run_loop};
use isomorph_core::scene::EngineKind;
use isomorph_core::state::ParticleState;
use isomorph_spam::continuum::{
    ArtificialViscosity, ContinuumEngine, ContinuumPhysics, InitialEnergy, Viscosity, ViscousOperator,
};
use std::f64::consts::PI;

const H: f64 = 3.0;

fn ideal_gas() -> AnyThermalEos {
    AnyThermalEos::IdealGas(IdealGas { gamma: 2.0 })
}

fn one_pass(shear: f64, bulk: f64) -> Viscosity {
    Viscosity { shear, bulk, operator: ViscousOperator::OnePass }
}

const MONAGHAN: ArtificialViscosity = ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 };

/// A periodic lattice block with thermal velocities of temperature `t_kin`, a gentle
/// disorder and a temperature profile, in `D` dimensions.
fn block<const D: usize>(cells: [usize; D], t_kin: f64, seed: u64) -> (ParticleState<D>, SimulationBox<D>) {
    let lattice = Lattice::<D>::new(LatticeKind::Square, cells, 1.0, Vector::<D>::zeros()).expect("lattice");
    let bx = SimulationBox::<D>::periodic(lattice.extent()).expect("box");
    let positions = lattice.positions();
    let n = positions.len();
    let mut state = ParticleState::new(positions, vec![1.0; n]).expect("state");
    state.velocities = thermal_velocities::<D>(&state.masses, t_kin, seed).expect("velocities");
    for (k, x) in state.positions.iter_mut().enumerate() {
        x[0] += 0.05 * (k as f64 * 0.73).sin();
    }
    state.specific_energy = state.positions.iter().map(|x| 1.0 + 0.3 * (x[0] / 2.0).sin()).collect();
    (state, bx)
}

fn engine<const D: usize>(
    bx: &SimulationBox<D>,
    physics: ContinuumPhysics<D>,
) -> ContinuumEngine<D, AnyThermalEos, Lucy> {
    let hood = Neighbourhood::new(bx.clone(), H, 0.3, ListKind::Full, None).expect("neighbourhood");
    ContinuumEngine::new(ideal_gas(), Lucy::new(D, H).expect("kernel"), hood, physics, InitialEnergy::AsGiven)
        .expect("engine")
}

/// Total energy (kinetic + internal) at every step, the momenta, and the final kinetic energy.
fn closed_run<const D: usize>(
    cells: [usize; D],
    t_kin: f64,
    physics: ContinuumPhysics<D>,
    steps: usize,
    dt: f64,
) -> (Vec<f64>, Vec<Vector<D>>, f64, f64) {
    let (mut state, bx) = block(cells, t_kin, 13);
    let mut engine = engine(&bx, physics);
    let mut integrator = Integrator::<D>::new(IntegratorKind::Rk4);
    let scale: f64 = state.velocities.iter().zip(&state.masses).map(|(v, m)| m * v.norm()).sum();
    let (mut energies, mut momenta) = (Vec::new(), Vec::new());
    for k in 0..=steps {
        let eval = integrator.evaluate(&mut engine, &mut state).expect("evaluate");
        energies.push(kinetic_energy(&state) + eval.potential_energy);
        momenta.push(momentum(&state));
        if k < steps {
            integrator.step(&mut engine, &mut state, dt).expect("step");
        }
    }
    (energies, momenta, kinetic_energy(&state), scale)
}

fn relative_drift(energies: &[f64]) -> f64 {
    let e0 = energies[0];
    energies.iter().map(|e| ((e - e0) / e0).abs()).fold(0.0, f64::max)
}

/// Conservation to the integrator's accuracy: small, falling by about 2^4 with dt/2 (RK4),
/// momentum to rounding; and the term did dissipate (less kinetic energy than without it).
fn conserves<const D: usize>(
    cells: [usize; D],
    t_kin: f64,
    physics: ContinuumPhysics<D>,
    (steps, dt, tolerance): (usize, f64, f64),
    what: &str,
) {
    let (coarse, momenta, kinetic, scale) = closed_run(cells, t_kin, physics, steps, dt);
    let drift = relative_drift(&coarse);
    assert!(drift < tolerance, "{what}: relative energy drift {drift:e}");
    let (fine, _, _, _) = closed_run(cells, t_kin, physics, 2 * steps, 0.5 * dt);
    let end = |e: &[f64]| ((e[e.len() - 1] - e[0]) / e[0]).abs();
    assert!(end(&coarse) > 8.0 * end(&fine), "{what}: drift {:e} at dt, {:e} at dt/2", end(&coarse), end(&fine));
    for p in &momenta {
        assert!(p.norm() < 1e-12 * scale, "{what}: momentum {:?}", p.as_slice());
    }
    let (_, _, inviscid, _) = closed_run(cells, t_kin, ContinuumPhysics::default(), steps, dt);
    assert!(kinetic < 0.95 * inviscid, "{what}: kinetic energy {kinetic} against {inviscid} without the term");
}

#[test]
fn one_pass_viscosity_conserves_energy_and_momentum_in_one_two_and_three_dimensions() {
    // In 1D only the longitudinal weight a + b = eta_V acts; in 2D and 3D both weights.
    let v = Some(one_pass(0.5, 0.2));
    conserves::<1>(
        [40],
        0.05,
        ContinuumPhysics { viscosity: v, ..Default::default() },
        (100, 0.05, 1e-7),
        "1D one-pass",
    );
    conserves::<2>(
        [16, 16],
        0.05,
        ContinuumPhysics { viscosity: v, ..Default::default() },
        (100, 0.05, 1e-7),
        "2D one-pass",
    );
    conserves::<3>(
        [8, 8, 8],
        0.05,
        ContinuumPhysics { viscosity: v, ..Default::default() },
        (40, 0.05, 1e-7),
        "3D one-pass",
    );
}

#[test]
fn artificial_viscosity_conserves_energy_and_momentum_in_a_closed_run() {
    // Thermal speeds near the sound speed (c = 1.4): many approaching pairs, so Pi_ij works,
    // and RK4's error is larger than in the gentle viscous runs (a few 1e-6 at dt = 0.04,
    // falling 16-fold at dt/2).
    let physics = ContinuumPhysics::<2> { artificial_viscosity: Some(MONAGHAN), ..Default::default() };
    conserves::<2>([16, 16], 1.0, physics, (100, 0.04, 2e-5), "2D artificial viscosity");
    let with_conduction = ContinuumPhysics::<2> {
        viscosity: Some(one_pass(0.2, 0.0)),
        conductivity: Some(0.3),
        artificial_viscosity: Some(MONAGHAN),
        ..Default::default()
    };
    conserves::<2>(
        [16, 16],
        1.0,
        with_conduction,
        (100, 0.04, 2e-5),
        "2D artificial viscosity, one-pass viscosity, conduction",
    );
    conserves::<1>([40], 1.0, physics_1d(), (100, 0.04, 1e-4), "1D artificial viscosity");
}

fn physics_1d() -> ContinuumPhysics<1> {
    ContinuumPhysics::<1> { artificial_viscosity: Some(MONAGHAN), ..Default::default() }
}

fn rates<const D: usize>(state: &ParticleState<D>, bx: &SimulationBox<D>, physics: ContinuumPhysics<D>) -> Rates<D> {
    let mut s = state.clone();
    let mut eng = engine(bx, physics);
    let mut rates = Rates::<D>::new(s.len(), true);
    eng.compute_rates(&mut s, &mut rates).expect("rates");
    rates
}

#[test]
fn artificial_viscosity_off_is_the_same_bits_as_zero_coefficients_and_zero_only_then() {
    let (state, bx) = block::<2>([16, 16], 1.0, 5);
    let two_pass = Viscosity::two_pass(0.3, 0.1);
    let off = rates(&state, &bx, ContinuumPhysics { viscosity: Some(two_pass), ..Default::default() });
    let zero = ArtificialViscosity { alpha: 0.0, beta: 0.0, epsilon: 0.01 };
    let zeroed = rates(
        &state,
        &bx,
        ContinuumPhysics { viscosity: Some(two_pass), artificial_viscosity: Some(zero), ..Default::default() },
    );
    assert_eq!(off.accelerations, zeroed.accelerations);
    assert_eq!(off.energy_rates, zeroed.energy_rates);
    let on = rates(
        &state,
        &bx,
        ContinuumPhysics { viscosity: Some(two_pass), artificial_viscosity: Some(MONAGHAN), ..Default::default() },
    );
    let changed = off.accelerations.iter().zip(&on.accelerations).filter(|(a, b)| a != b).count();
    assert!(changed > state.len() / 2, "the term acts on most particles of a hot gas, changed {changed}");
    // Only approaching pairs feel it, and they are heated: the total heating is >= 0.
    let heat = |r: &Rates<2>| r.energy_rates.iter().zip(&state.masses).map(|(e, m)| e * m).sum::<f64>();
    assert!(heat(&on) > heat(&off), "artificial viscosity heats: {} vs {}", heat(&on), heat(&off));
}

#[test]
fn one_pass_damps_the_row_mode_the_two_pass_operator_cannot_see() {
    // v_x = A (-1)^row on an exact square lattice: its SPH gradient is zero, so the two-pass
    // stress and force vanish; the one-pass force opposes the velocity at every particle.
    let lattice = Lattice::<2>::new(LatticeKind::Square, [8, 16], 1.0, Vector::<2>::zeros()).expect("lattice");
    let bx = SimulationBox::<2>::periodic(lattice.extent()).expect("box");
    let positions = lattice.positions();
    let n = positions.len();
    let mut state = ParticleState::new(positions, vec![1.0; n]).expect("state");
    let amplitude = 1e-3;
    for (v, x) in state.velocities.iter_mut().zip(&state.positions) {
        v[0] = if (x[1] - 0.5).round() as i64 % 2 == 0 { amplitude } else { -amplitude };
    }
    state.specific_energy = vec![1.0; n];
    let two =
        rates(&state, &bx, ContinuumPhysics { viscosity: Some(Viscosity::two_pass(1.0, 0.0)), ..Default::default() });
    let one = rates(&state, &bx, ContinuumPhysics { viscosity: Some(one_pass(1.0, 0.0)), ..Default::default() });
    for ((a2, a1), v) in two.accelerations.iter().zip(&one.accelerations).zip(&state.velocities) {
        assert!(a2.norm() < 1e-14, "two-pass force on the row mode {:?}", a2.as_slice());
        // Its rate is close to the operator's largest, 2 eta sum_odd-rows (-w'/r) 2 ~ 2.1 eta/rho.
        let rate = -a1[0] / v[0];
        assert!(rate > 1.0 && rate < 3.0, "one-pass damping rate of the row mode {rate}");
    }
}

#[test]
fn one_pass_shear_wave_decays_at_nu_k_squared() {
    // v_x = A sin(k y) in the heat-carrying cubic fluid at rest density (P ~ 0).
    let rows = 48;
    let lattice = Lattice::<2>::new(LatticeKind::Square, [8, rows], 1.0, Vector::<2>::zeros()).expect("lattice");
    let bx = SimulationBox::<2>::periodic(lattice.extent()).expect("box");
    let positions = lattice.positions();
    let n = positions.len();
    let mut state = ParticleState::new(positions, vec![1.0; n]).expect("state");
    let k = 2.0 * PI / rows as f64;
    let mode: Vec<f64> = state.positions.iter().map(|x| (k * x[1]).sin()).collect();
    for (v, s) in state.velocities.iter_mut().zip(&mode) {
        v[0] = 1e-3 * s;
    }
    let eos = AnyThermalEos::Caloric(CaloricBarotrope { eos: AnyEos::Cubic(CubicFluid { rho0: 1.0 }), c_v: 1.0 });
    let hood = Neighbourhood::new(bx, H, 0.3, ListKind::Full, None).expect("neighbourhood");
    let physics = ContinuumPhysics { viscosity: Some(one_pass(1.0, 0.0)), ..Default::default() };
    let mut eng =
        ContinuumEngine::new(eos, Lucy::new(2, H).expect("kernel"), hood, physics, InitialEnergy::Temperature(1.0))
            .expect("engine");
    let mut integrator = Integrator::<2>::new(IntegratorKind::Rk4);
    integrator.evaluate(&mut eng, &mut state).expect("evaluate");
    let rho = state.density.iter().sum::<f64>() / n as f64;
    let project = |s: &ParticleState<2>| {
        s.velocities.iter().zip(&mode).map(|(v, m)| v[0] * m).sum::<f64>() / mode.iter().map(|m| m * m).sum::<f64>()
    };
    let expected = k * k / rho;
    let (dt, a0) = (0.2, project(&state));
    let steps = (1.0 / (expected * dt)).ceil() as usize;
    for _ in 0..steps {
        integrator.step(&mut eng, &mut state, dt).expect("step");
    }
    let measured = -(project(&state) / a0).ln() / state.time;
    assert!(((measured - expected) / expected).abs() < 0.03, "decay rate {measured} against nu k^2 = {expected}");
}

#[test]
fn bad_coefficients_are_refused_by_name() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(16.0, 16.0)).expect("box");
    let cases = [
        (
            ContinuumPhysics::<2> {
                artificial_viscosity: Some(ArtificialViscosity { alpha: -1.0, ..MONAGHAN }),
                ..Default::default()
            },
            "model.artificial_viscosity.alpha",
        ),
        (
            ContinuumPhysics::<2> {
                artificial_viscosity: Some(ArtificialViscosity { beta: f64::NAN, ..MONAGHAN }),
                ..Default::default()
            },
            "model.artificial_viscosity.beta",
        ),
        (
            ContinuumPhysics::<2> {
                artificial_viscosity: Some(ArtificialViscosity { epsilon: 0.0, ..MONAGHAN }),
                ..Default::default()
            },
            "model.artificial_viscosity.epsilon",
        ),
        (ContinuumPhysics::<2> { viscosity: Some(one_pass(1.0, 2.5)), ..Default::default() }, "model.viscosity.bulk"),
    ];
    for (physics, needle) in cases {
        let hood = Neighbourhood::new(bx.clone(), H, 0.3, ListKind::Full, None).expect("neighbourhood");
        let err =
            ContinuumEngine::new(ideal_gas(), Lucy::new(2, H).expect("kernel"), hood, physics, InitialEnergy::AsGiven)
                .expect_err(needle);
        assert!(err.to_string().contains(needle), "{err} should name {needle}");
    }
    // At the 2D limit bulk = 2 shear the transverse weight is zero, which is allowed.
    let hood = Neighbourhood::new(bx, H, 0.3, ListKind::Full, None).expect("neighbourhood");
    let limit = ContinuumPhysics::<2> { viscosity: Some(one_pass(1.0, 2.0)), ..Default::default() };
    assert!(
        ContinuumEngine::new(ideal_gas(), Lucy::new(2, H).expect("kernel"), hood, limit, InitialEnergy::AsGiven)
            .is_ok()
    );
}

#[test]
fn the_bad_scene_names_a_negative_alpha() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/scenes/continuum/bad_negative_alpha.json");
    let text = std::fs::read_to_string(&path).expect("scene file");
    let scene: serde_json::Value = serde_json::from_str(&text).expect("scene JSON");
    let err = isomorph_core::model::Model::from_value(&scene["model"])
        .and_then(|m| m.validate(2))
        .expect_err("negative alpha");
    assert!(err.to_string().contains("model.artificial_viscosity.alpha"), "{err}");
}

#[test]
fn a_time_step_above_the_artificial_viscosity_limit_is_refused_by_name() {
    let (mut state, bx) = block::<2>([16, 16], 1.0, 3);
    let physics = ContinuumPhysics::<2> { artificial_viscosity: Some(MONAGHAN), ..Default::default() };
    let limit = {
        let mut eng = engine(&bx, physics);
        eng.prepare(&mut state).expect("prepare");
        let limits = eng.time_step_limits(&state);
        assert_eq!(limits.iter().map(|l| l.name).collect::<Vec<_>>(), ["sound", "artificial-viscosity"]);
        // Monaghan's limit is the tighter one once the flow is near sonic.
        assert!(limits[1].value < limits[0].value, "{limits:?}");
        limits[1].value
    };
    let run = |dt: f64| {
        let engine = Engine {
            dynamics: Box::new(engine(&bx, physics)),
            description: "continuum".into(),
            kind: EngineKind::Spam,
        };
        let mut sims = [Simulation::new(engine, IntegratorKind::Rk4, state.clone(), bx.clone())];
        run_loop(&mut sims, &LoopConfig::new(dt, 1), &mut [], &mut |_| {})
    };
    let err = run(1.01 * limit).expect_err("dt above the limit");
    assert!(err.to_string().contains("artificial-viscosity"), "{err}");
    run(0.99 * limit).expect("dt below the limit");
}
