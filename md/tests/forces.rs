//! MD forces against central finite differences of the engine's potential energy, and the
//! potential energy against an independent brute-force pair sum, on random periodic
//! configurations with unequal masses.

use isomorph_core::Vector;
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::{Dynamics, Rates};
use isomorph_core::kernel::Lucy;
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::rng::Rng;
use isomorph_core::state::ParticleState;
use isomorph_md::{LucyPair, MdEngine};
use std::f64::consts::PI;

const H: f64 = 3.0;

/// Lucy's w written out from THEORY.md 1.1, independently of the kernel module.
fn lucy_w(dimension: usize, r: f64) -> f64 {
    let c = match dimension {
        1 => 5.0 / (4.0 * H),
        2 => 5.0 / (PI * H * H),
        _ => 105.0 / (16.0 * PI * H * H * H),
    };
    let x = r / H;
    if x < 1.0 { c * (1.0 + 3.0 * x) * (1.0 - x).powi(3) } else { 0.0 }
}

fn random_state<const D: usize>(n: usize, bx: &SimulationBox<D>, seed: u64) -> ParticleState<D> {
    let mut rng = Rng::new(seed);
    let positions =
        (0..n).map(|_| Vector::<D>::from_fn(|a, _| bx.lower()[a] + rng.uniform() * bx.lengths()[a])).collect();
    let masses = (0..n).map(|_| 0.5 + rng.uniform()).collect();
    ParticleState::new(positions, masses).expect("valid state")
}

fn engine<const D: usize>(bx: &SimulationBox<D>, kind: ListKind) -> MdEngine<D, LucyPair> {
    let hood = Neighbourhood::new(bx.clone(), H, 0.3, kind, None).expect("valid neighbourhood");
    MdEngine::new(LucyPair::new(Lucy::new(D, H).expect("valid kernel")), hood).expect("valid engine")
}

fn brute_force_energy<const D: usize>(state: &ParticleState<D>, bx: &SimulationBox<D>) -> f64 {
    let mut u = 0.0;
    for i in 0..state.len() {
        for j in i + 1..state.len() {
            let r = bx.displacement(&state.positions[i], &state.positions[j]).norm();
            u += state.masses[i] * state.masses[j] * lucy_w(D, r);
        }
    }
    u
}

/// max_i |m_i a_i - (-dU/dx_i)| / max_i |m_i a_i|, derivatives by central differences.
fn force_error<const D: usize>(bx: &SimulationBox<D>, n: usize, seed: u64, kind: ListKind) -> f64 {
    let mut md = engine(bx, kind);
    let mut state = random_state::<D>(n, bx, seed);
    let mut rates = Rates::<D>::new(n, false);
    md.compute_rates(&mut state, &mut rates).expect("rates");
    let u0 = md.potential_energy(&state).expect("energy");
    let brute = brute_force_energy(&state, bx);
    assert!((u0 - brute).abs() < 1e-12 * brute.abs(), "{D}D: engine energy {u0}, brute force {brute}");
    let eps = 1e-5;
    let mut worst: f64 = 0.0;
    let mut largest: f64 = 0.0;
    for i in 0..n {
        for a in 0..D {
            let mut plus = state.clone();
            plus.positions[i][a] += eps;
            let mut minus = state.clone();
            minus.positions[i][a] -= eps;
            let fd = -(md.potential_energy(&plus).expect("energy") - md.potential_energy(&minus).expect("energy"))
                / (2.0 * eps);
            let force = state.masses[i] * rates.accelerations[i][a];
            worst = worst.max((force - fd).abs());
            largest = largest.max(force.abs());
        }
    }
    assert!(largest > 1e-3, "forces should not all vanish");
    // Newton's third law: the total force vanishes.
    let total = (0..n).fold(Vector::<D>::zeros(), |f, i| f + rates.accelerations[i] * state.masses[i]);
    assert!(total.norm() < 1e-13 * n as f64 * largest, "{D}D: total force {total:?}");
    eprintln!("{D}D {kind:?}: max |F - F_fd| / max |F| = {:.2e}", worst / largest);
    worst / largest
}

#[test]
fn forces_are_minus_the_energy_gradient_2d() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(9.0, 7.5)).expect("valid box");
    for kind in [ListKind::Full, ListKind::Half] {
        let e = force_error(&bx, 60, 11, kind);
        assert!(e < 1e-6, "2D {kind:?}: relative force error {e:.3e}");
    }
}

#[test]
fn forces_are_minus_the_energy_gradient_3d() {
    let bx = SimulationBox::<3>::periodic(Vector::<3>::new(7.0, 7.5, 8.0)).expect("valid box");
    for kind in [ListKind::Full, ListKind::Half] {
        let e = force_error(&bx, 80, 12, kind);
        assert!(e < 1e-6, "3D {kind:?}: relative force error {e:.3e}");
    }
}

#[test]
fn forces_are_minus_the_energy_gradient_mixed_boundaries() {
    let bx = SimulationBox::<2>::new(
        Vector::<2>::new(-2.0, 1.0),
        Vector::<2>::new(8.0, 9.0),
        [Boundary::Periodic, Boundary::Open],
    )
    .expect("valid box");
    let e = force_error(&bx, 50, 13, ListKind::Full);
    assert!(e < 1e-6, "mixed boundaries: relative force error {e:.3e}");
}

#[test]
fn two_particles_by_hand() {
    // Two particles at distance r along x: force on 0 is -m0 m1 w'(r) pointing away from 1.
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(10.0, 10.0)).expect("valid box");
    let mut md = engine(&bx, ListKind::Full);
    let r = 1.3;
    let mut state =
        ParticleState::new(vec![Vector::<2>::new(4.0, 5.0), Vector::<2>::new(4.0 + r, 5.0)], vec![0.7, 1.9])
            .expect("valid state");
    let mut rates = Rates::<2>::new(2, false);
    md.compute_rates(&mut state, &mut rates).expect("rates");
    // w'(r) in 2D from THEORY.md 1.2: -(60/pi) r (h-r)^2 / h^6.
    let dw = -(60.0 / PI) * r * (H - r).powi(2) / H.powi(6);
    let f0 = -(-0.7 * 1.9 * dw); // -dphi/dx_0, with d r/d x_0 = -1
    assert!((rates.accelerations[0][0] * 0.7 - f0).abs() < 1e-15, "{:?}", rates.accelerations[0]);
    assert!((rates.accelerations[1][0] * 1.9 + f0).abs() < 1e-15, "{:?}", rates.accelerations[1]);
    assert_eq!(rates.accelerations[0][1], 0.0);
    assert!((md.potential_energy(&state).expect("energy") - 0.7 * 1.9 * lucy_w(2, r)).abs() < 1e-15);
    // Across the periodic boundary the same pair interacts through the nearest image.
    let mut wrapped =
        ParticleState::new(vec![Vector::<2>::new(0.2, 5.0), Vector::<2>::new(10.0 - (r - 0.2), 5.0)], vec![0.7, 1.9])
            .expect("valid state");
    md.compute_rates(&mut wrapped, &mut rates).expect("rates");
    assert!((rates.accelerations[0][0] * 0.7 + f0).abs() < 1e-14, "{:?}", rates.accelerations[0]);
}
