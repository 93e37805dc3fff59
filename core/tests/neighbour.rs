//! Neighbour lists against brute force: every pair of particles is tested directly with the
//! box's minimum-image displacement, and the list must hold exactly the pairs closer than
//! `cutoff + skin`, each with the image shift that reproduces the minimum-image
//! displacement. Boxes are small (2 or 3 cells per periodic axis), boundaries mixed.

use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::neighbour::{ListKind, NeighbourList};
use isomorph_core::rng::Rng;
use isomorph_core::{CoreError, Vector};
use proptest::prelude::*;
use std::collections::BTreeMap;

const CUTOFF: f64 = 1.0;
const SKIN: f64 = 0.25;
const REACH: f64 = CUTOFF + SKIN;

fn boundary(code: u8) -> Boundary {
    match code % 5 {
        0 => Boundary::Periodic,
        1 => Boundary::Open,
        2 => Boundary::ReflectingLower,
        3 => Boundary::ReflectingUpper,
        _ => Boundary::Reflecting,
    }
}

/// A box with the given boundary codes and lengths `REACH * factor`, and `n` positions
/// drawn from `seed`: inside the box on walled axes, up to a quarter skin outside on
/// periodic axes (as positions are between wraps), and well beyond on open axes.
fn configuration<const D: usize>(
    codes: [u8; D],
    factors: [f64; D],
    lower: [f64; D],
    n: usize,
    seed: u64,
) -> (SimulationBox<D>, Vec<Vector<D>>) {
    let boundaries: [Boundary; D] = std::array::from_fn(|a| boundary(codes[a]));
    let lengths = Vector::<D>::from_fn(|a, _| REACH * factors[a]);
    let bx = SimulationBox::new(Vector::<D>::from_fn(|a, _| lower[a]), lengths, boundaries).expect("valid box");
    let mut rng = Rng::new(seed);
    let positions = (0..n)
        .map(|_| {
            Vector::<D>::from_fn(|a, _| {
                let (lo, l) = (lower[a], lengths[a]);
                match boundaries[a] {
                    Boundary::Periodic => lo - 0.25 * SKIN + rng.uniform() * (l + 0.5 * SKIN),
                    Boundary::Reflecting => lo + rng.uniform() * l,
                    Boundary::ReflectingLower => lo + rng.uniform() * (l + 1.0),
                    Boundary::ReflectingUpper => lo - 1.0 + rng.uniform() * (l + 1.0),
                    Boundary::Open => lo - 1.0 + rng.uniform() * (l + 2.0),
                }
            })
        })
        .collect();
    (bx, positions)
}

/// The list's entries as a map (i, j) -> shift, failing on duplicates.
fn entries<const D: usize>(list: &NeighbourList<D>, n: usize) -> BTreeMap<(usize, usize), Vector<D>> {
    let mut map = BTreeMap::new();
    for i in 0..n {
        for (j, shift) in list.neighbours_of(i) {
            assert!(j < n, "entry ({i}, {j}) out of range");
            assert!(map.insert((i, j), shift).is_none(), "duplicate entry ({i}, {j})");
        }
    }
    map
}

