//! Lattice sums of THEORY.md 2.2, computed by the SPAM engine's density summation in
//! periodic boxes: the unit square lattice and the triangular lattice at number density 1,
//! m = 1, for h = 2 ... 5 (5 digits), and the free-surface rows of a half-plane at h = 3.

use isomorph_core::Vector;
use isomorph_core::eos::LucyFluid;
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::kernel::Lucy;
use isomorph_core::lattice::{Lattice, LatticeKind};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::state::ParticleState;
use isomorph_spam::SpamEngine;

/// The SPAM densities of a lattice block tiling a box with the given boundaries.
fn densities(kind: LatticeKind, cells: [usize; 2], h: f64, boundaries: [Boundary; 2], list: ListKind) -> Vec<f64> {
    let lattice = Lattice::<2>::new(kind, cells, 1.0, Vector::<2>::zeros()).expect("valid lattice");
    let bx = SimulationBox::new(Vector::<2>::zeros(), lattice.extent(), boundaries).expect("valid box");
    let n = lattice.len();
    let mut state = ParticleState::new(lattice.positions(), vec![1.0; n]).expect("valid state");
    let hood = Neighbourhood::new(bx, h, 0.3, list, None).expect("valid neighbourhood");
    let mut spam = SpamEngine::new(LucyFluid, Lucy::new(2, h).expect("valid kernel"), hood).expect("valid engine");
    spam.compute_density(&mut state).expect("density");
    state.density
}

/// THEORY.md 2.2: (h, square, triangular). The triangular entry at h = 4 is 1.0004248 (this
/// engine, and an independent sum over lattice vectors, `direct_lattice_sum` below).
const TABLE: [(f64, f64, f64); 6] = [
    (2.0, 1.02007, 1.01865),
    (2.5, 1.00028, 1.00059),
    (3.0, 1.00293, 1.00223),
    (3.5, 1.00022, 1.00022),
    (4.0, 1.00063, 1.00042),
    (5.0, 1.00028, 1.00009),
];

/// sum over all lattice vectors R of w(|R|), from the closed form of w (THEORY.md 1.1) and
/// the lattice geometry, without the engine, the neighbour list or the box.
fn direct_lattice_sum(kind: LatticeKind, h: f64) -> f64 {
    let w = |r: f64| {
        let x = r / h;
        if x < 1.0 { 5.0 / (std::f64::consts::PI * h * h) * (1.0 + 3.0 * x) * (1.0 - x).powi(3) } else { 0.0 }
    };
    let reach = (2.0 * h).ceil() as i64 + 2;
    let mut total = 0.0;
    for j in -reach..=reach {
        for i in -reach..=reach {
            let (x, y) = match kind {
                LatticeKind::Square => (i as f64, j as f64),
                LatticeKind::Triangular => {
                    let a = (2.0 / 3f64.sqrt()).sqrt();
                    ((i as f64 + 0.5 * j.rem_euclid(2) as f64) * a, j as f64 * a * 3f64.sqrt() / 2.0)
                }
            };
            total += w((x * x + y * y).sqrt());
        }
    }
    total
}

#[test]
fn square_and_triangular_lattice_sums_match_the_table() {
    for (h, square, triangular) in TABLE {
        for list in [ListKind::Full, ListKind::Half] {
            let periodic = [Boundary::Periodic; 2];
            let sq = densities(LatticeKind::Square, [16, 16], h, periodic, list);
            let tri = densities(LatticeKind::Triangular, [16, 18], h, periodic, list);
            // Every site of a perfect periodic lattice is equivalent.
            for rho in &sq {
                assert!((rho - sq[0]).abs() < 1e-13, "square h = {h}: {rho} vs {}", sq[0]);
            }
            for rho in &tri {
                assert!((rho - tri[0]).abs() < 1e-13, "triangular h = {h}: {rho} vs {}", tri[0]);
            }
            let (sq_direct, tri_direct) =
                (direct_lattice_sum(LatticeKind::Square, h), direct_lattice_sum(LatticeKind::Triangular, h));
            assert!((sq[0] - sq_direct).abs() < 1e-12, "square h = {h}: engine {}, direct sum {sq_direct}", sq[0]);
            assert!(
                (tri[0] - tri_direct).abs() < 1e-12,
                "triangular h = {h}: engine {}, direct sum {tri_direct}",
                tri[0]
            );
            assert!(
                (sq[0] - square).abs() < 5e-6,
                "square lattice h = {h} ({list:?}): rho = {:.6}, table {square}",
                sq[0]
            );
            assert!(
                (tri[0] - triangular).abs() < 5e-6,
                "triangular lattice h = {h} ({list:?}): rho = {:.6}, table {triangular}",
                tri[0]
            );
        }
    }
}

#[test]
fn unit_lattices_at_h3() {
    // The two numbers the issue names.
    let sq = densities(LatticeKind::Square, [12, 12], 3.0, [Boundary::Periodic; 2], ListKind::Full);
    let tri = densities(LatticeKind::Triangular, [12, 14], 3.0, [Boundary::Periodic; 2], ListKind::Full);
    assert_eq!(format!("{:.5}", sq[0]), "1.00293");
    assert_eq!(format!("{:.5}", tri[0]), "1.00223");
}

#[test]
fn free_surface_rows_of_a_half_plane() {
    // THEORY.md 2.2: a unit square lattice periodic in x and cut in y, h = 3: outer row
    // 0.7143, second row 0.9641, deeper rows 1.0029. 24 rows, so the middle rows are
    // farther than h from both surfaces.
    for boundary in [Boundary::Open, Boundary::Reflecting] {
        let rho = densities(LatticeKind::Square, [10, 24], 3.0, [Boundary::Periodic, boundary], ListKind::Full);
        let row = |k: usize| rho[k * 10];
        for k in 0..24 {
            for i in 0..10 {
                assert!((rho[k * 10 + i] - row(k)).abs() < 1e-13, "row {k} is not uniform");
            }
        }
        assert!((row(0) - 0.7143).abs() < 5e-5, "{boundary:?}: outer row {}", row(0));
        assert!((row(23) - 0.7143).abs() < 5e-5, "{boundary:?}: outer row {}", row(23));
        assert!((row(1) - 0.9641).abs() < 5e-5, "{boundary:?}: second row {}", row(1));
        assert!((row(12) - 1.0029).abs() < 5e-5, "{boundary:?}: deep row {}", row(12));
    }
}
