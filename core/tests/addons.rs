//! The Hamiltonian add-ons (core potential, density-gradient energy): forces against central
//! finite differences of their energy in 2D and 3D with unequal masses, half and full lists
//! agreeing, total force zero (momentum conservation) and total torque zero (angular
//! momentum conservation, open boundaries).

use isomorph_core::Vector;
use isomorph_core::addons::{AddOns, CorePotential, DensityGradient};
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::neighbour::{ListKind, NeighbourList};
use isomorph_core::rng::Rng;

const H: f64 = 3.0;

fn random_positions<const D: usize>(n: usize, bx: &SimulationBox<D>, seed: u64) -> (Vec<Vector<D>>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let positions =
        (0..n).map(|_| Vector::<D>::from_fn(|a, _| bx.lower()[a] + rng.uniform() * bx.lengths()[a])).collect();
    let masses = (0..n).map(|_| 0.5 + rng.uniform()).collect();
    (positions, masses)
}

fn addons<const D: usize>(core: bool, gradient: bool) -> AddOns<D, Lucy> {
    let kernel = Lucy::new(D, H).expect("kernel");
    AddOns::new(
        core.then(|| CorePotential::new(0.3, 1.2).expect("core")),
        gradient.then(|| DensityGradient::new(0.7, kernel).expect("gradient")),
    )
}

fn list<const D: usize>(bx: &SimulationBox<D>, positions: &[Vector<D>], kind: ListKind) -> NeighbourList<D> {
    let mut list = NeighbourList::new(H, 0.5, kind, None).expect("list");
    list.build(positions, bx).expect("build");
    list
}

/// max_i |F_i + dE/dx_i| / max_i |F_i|.
fn force_error<const D: usize>(bx: &SimulationBox<D>, core: bool, gradient: bool, kind: ListKind) -> f64 {
    let (positions, masses) = random_positions::<D>(60, bx, 11);
    let mut add = addons::<D>(core, gradient);
    let mut l = list(bx, &positions, kind);
    add.compute(&l, &positions, &masses);
    let forces = add.forces().to_vec();
    let scale = forces.iter().map(|f| f.norm()).fold(0.0, f64::max);
    assert!(scale > 0.0, "the add-ons exert forces");
    let step = 1e-5;
    let mut worst = 0.0f64;
    for i in 0..positions.len() {
        for a in 0..D {
            let mut p = positions.clone();
            p[i][a] += step;
            l.ensure(&p, bx).expect("list");
            let up = add.energy(&l, &p, &masses);
            p[i][a] -= 2.0 * step;
            l.ensure(&p, bx).expect("list");
            let down = add.energy(&l, &p, &masses);
            let fd = -(up - down) / (2.0 * step);
            worst = worst.max((forces[i][a] - fd).abs() / scale);
        }
    }
    worst
}

#[test]
fn core_force_is_minus_the_energy_gradient() {
    let bx2 = SimulationBox::<2>::periodic(Vector::<2>::new(8.0, 7.0)).expect("box");
    let bx3 = SimulationBox::<3>::periodic(Vector::<3>::new(7.5, 7.2, 7.1)).expect("box");
    for kind in [ListKind::Full, ListKind::Half] {
        let e2 = force_error(&bx2, true, false, kind);
        let e3 = force_error(&bx3, true, false, kind);
        eprintln!("core force vs finite differences, {kind:?}: 2D {e2:.2e}, 3D {e3:.2e}");
        assert!(e2 < 1e-8 && e3 < 1e-8, "{kind:?}: 2D {e2:e}, 3D {e3:e}");
    }
}

#[test]
fn gradient_force_is_minus_the_energy_gradient() {
    let bx2 = SimulationBox::<2>::periodic(Vector::<2>::new(8.0, 7.0)).expect("box");
    let bx3 = SimulationBox::<3>::periodic(Vector::<3>::new(7.5, 7.2, 7.1)).expect("box");
    for kind in [ListKind::Full, ListKind::Half] {
        let e2 = force_error(&bx2, false, true, kind);
        let e3 = force_error(&bx3, false, true, kind);
        let both = force_error(&bx2, true, true, kind);
        eprintln!("gradient force vs finite differences, {kind:?}: 2D {e2:.2e}, 3D {e3:.2e}, with core {both:.2e}");
        assert!(e2 < 1e-8 && e3 < 1e-8 && both < 1e-8, "{kind:?}: 2D {e2:e}, 3D {e3:e}, both {both:e}");
    }
}