/// Checks `list` against brute force over all pairs. `require_exact` asks for exactly the
/// pairs within `REACH`; otherwise (a list kept across moves) every pair within `CUTOFF`
/// must be present and entries may be anything the list held at build time.
fn check_against_brute_force<const D: usize>(
    list: &NeighbourList<D>,
    bx: &SimulationBox<D>,
    positions: &[Vector<D>],
    kind: ListKind,
    require_exact: bool,
) -> Result<(), String> {
    let n = positions.len();
    let got = entries(list, n);
    let scale = bx.lengths().iter().fold(1.0f64, |a, &b| a.max(b));
    // Every entry: right kind, shift reproduces the minimum image.
    for (&(i, j), shift) in &got {
        if i == j {
            return Err(format!("self entry ({i}, {i})"));
        }
        if kind == ListKind::Half && got.contains_key(&(j, i)) {
            return Err(format!("half list holds the pair ({i}, {j}) both ways"));
        }
        let via_shift = positions[i] - positions[j] + shift;
        let minimum_image = bx.displacement(&positions[i], &positions[j]);
        // A kept list's entries beyond the cutoff contribute nothing and may have drifted
        // past half a box; within the cutoff the shift must give the minimum image.
        let matters = require_exact || via_shift.norm() < CUTOFF || minimum_image.norm() < CUTOFF;
        if matters && (via_shift - minimum_image).norm() > 1e-12 * scale {
            return Err(format!("({i}, {j}): x_i - x_j + shift = {via_shift:?}, minimum image {minimum_image:?}"));
        }
        if require_exact && via_shift.norm() >= REACH * (1.0 + 1e-12) {
            return Err(format!("({i}, {j}) at {} is beyond cutoff + skin", via_shift.norm()));
        }
    }
    // Every pair within reach (exact) or within the cutoff (always) is present.
    for i in 0..n {
        for j in 0..n {
            if i == j || (kind == ListKind::Half && j < i) {
                continue;
            }
            let r = bx.displacement(&positions[i], &positions[j]).norm();
            // Pairs within rounding of the radius may go either way. A half list holds a
            // pair under either particle (the one in the lower cell).
            let limit = if require_exact { REACH } else { CUTOFF };
            let held = got.contains_key(&(i, j)) || (kind == ListKind::Half && got.contains_key(&(j, i)));
            if r < limit * (1.0 - 1e-12) && !held {
                return Err(format!("pair ({i}, {j}) at distance {r} < {limit} is missing"));
            }
        }
    }
    if kind == ListKind::Full {
        for &(i, j) in got.keys() {
            if !got.contains_key(&(j, i)) {
                return Err(format!("full list holds ({i}, {j}) but not ({j}, {i})"));
            }
        }
    }
    Ok(())
}

fn build_and_check<const D: usize>(
    codes: [u8; D],
    factors: [f64; D],
    lower: [f64; D],
    n: usize,
    seed: u64,
    kind: ListKind,
) -> Result<(), String> {
    let (bx, positions) = configuration(codes, factors, lower, n, seed);
    let mut list = NeighbourList::<D>::new(CUTOFF, SKIN, kind, None).map_err(|e| e.to_string())?;
    list.build(&positions, &bx).map_err(|e| e.to_string())?;
    check_against_brute_force(&list, &bx, &positions, kind, true)?;
    let expected_len: usize = match kind {
        ListKind::Half => (0..n)
            .map(|i| (i + 1..n).filter(|&j| bx.displacement(&positions[i], &positions[j]).norm() < REACH).count())
            .sum(),
        ListKind::Full => (0..n)
            .map(|i| (0..n).filter(|&j| j != i && bx.displacement(&positions[i], &positions[j]).norm() < REACH).count())
            .sum(),
    };
    if list.len() != expected_len {
        return Err(format!("list has {} entries, brute force {expected_len}", list.len()));
    }
    Ok(())
}

