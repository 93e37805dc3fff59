//! The Lucy-fluid isomorphism (THEORY.md 5.1, 5.3, 5.2): SPAM with P = rho^2/2 against MD
//! with phi = m^2 w on one random configuration, and the `compare lucy` report on a small
//! scene.

use isomorph::compare::{CompareOptions, compare_lucy, compare_twins};
use isomorph::core::Vector;
use isomorph::core::eos::LucyFluid;
use isomorph::core::geometry::{Boundary, SimulationBox};
use isomorph::core::integrator::{Dynamics, Rates};
use isomorph::core::kernel::Lucy;
use isomorph::core::neighbour::ListKind;
use isomorph::core::neighbourhood::Neighbourhood;
use isomorph::core::rng::Rng;
use isomorph::core::state::ParticleState;
use isomorph::md::{LucyPair, MdEngine};
use isomorph::scenes;
use isomorph::spam::SpamEngine;
use std::f64::consts::PI;

const H: f64 = 3.0;

/// THEORY.md 5.5: 40 particles, 2D, h = 3, at random in a box (periodic here, 7 x 7 so that
/// it holds twice the list radius).
fn random_configuration(mass: f64, seed: u64, bx: &SimulationBox<2>) -> ParticleState<2> {
    let mut rng = Rng::new(seed);
    let positions = (0..40)
        .map(|_| {
            Vector::<2>::new(
                bx.lower()[0] + rng.uniform() * bx.lengths()[0],
                bx.lower()[1] + rng.uniform() * bx.lengths()[1],
            )
        })
        .collect();
    let mut s = ParticleState::new(positions, vec![mass; 40]).expect("valid state");
    s.velocities = (0..40).map(|_| Vector::<2>::new(rng.normal(), rng.normal()) * 0.3).collect();
    s
}

struct Twins {
    md_acc: Vec<Vector<2>>,
    spam_acc: Vec<Vector<2>>,
    md_potential: f64,
    spam_internal: f64,
}

fn twins(state: &ParticleState<2>, bx: &SimulationBox<2>, kind: ListKind) -> Twins {
    let kernel = Lucy::new(2, H).expect("valid kernel");
    let hood = || Neighbourhood::new(bx.clone(), H, 0.3, kind, None).expect("valid neighbourhood");
    let mut md = MdEngine::new(LucyPair::new(kernel.clone()), hood()).expect("md");
    let mut spam = SpamEngine::new(LucyFluid, kernel, hood()).expect("spam");
    let n = state.len();
    let (mut s_md, mut s_spam) = (state.clone(), state.clone());
    let (mut r_md, mut r_spam) = (Rates::<2>::new(n, false), Rates::<2>::new(n, false));
    md.compute_rates(&mut s_md, &mut r_md).expect("md rates");
    spam.compute_rates(&mut s_spam, &mut r_spam).expect("spam rates");
    let md_potential = md.observe(&mut s_md).expect("md observe").potential_energy;
    let spam_internal = spam.observe(&mut s_spam).expect("spam observe").potential_energy;
    Twins { md_acc: r_md.accelerations, spam_acc: r_spam.accelerations, md_potential, spam_internal }
}

fn boxes() -> Vec<SimulationBox<2>> {
    vec![
        SimulationBox::<2>::periodic(Vector::<2>::new(7.0, 7.0)).expect("valid box"),
        SimulationBox::<2>::new(Vector::<2>::new(-1.0, 2.0), Vector::<2>::new(7.0, 6.0), [Boundary::Open; 2])
            .expect("valid box"),
    ]
}

#[test]
fn spam_accelerations_equal_md_accelerations() {
    for bx in boxes() {
        for seed in [1, 2, 3] {
            for kind in [ListKind::Full, ListKind::Half] {
                let state = random_configuration(0.7, seed, &bx);
                let t = twins(&state, &bx, kind);
                let scale = t.md_acc.iter().map(|a| a.amax()).fold(0.0, f64::max);
                let worst = t.md_acc.iter().zip(&t.spam_acc).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
                assert!(scale > 1e-3);
                eprintln!("m = 0.7 {kind:?} seed {seed}: max |a_SPAM - a_MD| / max |a| = {:.2e}", worst / scale);
                assert!(
                    worst <= 4.0 * f64::EPSILON * scale,
                    "m = 0.7, {kind:?}, seed {seed}: |a_SPAM - a_MD| = {worst:.3e}, |a| = {scale:.3e} (relative {:.2e})",
                    worst / scale
                );
            }
        }
    }
}

#[test]
fn lucy_twins_are_bitwise_equal_for_any_mass() {
    // SPAM forms the pair force m_i m_j (P_i/rho_i^2 + P_j/rho_j^2)(-w'/r) and MD
    // m_i m_j (-w'/r); with P/rho^2 = 0.5 exactly the bracket is exactly 1, so the two are the
    // same arithmetic, and both divide by m_i.
    for bx in boxes() {
        for (mass, seed) in [(1.0, 4), (1.0, 5), (0.7, 6), (1.3, 7)] {
            for kind in [ListKind::Full, ListKind::Half] {
                let state = random_configuration(mass, seed, &bx);
                let t = twins(&state, &bx, kind);
                assert_eq!(t.md_acc, t.spam_acc, "m = {mass}, {kind:?}, seed {seed}: accelerations differ");
            }
        }
    }
}

