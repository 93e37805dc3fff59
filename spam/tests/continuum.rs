//! The continuum SPAM engine: conservation of energy (kinetic + internal + gravitational)
//! and momentum in closed viscous, conducting runs; the same bits on any number of threads;
//! half and full lists alike; the pressure-only path equal to the barotropic engine; the
//! time-step limits refused by name.

use isomorph_core::Vector;
use isomorph_core::eos::{AnyEos, CubicFluid};
use isomorph_core::eos::{AnyThermalEos, CaloricBarotrope, IdealGas};
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::{Dynamics, Integrator, IntegratorKind, Rates};
use isomorph_core::kernel::Lucy;
use isomorph_core::lattice::{Lattice, LatticeKind, thermal_velocities};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::observables::{kinetic_energy, momentum};
use isomorph_core::run::{self, LoopConfig, Simulation, run_loop};
use isomorph_core::scene::EngineKind;
use isomorph_core::state::ParticleState;
use isomorph_spam::SpamEngine;
use isomorph_spam::continuum::{ContinuumEngine, ContinuumPhysics, InitialEnergy, Viscosity};

const H: f64 = 3.0;

type Engine = ContinuumEngine<2, AnyThermalEos, Lucy>;

fn lattice_state(cells: [usize; 2], temperature: f64, seed: u64) -> ParticleState<2> {
    let lattice = Lattice::<2>::new(LatticeKind::Square, cells, 1.0, Vector::<2>::zeros()).expect("lattice");
    let positions = lattice.positions();
    let n = positions.len();
    let mut state = ParticleState::new(positions, vec![1.0; n]).expect("state");
    state.velocities = thermal_velocities::<2>(&state.masses, temperature, seed).expect("velocities");
    // A gentle disorder so that the flow is not a lattice symmetry.
    for (k, x) in state.positions.iter_mut().enumerate() {
        x[0] += 0.05 * ((k as f64 * 0.73).sin());
        x[1] += 0.05 * ((k as f64 * 1.31).cos());
    }
    state
}

fn engine(
    bx: &SimulationBox<2>,
    eos: AnyThermalEos,
    physics: ContinuumPhysics<2>,
    initial: InitialEnergy,
    list: ListKind,
) -> Engine {
    let hood = Neighbourhood::new(bx.clone(), H, 0.3, list, None).expect("neighbourhood");
    ContinuumEngine::new(eos, Lucy::new(2, H).expect("kernel"), hood, physics, initial).expect("engine")
}

fn ideal_gas() -> AnyThermalEos {
    AnyThermalEos::IdealGas(IdealGas { gamma: 2.0 })
}

fn viscous_conducting() -> ContinuumPhysics<2> {
    ContinuumPhysics { viscosity: Some(Viscosity::two_pass(0.5, 0.2)), conductivity: Some(0.5), ..Default::default() }
}

/// A periodic box with a temperature profile (so heat flows) and thermal velocities (so
/// viscosity works).
fn closed_run(
    physics: ContinuumPhysics<2>,
    bx: &SimulationBox<2>,
    steps: usize,
    dt: f64,
) -> (Vec<f64>, Vec<Vector<2>>, ParticleState<2>, Vec<f64>) {
    let mut state = lattice_state([16, 16], 0.05, 11);
    for (e, x) in state.specific_energy.iter_mut().zip(&state.positions) {
        *e = 1.0 + 0.3 * (2.0 * std::f64::consts::PI * x[0] / 16.0).sin();
    }
    let mut engine = engine(bx, ideal_gas(), physics, InitialEnergy::AsGiven, ListKind::Full);
    let mut integrator = Integrator::<2>::new(IntegratorKind::Rk4);
    let mut energies = Vec::new();
    let mut momenta = Vec::new();
    let mut kinetic = Vec::new();
    for _ in 0..=steps {
        let eval = integrator.evaluate(&mut engine, &mut state).expect("evaluate");
        energies.push(kinetic_energy(&state) + eval.potential_energy);
        kinetic.push(kinetic_energy(&state));
        momenta.push(momentum(&state));
        integrator.step(&mut engine, &mut state, dt).expect("step");
    }
    (energies, momenta, state, kinetic)
}