fn kind_of(full: bool) -> ListKind {
    if full { ListKind::Full } else { ListKind::Half }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Small boxes: 2 or 3 cells per periodic axis, any mix of boundaries, 2D.
    #[test]
    fn small_boxes_2d(
        codes in prop::array::uniform2(0u8..5),
        factors in prop::array::uniform2(2.0001f64..3.999),
        lower in prop::array::uniform2(-5.0f64..5.0),
        n in 0usize..90,
        seed in any::<u64>(),
        full in any::<bool>(),
    ) {
        let r = build_and_check::<2>(codes, factors, lower, n, seed, kind_of(full));
        prop_assert!(r.is_ok(), "{}", r.err().unwrap_or_default());
    }

    /// Small boxes in 3D.
    #[test]
    fn small_boxes_3d(
        codes in prop::array::uniform3(0u8..5),
        factors in prop::array::uniform3(2.0001f64..3.999),
        lower in prop::array::uniform3(-5.0f64..5.0),
        n in 0usize..120,
        seed in any::<u64>(),
        full in any::<bool>(),
    ) {
        let r = build_and_check::<3>(codes, factors, lower, n, seed, kind_of(full));
        prop_assert!(r.is_ok(), "{}", r.err().unwrap_or_default());
    }

    /// Larger boxes (many cells, coarsened grids on open axes) and denser systems, 2D.
    #[test]
    fn larger_boxes_2d(
        codes in prop::array::uniform2(0u8..5),
        factors in prop::array::uniform2(2.0001f64..12.0),
        n in 50usize..400,
        seed in any::<u64>(),
        full in any::<bool>(),
    ) {
        let r = build_and_check::<2>(codes, factors, [0.0, -1.5], n, seed, kind_of(full));
        prop_assert!(r.is_ok(), "{}", r.err().unwrap_or_default());
    }

    /// 1D, where a periodic axis of 2 cells makes the stencil wrap onto itself.
    #[test]
    fn one_dimension(
        code in 0u8..3,
        factor in 2.0001f64..6.0,
        n in 0usize..40,
        seed in any::<u64>(),
        full in any::<bool>(),
    ) {
        let r = build_and_check::<1>([code], [factor], [0.5], n, seed, kind_of(full));
        prop_assert!(r.is_ok(), "{}", r.err().unwrap_or_default());
    }

    /// A list kept by `ensure` and `maintain` over a random walk always holds every pair
    /// within the cutoff, with the right shift, and `maintain` leaves positions wrapped
    /// whenever it rebuilds.
    #[test]
    fn kept_list_stays_valid_over_a_walk(
        codes in prop::array::uniform2(0u8..5),
        factors in prop::array::uniform2(2.0001f64..5.0),
        n in 2usize..80,
        seed in any::<u64>(),
        full in any::<bool>(),
        step in 0.005f64..0.08,
    ) {
        let kind = kind_of(full);
        let (bx, mut positions) = configuration(codes, factors, [1.0, -2.0], n, seed);
        // Start inside the box on every axis (as a validated state does).
        for x in &mut positions {
            bx.wrap(x);
            for a in 0..2 {
                let (lo, hi) = (bx.lower()[a], bx.upper()[a]);
                if bx.boundaries()[a] != Boundary::Periodic {
                    x[a] = x[a].clamp(lo, hi);
                }
            }
        }
        let mut list = NeighbourList::<2>::new(CUTOFF, SKIN, kind, None).expect("valid list");
        let mut rng = Rng::new(seed ^ 0x5eed);
        let mut velocities: Vec<Vector<2>> =
            (0..n).map(|_| Vector::<2>::new(rng.normal(), rng.normal()) * step).collect();
        list.maintain(&mut positions, &bx).expect("build");
        for _ in 0..60 {
            // A "step": move, check inside the step (ensure only), then end the step.
            for (x, v) in positions.iter_mut().zip(&velocities) {
                *x += *v;
            }
            list.ensure(&positions, &bx).expect("ensure");
            let r = check_against_brute_force(&list, &bx, &positions, kind, false);
            prop_assert!(r.is_ok(), "after ensure: {}", r.err().unwrap_or_default());
            for (x, v) in positions.iter_mut().zip(velocities.iter_mut()) {
                let _ = bx.reflect(x, v);
            }
            let rebuilt = list.maintain(&mut positions, &bx).expect("maintain");
            if rebuilt {
                for x in &positions {
                    for a in 0..2 {
                        if bx.is_periodic(a) {
                            prop_assert!(x[a] >= bx.lower()[a] && x[a] < bx.upper()[a], "not wrapped: {x:?}");
                        }
                    }
                }
                let r = check_against_brute_force(&list, &bx, &positions, kind, true);
                prop_assert!(r.is_ok(), "after a rebuild: {}", r.err().unwrap_or_default());
            }
            let r = check_against_brute_force(&list, &bx, &positions, kind, false);
            prop_assert!(r.is_ok(), "after maintain: {}", r.err().unwrap_or_default());
        }
    }
}

fn square_lattice(side: usize, spacing: f64) -> Vec<Vector<2>> {
    (0..side * side).map(|k| Vector::<2>::new((k % side) as f64 + 0.5, (k / side) as f64 + 0.5) * spacing).collect()
}

#[test]
fn capacity_overflow_is_an_error() {
    // Unit square lattice, reach 1.25: each site has 4 neighbours at distance 1 (the
    // diagonals are at 1.414).
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(10.0, 10.0)).expect("valid box");
    let positions = square_lattice(10, 1.0);
    for kind in [ListKind::Full, ListKind::Half] {
        // Full: 4 each. Half: particle 0 holds all four of its neighbours (all j > 0).
        let per_particle = 4;
        let mut tight = NeighbourList::<2>::new(CUTOFF, SKIN, kind, Some(per_particle - 1)).expect("valid list");
        let err = tight.build(&positions, &bx).expect_err("capacity too small");
        let CoreError::NeighbourOverflow { count, capacity, .. } = err else {
            unreachable!("{kind:?}: expected NeighbourOverflow, got {err:?}")
        };
        assert_eq!(capacity, per_particle - 1);
        assert!(count >= per_particle, "{kind:?}: reported count {count}");
        // Still refuses on the next attempt (no silently half-built list).
        assert!(matches!(tight.ensure(&positions, &bx), Err(CoreError::NeighbourOverflow { .. })));
        let mut enough = NeighbourList::<2>::new(CUTOFF, SKIN, kind, Some(per_particle)).expect("valid list");
        enough.build(&positions, &bx).expect("fits exactly");
        assert_eq!(enough.max_neighbours(), per_particle);
    }
}