#[test]
fn energy_offset_is_the_self_term() {
    // E_SPAM - E_MD = sum_i m_i^2 w(0)/2, with w(0) = 5/(pi h^2) (THEORY.md 5.3).
    let w0 = 5.0 / (PI * H * H);
    for bx in boxes() {
        for (mass, seed) in [(0.7, 6), (1.0, 7), (1.3, 8)] {
            let state = random_configuration(mass, seed, &bx);
            let t = twins(&state, &bx, ListKind::Full);
            let expected = 40.0 * mass * mass * w0 / 2.0;
            let offset = t.spam_internal - t.md_potential;
            assert!(
                ((offset - expected) / expected).abs() < 1e-12,
                "m = {mass}: offset {offset}, expected {expected} (relative error {:.2e})",
                ((offset - expected) / expected).abs()
            );
        }
    }
    // The constant of THEORY.md 5.3: 0.0884194 N for m = 1, h = 3, 2D.
    assert!((w0 / 2.0 - 0.0884194).abs() < 5e-8);
}

#[test]
fn unequal_masses_keep_the_offset() {
    // The offset is sum m_i^2 w(0)/2 also with unequal masses (phi = m_i m_j w).
    let w0 = 5.0 / (PI * H * H);
    let bx = &boxes()[0];
    let mut state = random_configuration(1.0, 9, bx);
    let mut rng = Rng::new(99);
    for m in &mut state.masses {
        *m = 0.5 + rng.uniform();
    }
    let t = twins(&state, bx, ListKind::Full);
    let expected: f64 = state.masses.iter().map(|m| m * m * w0 / 2.0).sum();
    let offset = t.spam_internal - t.md_potential;
    assert!(((offset - expected) / expected).abs() < 1e-12, "offset {offset}, expected {expected}");
    // Accelerations still agree (THEORY.md 5.1 holds with unequal masses).
    let scale = t.md_acc.iter().map(|a| a.amax()).fold(0.0, f64::max);
    let worst = t.md_acc.iter().zip(&t.spam_acc).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
    assert!(worst <= 8.0 * f64::EPSILON * scale, "unequal masses: relative difference {:.2e}", worst / scale);
}

fn small_scene(extra: &[&str]) -> isomorph::core::scene::Scene {
    let mut overrides = vec!["n=200".to_string(), "steps=100".to_string()];
    overrides.extend(extra.iter().map(|s| s.to_string()));
    scenes::builtin("lucy").expect("built-in scene").with_overrides(&overrides).expect("valid overrides")
}

#[test]
fn compare_lucy_unit_mass_is_identical() {
    let report = compare_lucy(&small_scene(&[]), &mut |_| {}).expect("compare runs");
    assert_eq!(report.steps, 100);
    assert!((190..=210).contains(&report.n_particles), "{} particles", report.n_particles);
    assert_eq!(report.first_difference_step, None);
    assert_eq!(report.identical_steps, 100);
    assert_eq!(report.max_position_difference, 0.0);
    assert_eq!(report.max_velocity_difference, 0.0);
    // The expected offset from the report's own particle count, independently of the kernel.
    let expected = report.n_particles as f64 * 5.0 / (2.0 * PI * H * H);
    assert!((report.energy_offset_expected - expected).abs() < 1e-12 * expected);
    assert!(report.energy_offset_relative_error < 1e-12, "{:.3e}", report.energy_offset_relative_error);
    assert!(report.md_relative_energy_drift < 1e-3, "MD drift {:.3e}", report.md_relative_energy_drift);
}

#[test]
fn compare_lucy_half_list_unit_mass_is_identical() {
    let report = compare_lucy(&small_scene(&["list=half"]), &mut |_| {}).expect("compare runs");
    assert_eq!(report.first_difference_step, None);
}

#[test]
fn compare_lucy_mass_07_is_identical_too() {
    let report = compare_lucy(&small_scene(&["mass=0.7"]), &mut |_| {}).expect("compare runs");
    assert_eq!(report.masses, vec![0.7]);
    assert_eq!(report.first_difference_step, None);
    assert_eq!(report.identical_steps, 100);
    let expected = report.n_particles as f64 * 0.49 * 5.0 / (2.0 * PI * H * H);
    assert!((report.energy_offset_expected - expected).abs() < 1e-12 * expected);
    assert!(report.energy_offset_relative_error < 1e-12, "{:.3e}", report.energy_offset_relative_error);
}

#[test]
fn compare_eam_twins_separate_from_round_off_and_stay_close() {
    // The closed-form embedding F' = m (rho - rho0) and SPAM's P/rho^2 = rho - rho0 + rounding
    // are different arithmetic: the twins differ after the first steps, by round-off that
    // grows, but stay far below the spacing over a short run.
    let scene = scenes::builtin("eam")
        .expect("built-in scene")
        .with_overrides(&["n=200".to_string(), "steps=200".to_string()])
        .expect("valid overrides");
    let report = compare_twins(&scene, &CompareOptions::default(), &mut |_| {}).expect("compare runs");
    assert!(report.force_max_relative_difference_t0 < 1e-13, "{:.2e}", report.force_max_relative_difference_t0);
    assert!(report.force_max_relative_difference_t0 > 0.0, "different arithmetic should differ somewhere");
    let first = report.first_difference_step.expect("EAM twins differ by rounding");
    assert_eq!(report.identical_steps, first - 1);
    assert!(
        report.max_position_difference > 0.0 && report.max_position_difference < 1e-8,
        "{:.3e}",
        report.max_position_difference
    );
    assert!(report.energy_offset_relative_error < 1e-10, "{:.3e}", report.energy_offset_relative_error);
}