#[test]
fn closed_viscous_conducting_run_conserves_energy_and_momentum() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(16.0, 16.0)).expect("box");
    let (energies, momenta, state, kinetic) = closed_run(viscous_conducting(), &bx, 200, 0.05);
    let e0 = energies[0];
    let drift = energies.iter().map(|e| ((e - e0) / e0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-8, "relative energy drift {drift:e}");
    // The drift is the integrator's: halving dt divides it by about 2^4 (RK4).
    let (fine, _, _, _) = closed_run(viscous_conducting(), &bx, 400, 0.025);
    let fine_drift = (fine[fine.len() - 1] - fine[0]).abs() / fine[0];
    let coarse_drift = (energies[energies.len() - 1] - e0).abs() / e0;
    assert!(coarse_drift > 8.0 * fine_drift, "drift {coarse_drift:e} at dt, {fine_drift:e} at dt/2");
    // The terms did work: viscosity turned kinetic energy into heat.
    assert!(kinetic[kinetic.len() - 1] < 0.9 * kinetic[0], "kinetic {} -> {}", kinetic[0], kinetic[kinetic.len() - 1]);
    let scale: f64 = state.velocities.iter().zip(&state.masses).map(|(v, m)| m * v.norm()).sum();
    for p in &momenta {
        assert!(p.norm() < 1e-12 * scale, "momentum {:?}", p.as_slice());
    }
    // Heat flowed: the temperature profile flattened.
    let spread = state.specific_energy.iter().fold(0.0f64, |a, e| a.max((e - 1.0).abs()));
    assert!(spread < 0.29, "largest |e - 1| = {spread}");
}

#[test]
fn energy_with_gravity_along_an_open_axis_is_conserved() {
    let bx = SimulationBox::<2>::new(
        Vector::<2>::zeros(),
        Vector::<2>::new(16.0, 16.0),
        [Boundary::Periodic, Boundary::Open],
    )
    .expect("box");
    let physics = ContinuumPhysics { gravity: Some(Vector::<2>::new(0.0, -0.01)), ..viscous_conducting() };
    let (energies, momenta, _, _) = closed_run(physics, &bx, 200, 0.05);
    let e0 = energies[0];
    let drift = energies.iter().map(|e| ((e - e0) / e0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-8, "relative energy drift {drift:e}");
    // Along the periodic axis momentum is still conserved.
    let p0 = momenta[0][0];
    for p in &momenta {
        assert!((p[0] - p0).abs() < 1e-10, "x momentum {} -> {}", p0, p[0]);
    }
}

#[test]
fn same_bits_on_any_number_of_threads_and_half_list_agrees() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(32.0, 16.0)).expect("box");
    let mut state = lattice_state([32, 16], 0.05, 3);
    for (e, x) in state.specific_energy.iter_mut().zip(&state.positions) {
        *e = 1.0 + 0.2 * (x[0] / 5.0).cos();
    }
    let rates_of = |list: ListKind, threads: usize| {
        let mut s = state.clone();
        let mut eng = engine(&bx, ideal_gas(), viscous_conducting(), InitialEnergy::AsGiven, list);
        let mut rates = Rates::<2>::new(s.len(), true);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| eng.compute_rates(&mut s, &mut rates)).expect("rates");
        rates
    };
    let one = rates_of(ListKind::Full, 1);
    let two = rates_of(ListKind::Full, 3);
    assert_eq!(one.accelerations, two.accelerations);
    assert_eq!(one.energy_rates, two.energy_rates);
    let half = rates_of(ListKind::Half, 1);
    for i in 0..one.accelerations.len() {
        assert!((one.accelerations[i] - half.accelerations[i]).norm() < 1e-12);
        assert!((one.energy_rates[i] - half.energy_rates[i]).abs() < 1e-12);
    }
}

#[test]
fn pressure_only_path_moves_like_the_barotropic_engine() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(16.0, 16.0)).expect("box");
    let mut state = lattice_state([16, 16], 0.05, 5);
    let cubic = CubicFluid { rho0: 0.8 };
    let eos = AnyThermalEos::Caloric(CaloricBarotrope { eos: AnyEos::Cubic(cubic), c_v: 1.0 });
    let mut continuum = engine(&bx, eos, ContinuumPhysics::default(), InitialEnergy::Temperature(0.5), ListKind::Full);
    let mut rates = Rates::<2>::new(state.len(), true);
    continuum.compute_rates(&mut state, &mut rates).expect("rates");
    let hood = Neighbourhood::new(bx.clone(), H, 0.3, ListKind::Full, None).expect("neighbourhood");
    let mut barotropic = SpamEngine::new(cubic, Lucy::new(2, H).expect("kernel"), hood).expect("engine");
    let mut s2 = state.clone();
    let mut r2 = Rates::<2>::new(state.len(), false);
    barotropic.compute_rates(&mut s2, &mut r2).expect("rates");
    let scale = r2.accelerations.iter().map(|a| a.norm()).fold(0.0, f64::max);
    for (a, b) in rates.accelerations.iter().zip(&r2.accelerations) {
        assert!((a - b).norm() < 1e-12 * scale, "{a:?} vs {b:?}");
    }
    // With nothing but pressure on, the heat is inert: e follows e_baro(rho) and each
    // particle keeps its temperature (with the energy equation integrated instead, Hoover's
    // symmetric work term would move it a little per particle, not in the mean).
    let mut integrator = Integrator::<2>::new(IntegratorKind::Rk4);
    for _ in 0..50 {
        integrator.step(&mut continuum, &mut state, 0.05).expect("step");
    }
    integrator.evaluate(&mut continuum, &mut state).expect("evaluate");
    let temps = continuum.temperatures();
    let mean = temps.iter().sum::<f64>() / temps.len() as f64;
    assert!((mean - 0.5).abs() < 1e-8, "mean T = {mean}");
    for t in temps {
        assert!((t - 0.5).abs() < 0.05, "T = {t}");
    }
}

