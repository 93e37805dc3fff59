//! Determinism across thread counts: the same run on rayon pools of 1 and 2 threads gives
//! the same bits (fixed work split, per-particle sums in list order, serial reductions).

use isomorph::compare::{CompareReport, compare_lucy};
use isomorph::core::integrator::Integrator;
use isomorph::core::scene::{EngineKind, Scene};
use isomorph::core::state::ParticleState;
use isomorph::registry::build_engine;
use isomorph::scenes;

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool").install(f)
}

/// Enough particles that the neighbour build and the pair loops split into several chunks.
fn scene(extra: &[&str]) -> Scene {
    let mut overrides = vec!["n=2000".to_string(), "steps=40".to_string(), "dt=0.05".to_string()];
    overrides.extend(extra.iter().map(|s| s.to_string()));
    scenes::builtin("lucy").expect("built-in scene").with_overrides(&overrides).expect("valid overrides")
}

fn final_state(scene: &Scene, kind: EngineKind) -> (ParticleState<2>, f64) {
    let (mut state, bx) = scene.initial_state::<2>().expect("initial state");
    let mut engine = build_engine::<2>(scene, kind, &bx).expect("engine");
    let mut integrator = Integrator::<2>::new(scene.integrator);
    for _ in 0..scene.steps {
        integrator.step(engine.dynamics.as_mut(), &mut state, scene.dt).expect("step");
    }
    let energy = integrator.evaluate(engine.dynamics.as_mut(), &mut state).expect("evaluate").potential_energy;
    (state, energy)
}

fn bits(values: &[isomorph::core::Vector<2>]) -> Vec<[u64; 2]> {
    values.iter().map(|v| [v[0].to_bits(), v[1].to_bits()]).collect()
}

#[test]
fn engine_runs_are_bitwise_identical_on_1_and_2_threads() {
    for extra in [vec![], vec!["integrator=rk4"], vec!["list=half"], vec!["mass=0.7", "integrator=leapfrog"]] {
        let s = scene(&extra);
        for kind in [EngineKind::Md, EngineKind::Spam] {
            let (one, e1) = on_threads(1, || final_state(&s, kind));
            let (two, e2) = on_threads(2, || final_state(&s, kind));
            assert!(one.len() >= 1500);
            assert_eq!(bits(&one.positions), bits(&two.positions), "{kind:?} {extra:?}: positions differ");
            assert_eq!(bits(&one.velocities), bits(&two.velocities), "{kind:?} {extra:?}: velocities differ");
            assert_eq!(one.density, two.density, "{kind:?} {extra:?}: densities differ");
            assert_eq!(e1.to_bits(), e2.to_bits(), "{kind:?} {extra:?}: energies differ");
        }
    }
}

fn summary(r: &CompareReport) -> (Option<u64>, u64, [u64; 5]) {
    (
        r.first_difference_step,
        r.identical_steps,
        [
            r.max_position_difference.to_bits(),
            r.max_velocity_difference.to_bits(),
            r.energy_md.to_bits(),
            r.energy_spam.to_bits(),
            r.md_relative_energy_drift.to_bits(),
        ],
    )
}

#[test]
fn compare_reports_are_bitwise_identical_on_1_and_2_threads() {
    for extra in [vec![], vec!["mass=0.7"]] {
        let s = scene(&extra);
        let one = on_threads(1, || compare_lucy(&s, &mut |_| {}).expect("compare"));
        let two = on_threads(2, || compare_lucy(&s, &mut |_| {}).expect("compare"));
        assert_eq!(summary(&one), summary(&two), "{extra:?}");
        assert_eq!(one.separation.len(), two.separation.len());
        for (a, b) in one.separation.iter().zip(&two.separation) {
            assert_eq!([a[0].to_bits(), a[1].to_bits()], [b[0].to_bits(), b[1].to_bits()]);
        }
    }
}