#[test]
fn half_and_full_lists_agree() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(8.0, 7.0)).expect("box");
    let (positions, masses) = random_positions::<2>(60, &bx, 5);
    let mut full = addons::<2>(true, true);
    let mut half = addons::<2>(true, true);
    let lf = list(&bx, &positions, ListKind::Full);
    let lh = list(&bx, &positions, ListKind::Half);
    full.compute(&lf, &positions, &masses);
    half.compute(&lh, &positions, &masses);
    let scale = full.forces().iter().map(|f| f.norm()).fold(0.0, f64::max);
    for (a, b) in full.forces().iter().zip(half.forces()) {
        assert!((a - b).norm() < 1e-13 * scale);
    }
    assert!((full.virial() - half.virial()).abs() < 1e-12 * full.virial().abs().max(1.0));
    let (ef, eh) = (full.energy(&lf, &positions, &masses), half.energy(&lh, &positions, &masses));
    assert!((ef - eh).abs() < 1e-13 * ef.abs());
}

/// Total force and torque (about the origin) of the add-ons on an open cluster.
fn force_and_torque<const D: usize>(kind: ListKind) -> (f64, f64, f64) {
    let lengths = Vector::<D>::from_element(7.0);
    let bx = SimulationBox::<D>::new(Vector::<D>::zeros(), lengths, [Boundary::Open; D]).expect("box");
    let (positions, masses) = random_positions::<D>(80, &bx, 3);
    let mut add = addons::<D>(true, true);
    let l = list(&bx, &positions, kind);
    add.compute(&l, &positions, &masses);
    let forces = add.forces();
    let scale = forces.iter().map(|f| f.norm()).fold(0.0, f64::max);
    let total = forces.iter().fold(Vector::<D>::zeros(), |s, f| s + f).norm();
    let mut torque = [0.0f64; 3];
    for (x, f) in positions.iter().zip(forces) {
        let x3 = [x[0], if D > 1 { x[1] } else { 0.0 }, if D > 2 { x[2] } else { 0.0 }];
        let f3 = [f[0], if D > 1 { f[1] } else { 0.0 }, if D > 2 { f[2] } else { 0.0 }];
        torque[0] += x3[1] * f3[2] - x3[2] * f3[1];
        torque[1] += x3[2] * f3[0] - x3[0] * f3[2];
        torque[2] += x3[0] * f3[1] - x3[1] * f3[0];
    }
    let torque = (torque[0] * torque[0] + torque[1] * torque[1] + torque[2] * torque[2]).sqrt();
    (total, torque, scale)
}

#[test]
fn momentum_and_angular_momentum_are_conserved() {
    for kind in [ListKind::Full, ListKind::Half] {
        let (f2, t2, s2) = force_and_torque::<2>(kind);
        let (f3, t3, s3) = force_and_torque::<3>(kind);
        eprintln!(
            "{kind:?}: |sum F| {f2:.1e} / {f3:.1e}, |torque| {t2:.1e} / {t3:.1e} (2D / 3D; max |F| {s2:.2e} / {s3:.2e})"
        );
        // Scale: the largest force times the cluster size (7).
        assert!(f2 < 1e-13 * s2 * 80.0 && f3 < 1e-13 * s3 * 80.0, "{kind:?}: total force {f2:e}, {f3:e}");
        assert!(t2 < 1e-13 * s2 * 7.0 * 80.0 && t3 < 1e-13 * s3 * 7.0 * 80.0, "{kind:?}: torque {t2:e}, {t3:e}");
    }
}

#[test]
fn core_potential_values() {
    let core = CorePotential::new(0.5, 2.0).expect("core");
    assert_eq!(core.energy_r2(0.0), 0.5);
    assert_eq!(core.energy_r2(4.0), 0.0);
    assert_eq!(core.energy_r2(9.0), 0.0);
    assert_eq!(core.force_over_r_r2(5.0), 0.0);
    // -phi'(r)/r = 8 eps/sigma^2 (1 - r^2/sigma^2)^3 at r = 1: 8*0.5/4 * 0.75^3.
    assert!((core.force_over_r_r2(1.0) - 0.75f64.powi(3)).abs() < 1e-15);
    assert!(CorePotential::new(-1.0, 1.0).is_err());
    assert!(CorePotential::new(1.0, 0.0).is_err());
    assert!(CorePotential::new(1.0, f64::NAN).is_err());
    let kernel = Lucy::new(2, H).expect("kernel");
    assert!(DensityGradient::new(f64::INFINITY, kernel.clone()).is_err());
    let add = AddOns::<2, Lucy>::new(Some(core), Some(DensityGradient::new(1.0, kernel.clone()).expect("g")));
    assert_eq!(add.range(), kernel.h().max(2.0));
}