#[test]
fn a_time_step_above_a_stability_limit_is_refused_by_name() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(16.0, 16.0)).expect("box");
    let physics = ContinuumPhysics { viscosity: Some(Viscosity::two_pass(10.0, 0.0)), ..Default::default() };
    let mut state = lattice_state([16, 16], 0.0, 1);
    // Viscous limit 0.125 rho h^2/eta ~ 0.113; the sound limit 0.25 h/c = 0.53 (c^2 = 2 e).
    let run = |dt: f64| {
        let eng = engine(&bx, ideal_gas(), physics, InitialEnergy::SpecificEnergy(1.0), ListKind::Full);
        let engine = run::Engine { dynamics: Box::new(eng), description: "continuum".into(), kind: EngineKind::Spam };
        let mut sims = [Simulation::new(engine, IntegratorKind::VelocityVerlet, state.clone(), bx.clone())];
        run_loop(&mut sims, &LoopConfig::new(dt, 1), &mut [], &mut |_| {})
    };
    let err = run(0.2).expect_err("dt above the viscous limit");
    let msg = err.to_string();
    assert!(msg.contains("dt") && msg.contains("viscous"), "{msg}");
    run(0.1).expect("dt below every limit");
    let mut ok = engine(&bx, ideal_gas(), physics, InitialEnergy::SpecificEnergy(1.0), ListKind::Full);
    ok.prepare(&mut state).expect("prepare");
    let limits = ok.time_step_limits(&state);
    assert_eq!(limits.iter().map(|l| l.name).collect::<Vec<_>>(), ["sound", "viscous"]);
}

#[test]
fn gravity_along_a_periodic_axis_is_refused() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(16.0, 16.0)).expect("box");
    let hood = Neighbourhood::new(bx, H, 0.3, ListKind::Full, None).expect("neighbourhood");
    let physics = ContinuumPhysics { gravity: Some(Vector::<2>::new(0.0, -1.0)), ..Default::default() };
    let err =
        ContinuumEngine::new(ideal_gas(), Lucy::new(2, H).expect("kernel"), hood, physics, InitialEnergy::AsGiven)
            .expect_err("gravity along a periodic axis");
    assert!(err.to_string().contains("model.gravity[1]"), "{err}");
}

/// 1D and 3D: the same conservation (in 1D shear viscosity vanishes identically, the bulk
/// term remains; in 3D the stress is the traceless 2/3 form).
fn conserves_in<const D: usize>(cells: [usize; D], steps: usize) {
    let lattice = Lattice::<D>::new(LatticeKind::Square, cells, 1.0, Vector::<D>::zeros()).expect("lattice");
    let bx = SimulationBox::<D>::periodic(lattice.extent()).expect("box");
    let positions = lattice.positions();
    let n = positions.len();
    let mut state = ParticleState::new(positions, vec![1.0; n]).expect("state");
    state.velocities = thermal_velocities::<D>(&state.masses, 0.05, 9).expect("velocities");
    for (e, x) in state.specific_energy.iter_mut().zip(&state.positions) {
        *e = 1.0 + 0.3 * (x[0] / 2.0).sin();
    }
    let hood = Neighbourhood::new(bx, H, 0.3, ListKind::Full, None).expect("neighbourhood");
    let physics = ContinuumPhysics::<D> {
        viscosity: Some(Viscosity::two_pass(0.5, 0.2)),
        conductivity: Some(0.5),
        ..Default::default()
    };
    let mut engine =
        ContinuumEngine::new(ideal_gas(), Lucy::new(D, H).expect("kernel"), hood, physics, InitialEnergy::AsGiven)
            .expect("engine");
    let mut integrator = Integrator::<D>::new(IntegratorKind::Rk4);
    let e0 = kinetic_energy(&state) + integrator.evaluate(&mut engine, &mut state).expect("eval").potential_energy;
    let k0 = kinetic_energy(&state);
    for _ in 0..steps {
        integrator.step(&mut engine, &mut state, 0.05).expect("step");
    }
    let e1 = kinetic_energy(&state) + integrator.evaluate(&mut engine, &mut state).expect("eval").potential_energy;
    assert!(((e1 - e0) / e0).abs() < 1e-8, "{D}D: energy {e0} -> {e1}");
    assert!(kinetic_energy(&state) < k0, "{D}D: viscosity should dissipate");
    let scale: f64 = state.velocities.iter().map(|v| v.norm()).sum();
    assert!(momentum(&state).norm() < 1e-12 * scale, "{D}D momentum");
}

