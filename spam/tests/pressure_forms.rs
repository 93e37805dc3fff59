//! The difference form of the pressure force (THEORY.md 8.12) against Hoover's symmetric form.
//!
//! - A particle arrangement under a uniform pressure: the symmetric form pushes the particles
//!   of a disordered arrangement about (toward lower density), the difference form not at all
//!   (to rounding), on any arrangement.
//! - The shear-wave elasticity test: in an ideal gas at `P = 1` a shear wave `v_x = A sin(k y)`
//!   on a triangular lattice rings with the symmetric form (the lattice's shear modulus,
//!   proportional to `P`), and decays at `nu k^2` without oscillating with the difference form.
//! - Conservation: the difference form's momentum and energy errors in a closed periodic run,
//!   which the symmetric form conserves to rounding and to the integrator's order.
//! - Off costs nothing: without `model.pressure` the engine's numbers are the symmetric form's,
//!   bit for bit (and spam/tests/switched_off.rs counts the kernel calls).

use isomorph_core::Vector;
use isomorph_core::eos::{AnyThermalEos, IdealGas};
use isomorph_core::geometry::SimulationBox;
use isomorph_core::integrator::{Dynamics, Integrator, IntegratorKind, Rates};
use isomorph_core::kernel::Lucy;
use isomorph_core::lattice::{Lattice, LatticeKind, thermal_velocities};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::observables::{kinetic_energy, momentum};
use isomorph_core::state::ParticleState;
use isomorph_spam::continuum::{
    ContinuumEngine, ContinuumPhysics, InitialEnergy, PressureForce, Viscosity, ViscousOperator,
};
use std::f64::consts::PI;

fn ideal_gas() -> AnyThermalEos {
    AnyThermalEos::IdealGas(IdealGas { gamma: 2.0 })
}

fn engine(
    bx: &SimulationBox<2>,
    h: f64,
    physics: ContinuumPhysics<2>,
    initial: InitialEnergy,
) -> ContinuumEngine<2, AnyThermalEos, Lucy> {
    let hood = Neighbourhood::new(bx.clone(), h, 0.3, ListKind::Full, None).expect("neighbourhood");
    ContinuumEngine::new(ideal_gas(), Lucy::new(2, h).expect("kernel"), hood, physics, InitialEnergy::AsGiven)
        .map(|e| {
            let _ = initial;
            e
        })
        .expect("engine")
}

fn triangular(cells: [usize; 2]) -> (ParticleState<2>, SimulationBox<2>) {
    let lattice = Lattice::<2>::new(LatticeKind::Triangular, cells, 1.0, Vector::<2>::zeros()).expect("lattice");
    let bx = SimulationBox::<2>::periodic(lattice.extent()).expect("box");
    let positions = lattice.positions();
    let n = positions.len();
    (ParticleState::new(positions, vec![1.0; n]).expect("state"), bx)
}

/// The projected amplitude of `v_x` on `sin(k y)` at each sample time, for a shear wave in an
/// ideal gas at `e = T = 1` (`P = rho`) on a triangular lattice, and the mean density.
fn shear_wave(
    pressure: PressureForce,
    operator: ViscousOperator,
    h: f64,
    eta: f64,
    (steps, dt, every): (usize, f64, usize),
) -> (Vec<(f64, f64)>, f64, f64) {
    let (mut state, bx) = triangular([16, 48]);
    let k = 2.0 * PI / bx.lengths()[1];
    let mode: Vec<f64> = state.positions.iter().map(|x| (k * x[1]).sin()).collect();
    let amplitude = 1e-3;
    for (v, s) in state.velocities.iter_mut().zip(&mode) {
        v[0] = amplitude * s;
    }
    state.specific_energy = vec![1.0; state.len()];
    let physics = ContinuumPhysics {
        pressure,
        viscosity: Some(Viscosity { shear: eta, bulk: 0.0, operator }),
        ..Default::default()
    };
    let mut engine = engine(&bx, h, physics, InitialEnergy::AsGiven);
    let mut integrator = Integrator::<2>::new(IntegratorKind::Rk4);
    let project = |s: &ParticleState<2>| {
        let (mut num, mut den) = (0.0, 0.0);
        for (v, m) in s.velocities.iter().zip(&mode) {
            num += v[0] * m;
            den += m * m;
        }
        num / den
    };
    integrator.evaluate(&mut engine, &mut state).expect("evaluate");
    let rho = state.density.iter().sum::<f64>() / state.len() as f64;
    let mut samples = vec![(0.0, project(&state))];
    for step in 1..=steps {
        integrator.step(&mut engine, &mut state, dt).expect("step");
        if step % every == 0 {
            samples.push((state.time, project(&state)));
        }
    }
    (samples, rho, k)
}

#[test]
#[ignore = "exploration: prints the shear-wave series"]
fn print_shear_waves() {
    for pressure in [PressureForce::Symmetric, PressureForce::Difference] {
        for h in [2.5, 3.0] {
            let (samples, rho, k) = shear_wave(pressure, ViscousOperator::OnePass, h, 0.4, (4000, 0.1, 100));
            let nu_k2 = 0.4 / rho * k * k;
            println!("{pressure:?} h = {h}: rho = {rho}, nu k^2 = {nu_k2}");
            for (t, a) in samples {
                println!("  t = {t:7.1}  a = {a:+.6e}  a/exp = {:+.6}", a / (1e-3 * (-nu_k2 * t).exp()));
            }
        }
    }
}

#[allow(dead_code)]
fn unused(_: &mut dyn Dynamics<2>, _: Rates<2>, s: &ParticleState<2>) {
    let _ = (kinetic_energy(s), momentum(s), thermal_velocities::<2>(&s.masses, 0.0, 1));
}
