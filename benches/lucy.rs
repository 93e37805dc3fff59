//! Criterion benchmarks of the phases of a Lucy-fluid step, N = 20 000, 2D, kT = 0.01 (the
//! `isomorph bench` workload): `cargo bench --bench lucy`, or one phase with
//! `cargo bench --bench lucy -- density`.
//!
//! - `list-build-{full,half}`: a neighbour-list build from scratch;
//! - `density-{full,half}`: the SPAM density sum `rho_i = sum_j m_j w(r_ij)`;
//! - `forces-{md,spam}-{full,half}`: the pair-force pass alone (forces only, as a step runs
//!   it since 2026-12-24; before, it summed the virial too), with the engines' own pair
//!   scalars (MD `-(m_i m_j) w'/r`, SPAM `-(m_i m_j)(P_i/rho_i^2 + P_j/rho_j^2) w'/r`);
//! - `{md,spam}-rates`: an engine's whole `compute_rates` (density, EOS, forces);
//! - `{md,spam}-step`: one velocity-Verlet step of the engine (kicks, drift, rates, list
//!   maintenance), averaged over a stretch of steps so rebuilds are counted at their rate;
//!   `{md,spam}-step` minus `{md,spam}-rates` is what integration and list upkeep cost.

use criterion::{Criterion, criterion_group, criterion_main};
use isomorph::bench::bench_scene;
use isomorph::registry::build_engine;
use isomorph_core::integrator::{Integrator, Rates};
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::neighbour::{ListKind, NeighbourList};
use isomorph_core::pairs::{density_sum, sum_pair_forces};
use isomorph_core::scene::EngineKind;
use isomorph_core::vector::Vector;
use std::hint::black_box;

const N: usize = 20_000;
const H: f64 = 3.0;
const SKIN: f64 = 0.3;

fn kinds() -> [(&'static str, ListKind); 2] {
    [("full", ListKind::Full), ("half", ListKind::Half)]
}

fn phases(c: &mut Criterion) {
    let scene = bench_scene(N, "full").expect("bench scene");
    let (state, bx) = scene.initial_state::<2>().expect("state");
    let kernel = Lucy::new(2, H).expect("kernel");
    let n = state.len();
    let mut group = c.benchmark_group("lucy-20k");
    group.sample_size(20);
    for (name, kind) in kinds() {
        group.bench_function(format!("list-build-{name}"), |b| {
            let mut list = NeighbourList::<2>::new(H, SKIN, kind, None).expect("list");
            b.iter(|| list.build(black_box(&state.positions), &bx).expect("build"));
        });
    }
    for (name, kind) in kinds() {
        let mut list = NeighbourList::<2>::new(H, SKIN, kind, None).expect("list");
        list.build(&state.positions, &bx).expect("build");
        let masses = &state.masses;
        let mut density = vec![0.0; n];
        group.bench_function(format!("density-{name}"), |b| {
            b.iter(|| density_sum(&list, black_box(&state.positions), masses, &kernel, &mut density));
        });
        // P = rho^2/2: P/rho^2 = 1/2 for every particle, as the Lucy SPAM engine has it.
        let factor: Vec<f64> = density.iter().map(|&rho| 0.5 * rho * rho / (rho * rho)).collect();
        let mut forces = vec![Vector::<2>::zeros(); n];
        group.bench_function(format!("forces-md-{name}"), |b| {
            b.iter(|| {
                sum_pair_forces(
                    &list,
                    black_box(&state.positions),
                    |i, j, r2| -(masses[i] * masses[j]) * kernel.derivative_over_r_r2(r2),
                    &mut forces,
                )
            });
        });
        group.bench_function(format!("forces-spam-{name}"), |b| {
            b.iter(|| {
                sum_pair_forces(
                    &list,
                    black_box(&state.positions),
                    |i, j, r2| -((masses[i] * masses[j]) * (factor[i] + factor[j])) * kernel.derivative_over_r_r2(r2),
                    &mut forces,
                )
            });
        });
    }
    for (name, kind) in [("md", EngineKind::Md), ("spam", EngineKind::Spam)] {
        group.bench_function(format!("{name}-rates"), |b| {
            let mut engine = build_engine::<2>(&scene, kind, &bx).expect("engine");
            let mut s = state.clone();
            let mut rates = Rates::<2>::new(s.len(), false);
            engine.dynamics.compute_rates(&mut s, &mut rates).expect("rates");
            b.iter(|| engine.dynamics.compute_rates(black_box(&mut s), &mut rates).expect("rates"));
        });
        group.bench_function(format!("{name}-step"), |b| {
            let mut engine = build_engine::<2>(&scene, kind, &bx).expect("engine");
            let mut s = state.clone();
            let mut integrator = Integrator::<2>::new(scene.integrator);
            // A fresh copy of the starting state every 400 steps keeps the workload the same
            // (a lattice warming up) however many iterations criterion asks for.
            let mut taken = 0;
            b.iter(|| {
                if taken == 400 {
                    s = state.clone();
                    engine.dynamics.neighbourhood_mut().expect("a list").list.invalidate();
                    integrator = Integrator::<2>::new(scene.integrator);
                    taken = 0;
                }
                taken += 1;
                integrator.step(engine.dynamics.as_mut(), black_box(&mut s), scene.dt).expect("step")
            });
        });
    }
    group.finish();
}

criterion_group!(benches, phases);
criterion_main!(benches);