#[test]
fn conserves_energy_in_one_and_three_dimensions() {
    conserves_in::<1>([40], 100);
    conserves_in::<3>([8, 8, 8], 40);
}

#[test]
fn image_walls_refuse_periodic_axes_and_bad_wall_values() {
    use isomorph_core::model::ImageTemperature;
    use isomorph_spam::continuum::{ImageWalls, WallState};
    let at_rest = WallState { velocity: Vector::<2>::zeros(), temperature: Some(1.0), slip: false };
    let walls =
        ImageWalls { axis: 1, lower: Some(at_rest), upper: Some(at_rest), image_rule: ImageTemperature::Linear };
    let build = |boundaries: [Boundary; 2], walls: ImageWalls<2>| {
        let bx = SimulationBox::<2>::new(Vector::<2>::zeros(), Vector::<2>::new(16.0, 16.0), boundaries).expect("box");
        engine(&bx, ideal_gas(), ContinuumPhysics::default(), InitialEnergy::SpecificEnergy(1.0), ListKind::Full)
            .with_image_walls(walls)
    };
    let err = build([Boundary::Periodic, Boundary::Periodic], walls).expect_err("periodic axis");
    assert!(err.to_string().contains("model.walls.axis"), "{err}");
    let cold = ImageWalls { lower: Some(WallState { temperature: Some(0.0), ..at_rest }), ..walls };
    let err = build([Boundary::Periodic, Boundary::Reflecting], cold).expect_err("T_wall = 0");
    assert!(err.to_string().contains("model.walls.lower.temperature"), "{err}");
    let normal = ImageWalls { upper: Some(WallState { velocity: Vector::<2>::new(0.0, 1.0), ..at_rest }), ..walls };
    let err = build([Boundary::Periodic, Boundary::Reflecting], normal).expect_err("normal wall velocity");
    assert!(err.to_string().contains("model.walls.upper.velocity"), "{err}");
    assert!(build([Boundary::Periodic, Boundary::Reflecting], walls).is_ok());
}

#[test]
fn a_fluid_at_rest_between_image_walls_stays_at_rest() {
    use isomorph_core::model::ImageTemperature;
    use isomorph_spam::continuum::{ImageWalls, WallState};
    let bx = SimulationBox::<2>::new(
        Vector::<2>::zeros(),
        Vector::<2>::new(8.0, 16.0),
        [Boundary::Periodic, Boundary::Reflecting],
    )
    .expect("box");
    let lattice = Lattice::<2>::new(LatticeKind::Square, [8, 16], 1.0, Vector::<2>::zeros()).expect("lattice");
    let n = lattice.len();
    let mut state = ParticleState::new(lattice.positions(), vec![1.0; n]).expect("state");
    let eos = AnyThermalEos::Caloric(CaloricBarotrope { eos: AnyEos::Cubic(CubicFluid { rho0: 1.0 }), c_v: 1.0 });
    let adiabatic = WallState { velocity: Vector::<2>::zeros(), temperature: None, slip: false };
    let mut eng = engine(&bx, eos, viscous_conducting(), InitialEnergy::Temperature(1.0), ListKind::Full)
        .with_image_walls(ImageWalls {
            axis: 1,
            lower: Some(adiabatic),
            upper: Some(adiabatic),
            image_rule: ImageTemperature::Linear,
        })
        .expect("walls");
    let mut rates = Rates::<2>::new(n, true);
    eng.compute_rates(&mut state, &mut rates).expect("rates");
    // With images the wall rows have the bulk density, and nothing pushes them.
    for (rho, x) in state.density.iter().zip(&state.positions) {
        assert!((rho - state.density[n / 2]).abs() < 1e-9, "rho {rho} at y = {}", x[1]);
    }
    for a in &rates.accelerations {
        assert!(a.norm() < 1e-12, "{a:?}");
    }
}