#[test]
fn ensure_rebuilds_only_after_half_a_skin() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(8.0, 8.0)).expect("valid box");
    let mut positions = square_lattice(8, 1.0);
    let mut list = NeighbourList::<2>::new(CUTOFF, SKIN, ListKind::Full, None).expect("valid list");
    assert!(list.ensure(&positions, &bx).expect("first build"), "the first ensure builds");
    assert_eq!(list.builds(), 1);
    assert!(!list.ensure(&positions, &bx).expect("no move"), "nothing moved");
    // Just under half the skin: no rebuild, however many times we ask.
    positions[5][0] += 0.49 * SKIN;
    positions[9][1] -= 0.3 * SKIN;
    for _ in 0..3 {
        assert!(!list.ensure(&positions, &bx).expect("ensure"));
    }
    assert_eq!(list.builds(), 1);
    // Just over: rebuild once, then the new reference holds.
    positions[5][0] += 0.02 * SKIN;
    assert!(list.ensure(&positions, &bx).expect("ensure"));
    assert_eq!(list.builds(), 2);
    assert!(!list.ensure(&positions, &bx).expect("ensure"));
    // A diagonal move whose components are each under half a skin but whose length is over.
    positions[20] += Vector::<2>::new(0.4, 0.4) * SKIN;
    assert!(list.ensure(&positions, &bx).expect("ensure"));
    assert_eq!(list.builds(), 3);
    // A change in particle count always rebuilds.
    positions.pop();
    assert!(list.ensure(&positions, &bx).expect("ensure"));
    // invalidate forces one.
    list.invalidate();
    assert!(list.ensure(&positions, &bx).expect("ensure"));
    assert_eq!(list.builds(), 5);
}

#[test]
fn maintain_wraps_into_the_box_when_it_rebuilds() {
    let lower = Vector::<2>::new(-3.0, 2.0);
    let bx = SimulationBox::<2>::new(lower, Vector::<2>::new(8.0, 8.0), [Boundary::Periodic, Boundary::Periodic])
        .expect("valid box");
    let mut positions: Vec<Vector<2>> = square_lattice(8, 1.0).into_iter().map(|x| x + lower).collect();
    let mut list = NeighbourList::<2>::new(CUTOFF, SKIN, ListKind::Full, None).expect("valid list");
    assert!(list.maintain(&mut positions, &bx).expect("first build"));
    // Push two particles across opposite edges by more than half the skin.
    positions[0] += Vector::<2>::new(-0.6, -0.6); // from (-2.5, 2.5) to (-3.1, 1.9): outside
    positions[63] += Vector::<2>::new(0.7, 0.0); // from (4.5, 9.5) to (5.2, 9.5): outside
    assert!(!bx.contains(&positions[0]) && !bx.contains(&positions[63]));
    assert!(list.ensure(&positions, &bx).expect("ensure"), "moved more than half a skin");
    // Inside a step the list is right for the unwrapped positions.
    check_against_brute_force(&list, &bx, &positions, ListKind::Full, true).expect("valid after ensure");
    let unwrapped = positions.clone();
    assert!(list.maintain(&mut positions, &bx).expect("maintain"), "a list built from unwrapped positions is rebuilt");
    for (x, y) in positions.iter().zip(&unwrapped) {
        for a in 0..2 {
            assert!(x[a] >= bx.lower()[a] && x[a] < bx.upper()[a], "{x:?} not wrapped");
        }
        assert!(bx.displacement(x, y).norm() < 1e-12, "wrapping moved a particle: {y:?} -> {x:?}");
    }
    assert!((positions[0] - Vector::<2>::new(4.9, 9.9)).norm() < 1e-12, "{:?}", positions[0]);
    assert!((positions[63] - Vector::<2>::new(-2.8, 9.5)).norm() < 1e-12, "{:?}", positions[63]);
    check_against_brute_force(&list, &bx, &positions, ListKind::Full, true).expect("valid after maintain");
}

