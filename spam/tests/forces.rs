//! SPAM accelerations against finite differences of the internal energy
//! `sum_k m_k e(rho_k)` (THEORY.md 6.3: SPAM is Newtonian for the many-body potential
//! Phi = sum_k m_k e(rho_k), also with unequal masses), and densities against a brute-force
//! kernel sum.

use isomorph_core::Vector;
use isomorph_core::eos::LucyFluid;
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::{Dynamics, Rates};
use isomorph_core::kernel::Lucy;
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::rng::Rng;
use isomorph_core::state::ParticleState;
use isomorph_spam::SpamEngine;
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

type Engine<const D: usize> = SpamEngine<D, LucyFluid, Lucy>;

fn engine<const D: usize>(bx: &SimulationBox<D>, kind: ListKind) -> Engine<D> {
    let hood = Neighbourhood::new(bx.clone(), H, 0.3, kind, None).expect("valid neighbourhood");
    SpamEngine::new(LucyFluid, Lucy::new(D, H).expect("valid kernel"), hood).expect("valid engine")
}

fn random_state<const D: usize>(n: usize, bx: &SimulationBox<D>, seed: u64, equal_masses: bool) -> ParticleState<D> {
    let mut rng = Rng::new(seed);
    let positions =
        (0..n).map(|_| Vector::<D>::from_fn(|a, _| bx.lower()[a] + rng.uniform() * bx.lengths()[a])).collect();
    let masses = (0..n).map(|_| if equal_masses { 0.8 } else { 0.5 + rng.uniform() }).collect();
    ParticleState::new(positions, masses).expect("valid state")
}

/// The internal energy sum_k m_k e(rho_k) of `state`, as the engine observes it.
fn internal_energy<const D: usize>(spam: &mut Engine<D>, state: &ParticleState<D>) -> f64 {
    let mut s = state.clone();
    spam.compute_density(&mut s).expect("density");
    spam.observe(&mut s).expect("observe").potential_energy
}

/// max_i |a_i - (-(1/m_i) dPhi/dx_i)| / max_i |a_i|.
fn acceleration_error<const D: usize>(
    bx: &SimulationBox<D>,
    n: usize,
    seed: u64,
    kind: ListKind,
    equal_masses: bool,
) -> f64 {
    let mut spam = engine(bx, kind);
    let mut state = random_state::<D>(n, bx, seed, equal_masses);
    let mut rates = Rates::<D>::new(n, false);
    spam.compute_rates(&mut state, &mut rates).expect("rates");
    // Densities against a brute-force sum (self term included).
    for i in 0..n {
        let rho: f64 = (0..n)
            .map(|j| state.masses[j] * lucy_w(D, bx.displacement(&state.positions[i], &state.positions[j]).norm()))
            .sum();
        assert!((state.density[i] - rho).abs() < 1e-13 * rho, "{D}D rho_{i} = {}, brute force {rho}", state.density[i]);
    }
    let eps = 1e-5;
    let mut worst: f64 = 0.0;
    let mut largest: f64 = 0.0;
    for i in 0..n {
        for a in 0..D {
            let mut plus = state.clone();
            plus.positions[i][a] += eps;
            let mut minus = state.clone();
            minus.positions[i][a] -= eps;
            let fd = -(internal_energy(&mut spam, &plus) - internal_energy(&mut spam, &minus))
                / (2.0 * eps * state.masses[i]);
            worst = worst.max((rates.accelerations[i][a] - fd).abs());
            largest = largest.max(rates.accelerations[i][a].abs());
        }
    }
    assert!(largest > 1e-3, "accelerations should not all vanish");
    // Momentum: sum m a = 0.
    let total = (0..n).fold(Vector::<D>::zeros(), |f, i| f + rates.accelerations[i] * state.masses[i]);
    assert!(total.norm() < 1e-12 * largest * n as f64, "{D}D {kind:?}: total force {total:?}");
    eprintln!("{D}D {kind:?}: max |a - a_fd| / max |a| = {:.2e}", worst / largest);
    worst / largest
}

#[test]
fn accelerations_are_minus_the_energy_gradient_2d() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(8.0, 7.0)).expect("valid box");
    for kind in [ListKind::Full, ListKind::Half] {
        let e = acceleration_error(&bx, 50, 21, kind, false);
        assert!(e < 1e-6, "2D {kind:?}: relative error {e:.3e}");
    }
}

#[test]
fn accelerations_are_minus_the_energy_gradient_3d() {
    let bx = SimulationBox::<3>::periodic(Vector::<3>::new(7.0, 7.0, 7.5)).expect("valid box");
    for kind in [ListKind::Full, ListKind::Half] {
        let e = acceleration_error(&bx, 70, 22, kind, false);
        assert!(e < 1e-6, "3D {kind:?}: relative error {e:.3e}");
    }
}

#[test]
fn accelerations_with_equal_masses_and_open_axis() {
    let bx = SimulationBox::<2>::new(
        Vector::<2>::new(0.0, -3.0),
        Vector::<2>::new(7.0, 6.0),
        [Boundary::Periodic, Boundary::Open],
    )
    .expect("valid box");
    for kind in [ListKind::Full, ListKind::Half] {
        let e = acceleration_error(&bx, 40, 23, kind, true);
        assert!(e < 1e-6, "{kind:?}: relative error {e:.3e}");
    }
}

#[test]
fn half_and_full_lists_agree() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(9.0, 9.0)).expect("valid box");
    let base = random_state::<2>(80, &bx, 24, false);
    let mut out = Vec::new();
    for kind in [ListKind::Full, ListKind::Half] {
        let mut spam = engine(&bx, kind);
        let mut s = base.clone();
        let mut rates = Rates::<2>::new(s.len(), false);
        spam.compute_rates(&mut s, &mut rates).expect("rates");
        let eval = spam.observe(&mut s).expect("observe");
        out.push((rates.accelerations, s.density, eval));
    }
    let scale = out[0].0.iter().map(|a| a.norm()).fold(0.0, f64::max);
    for (a, b) in out[0].0.iter().zip(&out[1].0) {
        assert!((a - b).norm() < 1e-13 * scale, "full {a:?}, half {b:?}");
    }
    for (a, b) in out[0].1.iter().zip(&out[1].1) {
        assert!((a - b).abs() < 1e-14 * a, "density full {a}, half {b}");
    }
    let (e0, e1) = (out[0].2, out[1].2);
    assert!((e0.potential_energy - e1.potential_energy).abs() < 1e-13 * e0.potential_energy.abs());
    assert!((e0.virial - e1.virial).abs() < 1e-12 * e0.virial.abs(), "virial full {}, half {}", e0.virial, e1.virial);
}