#[test]
fn periodic_box_too_small_is_refused() {
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(2.0 * REACH * 0.999, 10.0)).expect("valid box");
    let mut list = NeighbourList::<2>::new(CUTOFF, SKIN, ListKind::Full, None).expect("valid list");
    let err = list.build(&[Vector::<2>::new(0.1, 0.1)], &bx).expect_err("box too small");
    assert!(err.to_string().contains("box.lengths[0]"), "{err}");
    // Exactly twice the radius is accepted and gives the right pairs.
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(2.0 * REACH, 2.0 * REACH)).expect("valid box");
    let positions: Vec<Vector<2>> = (0..30).map(|k| Vector::<2>::new(0.083 * k as f64, 0.0711 * k as f64)).collect();
    list.build(&positions, &bx).expect("fits");
    check_against_brute_force(&list, &bx, &positions, ListKind::Full, true).expect("valid");
}

#[test]
fn rejects_bad_parameters() {
    assert!(NeighbourList::<2>::new(0.0, 0.1, ListKind::Full, None).is_err());
    assert!(NeighbourList::<2>::new(f64::NAN, 0.1, ListKind::Full, None).is_err());
    assert!(NeighbourList::<2>::new(1.0, -0.1, ListKind::Full, None).is_err());
    assert!(NeighbourList::<2>::new(1.0, 0.0, ListKind::Half, None).is_ok());
    let bx = SimulationBox::<2>::new(Vector::<2>::zeros(), Vector::<2>::new(5.0, 5.0), [Boundary::Open; 2])
        .expect("valid box");
    let mut list = NeighbourList::<2>::new(1.0, 0.1, ListKind::Full, None).expect("valid list");
    assert!(list.build(&[Vector::<2>::new(f64::NAN, 0.0)], &bx).is_err(), "non-finite positions on an open axis");
}

/// Positions drawn uniformly in `[lo, hi)` on every axis.
fn cloud<const D: usize>(n: usize, lo: f64, hi: f64, seed: u64) -> Vec<Vector<D>> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| Vector::<D>::from_fn(|_, _| lo + (hi - lo) * rng.uniform())).collect()
}

#[test]
fn a_periodic_box_far_longer_than_the_reach_gets_a_capped_grid() {
    // 1e20 / 1.25 cells per axis would overflow any cell count: the grid is coarsened to
    // O(N) cells and the list is still exact.
    for kind in [ListKind::Full, ListKind::Half] {
        let bx = SimulationBox::<2>::periodic(Vector::<2>::new(1e20, 1e20)).expect("valid box");
        let positions = cloud::<2>(60, 0.0, 6.0, 11);
        let mut list = NeighbourList::<2>::new(CUTOFF, SKIN, kind, None).expect("valid list");
        list.build(&positions, &bx).expect("a huge box builds");
        check_against_brute_force(&list, &bx, &positions, kind, true).expect("exact");
        assert!(!list.is_empty());
        let bx = SimulationBox::<3>::periodic(Vector::<3>::new(1e20, 7.0, 1e20)).expect("valid box");
        let positions = cloud::<3>(80, 0.0, 7.0, 12);
        let mut list = NeighbourList::<3>::new(CUTOFF, SKIN, kind, None).expect("valid list");
        list.build(&positions, &bx).expect("a huge box builds");
        check_against_brute_force(&list, &bx, &positions, kind, true).expect("exact");
    }
}

#[test]
fn one_particle_far_out_on_an_open_axis_gets_a_capped_grid() {
    for far in [1e25, -1e25, 1e300] {
        for kind in [ListKind::Full, ListKind::Half] {
            let bx = SimulationBox::<2>::new(Vector::<2>::zeros(), Vector::<2>::new(8.0, 8.0), [Boundary::Open; 2])
                .expect("valid box");
            let mut positions = cloud::<2>(70, 0.0, 8.0, 13);
            positions.push(Vector::<2>::new(far, 3.0));
            positions.push(Vector::<2>::new(far + far.abs() * 1e-15, 3.5));
            let mut list = NeighbourList::<2>::new(CUTOFF, SKIN, kind, None).expect("valid list");
            list.build(&positions, &bx).expect("a far particle builds");
            check_against_brute_force(&list, &bx, &positions, kind, true).expect("exact");
            let bx = SimulationBox::<3>::new(
                Vector::<3>::zeros(),
                Vector::<3>::new(6.0, 6.0, 6.0),
                [Boundary::Open, Boundary::Periodic, Boundary::Open],
            )
            .expect("valid box");
            let mut positions = cloud::<3>(90, 0.0, 6.0, 14);
            positions.push(Vector::<3>::new(1.0, 2.0, far));
            let mut list = NeighbourList::<3>::new(CUTOFF, SKIN, kind, None).expect("valid list");
            list.build(&positions, &bx).expect("a far particle builds");
            check_against_brute_force(&list, &bx, &positions, kind, true).expect("exact");
        }
    }
}

#[test]
fn a_vanishing_range_gets_a_capped_grid() {
    // h = 1e-300 with no skin: 1e301 cells per axis are asked for; the grid is O(N) cells and
    // the list holds exactly the pairs closer than the range (here the one coincident pair).
    for kind in [ListKind::Full, ListKind::Half] {
        let bx = SimulationBox::<2>::periodic(Vector::<2>::new(10.0, 10.0)).expect("valid box");
        let mut positions = cloud::<2>(200, 0.0, 10.0, 15);
        positions.push(positions[7]);
        let mut list = NeighbourList::<2>::new(1e-300, 0.0, kind, None).expect("valid list");
        list.build(&positions, &bx).expect("a tiny range builds");
        let expected = if kind == ListKind::Full { 2 } else { 1 };
        assert_eq!(list.len(), expected, "{kind:?}: only the coincident pair is within 1e-300");
        let open = SimulationBox::<3>::new(Vector::<3>::zeros(), Vector::<3>::new(4.0, 4.0, 4.0), [Boundary::Open; 3])
            .expect("valid box");
        let positions = cloud::<3>(100, 0.0, 4.0, 16);
        let mut list = NeighbourList::<3>::new(1e-300, 0.0, kind, None).expect("valid list");
        list.build(&positions, &open).expect("a tiny range builds");
        assert!(list.is_empty());
        let mut list = NeighbourList::<3>::new(1e-300, 0.3, kind, None).expect("valid list");
        list.build(&positions, &open).expect("a tiny range with a skin builds");
        for i in 0..positions.len() {
            for (j, shift) in list.neighbours_of(i) {
                assert!((positions[i] - positions[j] + shift).norm() < 0.3 + 1e-12);
            }
        }
    }
}

#[test]
fn dimensions_whose_shift_codes_do_not_fit_a_byte_are_refused() {
    assert!(NeighbourList::<5>::new(1.0, 0.1, ListKind::Full, None).is_ok());
    let err = NeighbourList::<6>::new(1.0, 0.1, ListKind::Full, None).expect_err("3^6 shift codes > 256");
    assert!(err.to_string().contains("dimension"), "{err}");
}

/// The list is held once: its heap stays within an eighth of slack over what its rows need
/// (5 bytes an entry: a u32 index and a u8 shift), plus a fixed few words per particle (its
/// row reference, its block's row record, its reference position; a half list's split),
/// however often it is rebuilt from moved positions and however the rows' sizes change
/// between builds.
/// Holding it twice during a build (as a copy into particle order did) or keeping a
/// doubling's slack fails this.
#[test]
fn the_list_is_held_once_whatever_the_rebuilds() -> Result<(), CoreError> {
    let mut rng = Rng::new(7);
    let side = 60;
    let bx = SimulationBox::<2>::periodic(Vector::<2>::new(side as f64, side as f64))?;
    let mut positions = square_lattice(side, 1.0);
    for kind in [ListKind::Full, ListKind::Half] {
        let mut list = NeighbourList::<2>::new(2.5, 0.3, kind, None)?;
        for round in 0..6 {
            // Shake harder each round: rows change size, and some cells fill up.
            let amplitude = 0.1 * round as f64;
            for x in &mut positions {
                for a in 0..2 {
                    x[a] += amplitude * (rng.uniform() - 0.5);
                }
                bx.wrap(x);
            }
            list.build(&positions, &bx)?;
            let n = positions.len() as f64;
            let needed = 5.0 * list.len() as f64;
            // A half list also keeps its parallel split: each particle's rank, the particle
            // at each rank (u32s) and its slab (a byte).
            let split = if kind == ListKind::Half { 9.0 } else { 0.0 };
            let per_particle = 12.0 + 8.0 + 16.0 + split;
            let bound = 1.125 * needed + 1.125 * per_particle * n + 4096.0;
            let held = list.heap_bytes() as f64;
            assert!(
                held <= bound && held >= needed,
                "{kind:?} round {round}: the list holds {held} bytes for {} entries of {n} particles (bound {bound})",
                list.len()
            );
        }
    }
    Ok(())
}
