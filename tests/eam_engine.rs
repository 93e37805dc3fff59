//! The embedded-atom engine and its SPAM twin.
//!
//! - SPAM vs EAM accelerations on jittered configurations: `P = rho^3 - rho0 rho^2` with
//!   m = rho0 = 1 and with m = 0.7, rho0 = 0.55, two species of unequal mass, other EOSs,
//!   2D and 3D, with and without add-ons; to 1e-13 relative (bitwise with unit masses and the
//!   `eos` embedding).
//! - Energy: `E_SPAM` (internal `sum m e`) equals `E_MD` (potential) exactly: the mapping's
//!   constant is 0.
//! - EAM forces against central finite differences of its potential energy.
//! - The converse mapping (`EmbeddingEos`).
//! - setfl files: written, read back identical, the file-driven engine against the analytic
//!   model to the interpolation accuracy, and the SPAM twin of the file; bad files.

use isomorph::core::addons::{AddOns, CorePotential, DensityGradient};
use isomorph::core::eos::{AnyEos, CubicFluid, EquationOfState, LucyFluid, Polytrope, SetflEos, Tait};
use isomorph::core::geometry::SimulationBox;
use isomorph::core::integrator::{Dynamics, Rates};
use isomorph::core::kernel::{Lucy, WeightFunction};
use isomorph::core::neighbour::ListKind;
use isomorph::core::neighbourhood::Neighbourhood;
use isomorph::core::rng::Rng;
use isomorph::core::setfl::Setfl;
use isomorph::core::state::ParticleState;
use isomorph::core::{CoreError, Vector};
use isomorph::md::eam::{EmbeddingForm, setfl_engine, setfl_from_embedding};
use isomorph::md::{
    EamEngine, Embedding, EmbeddingEos, EosEmbedding, KernelDensity, NoPair, SetflGrid, TabulatedEmbedding,
};
use isomorph::spam::SpamEngine;

const H: f64 = 3.0;

/// A unit-spacing lattice of `cells^D` sites, each displaced by up to `jitter` per axis.
fn jittered<const D: usize>(
    cells: usize,
    jitter: f64,
    masses: &[f64],
    seed: u64,
) -> (ParticleState<D>, SimulationBox<D>) {
    let bx = SimulationBox::<D>::periodic(Vector::<D>::from_element(cells as f64)).expect("box");
    let mut rng = Rng::new(seed);
    let n = cells.pow(D as u32);
    let positions: Vec<Vector<D>> = (0..n)
        .map(|mut k| {
            Vector::<D>::from_fn(|_, _| {
                let c = (k % cells) as f64;
                k /= cells;
                (c + 0.5 + jitter * (2.0 * rng.uniform() - 1.0)).rem_euclid(cells as f64)
            })
        })
        .collect();
    let masses = (0..n).map(|i| masses[i % masses.len()]).collect();
    (ParticleState::new(positions, masses).expect("state"), bx)
}

fn hood<const D: usize>(bx: &SimulationBox<D>, cutoff: f64, kind: ListKind) -> Neighbourhood<D> {
    Neighbourhood::new(bx.clone(), cutoff, 0.3, kind, None).expect("neighbourhood")
}

fn addons<const D: usize>(with: bool) -> AddOns<D, Lucy> {
    if !with {
        return AddOns::none();
    }
    AddOns::new(
        Some(CorePotential::new(0.05, 0.9).expect("core")),
        Some(DensityGradient::new(0.4, Lucy::new(D, H).expect("kernel")).expect("gradient")),
    )
}

fn accelerations<const D: usize>(dynamics: &mut impl Dynamics<D>, state: &ParticleState<D>) -> Vec<Vector<D>> {
    let mut s = state.clone();
    let mut rates = Rates::<D>::new(s.len(), false);
    dynamics.compute_rates(&mut s, &mut rates).expect("rates");
    rates.accelerations
}

/// max_i |a_i - b_i| / max_i |a_i|.
fn relative_difference<const D: usize>(a: &[Vector<D>], b: &[Vector<D>]) -> f64 {
    let scale = a.iter().map(|v| v.norm()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    a.iter().zip(b).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max) / scale
}

struct Twin {
    eos_embedding: f64,
    closed_form: f64,
    bitwise: bool,
    energy_offset: f64,
    energy: f64,
}

fn twin<const D: usize, E: EquationOfState + Clone>(
    eos: E,
    masses: &[f64],
    with_addons: bool,
    kind: ListKind,
    cells: usize,
) -> Twin {
    let (state, bx) = jittered::<D>(cells, 0.3, masses, 7);
    let kernel = Lucy::new(D, H).expect("kernel");
    let mut spam = SpamEngine::new(eos.clone(), kernel.clone(), hood(&bx, H, kind))
        .expect("spam")
        .with_addons(addons::<D>(with_addons))
        .expect("addons");
    let mut md = EamEngine::new(
        EosEmbedding::new(eos.clone(), EmbeddingForm::PressureOverRho2),
        KernelDensity::new(kernel.clone()),
        NoPair,
        hood(&bx, H, kind),
    )
    .expect("eam")
    .with_addons(addons::<D>(with_addons))
    .expect("addons");
    let mut closed = EamEngine::new(
        EosEmbedding::new(eos, EmbeddingForm::ClosedForm),
        KernelDensity::new(kernel),
        NoPair,
        hood(&bx, H, kind),
    )
    .expect("eam")
    .with_addons(addons::<D>(with_addons))
    .expect("addons");
    let a_spam = accelerations(&mut spam, &state);
    let a_md = accelerations(&mut md, &state);
    let a_closed = accelerations(&mut closed, &state);

    let mut s1 = state.clone();
    let mut s2 = state.clone();
    let mut rates = Rates::<D>::new(state.len(), false);
    spam.compute_rates(&mut s1, &mut rates).expect("rates");
    let e_spam = spam.observe(&mut s1).expect("observe").potential_energy;
    md.compute_rates(&mut s2, &mut rates).expect("rates");
    let e_md = md.observe(&mut s2).expect("observe").potential_energy;
    assert_eq!(s1.density, s2.density, "the twins' densities are the same sums");
    for (e1, e2) in s1.specific_energy.iter().zip(&s2.specific_energy) {
        assert!((e1 - e2).abs() <= 1e-15 * e1.abs(), "F_i/m_i = e(rho_i)");
    }
    Twin {
        eos_embedding: relative_difference(&a_spam, &a_md),
        closed_form: relative_difference(&a_spam, &a_closed),
        bitwise: a_spam == a_md,
        energy_offset: e_spam - e_md,
        energy: e_spam,
    }
}

#[test]
fn cubic_twin_with_unit_mass_and_density() {
    for kind in [ListKind::Full, ListKind::Half] {
        let t = twin::<2, _>(CubicFluid { rho0: 1.0 }, &[1.0], false, kind, 10);
        eprintln!(
            "m = rho0 = 1, {kind:?}: eos embedding {:.1e} (bitwise {}), closed form {:.1e}, E_SPAM - E_MD = {:e}",
            t.eos_embedding, t.bitwise, t.closed_form, t.energy_offset
        );
        assert!(t.bitwise, "with m = 1 the eos embedding is SPAM's arithmetic");
        assert!(t.closed_form < 1e-13, "{}", t.closed_form);
        assert!(t.closed_form > 0.0, "the closed-form F' rounds differently");
        assert_eq!(t.energy_offset, 0.0);
    }
}

#[test]
fn cubic_twin_with_m_07_and_rho0_055() {
    for (d, t) in [
        (2, twin::<2, _>(CubicFluid { rho0: 0.55 }, &[0.7], false, ListKind::Full, 10)),
        (3, twin::<3, _>(CubicFluid { rho0: 0.55 }, &[0.7], false, ListKind::Full, 7)),
    ] {
        eprintln!(
            "m = 0.7, rho0 = 0.55, {d}D: eos embedding {:.1e}, closed form {:.1e}, E_SPAM - E_MD = {:e} (E = {:.6})",
            t.eos_embedding, t.closed_form, t.energy_offset, t.energy
        );
        assert!(t.eos_embedding < 1e-13 && t.closed_form < 1e-13);
        assert!(t.energy_offset.abs() <= 1e-14 * t.energy.abs());
    }
}

#[test]
fn two_species_of_unequal_mass() {
    for kind in [ListKind::Full, ListKind::Half] {
        for with_addons in [false, true] {
            let t = twin::<2, _>(CubicFluid { rho0: 0.55 }, &[0.7, 1.3], with_addons, kind, 10);
            eprintln!(
                "masses 0.7 / 1.3, {kind:?}, add-ons {with_addons}: eos embedding {:.1e}, closed form {:.1e}, offset {:e}",
                t.eos_embedding, t.closed_form, t.energy_offset
            );
            assert!(t.eos_embedding < 1e-13 && t.closed_form < 1e-13);
            assert!(t.energy_offset.abs() <= 1e-14 * t.energy.abs());
        }
        let t = twin::<3, _>(CubicFluid { rho0: 1.0 }, &[0.7, 1.3], true, kind, 7);
        assert!(t.eos_embedding < 1e-13 && t.closed_form < 1e-13, "3D {} {}", t.eos_embedding, t.closed_form);
    }
}

#[test]
fn other_equations_of_state() {
    let all = [
        AnyEos::Lucy(LucyFluid),
        AnyEos::Polytrope(Polytrope { k: 0.8, gamma: 1.4 }),
        AnyEos::Tait(Tait { b: 0.5, rho0: 1.0, gamma: 7.0 }),
    ];
    for eos in all {
        let t = twin::<2, _>(eos.clone(), &[0.7, 1.3], true, ListKind::Full, 10);
        assert!(
            t.eos_embedding < 1e-13 && t.closed_form < 1e-13,
            "{}: {} {}",
            eos.describe(),
            t.eos_embedding,
            t.closed_form
        );
        assert!(t.energy_offset.abs() <= 1e-14 * t.energy.abs());
    }
}

/// max_i |F_i + dPhi/dx_i| / max |F|, derivatives by central differences.
fn eam_force_error<const D: usize>(masses: &[f64], with_addons: bool, kind: ListKind, cells: usize) -> f64 {
    let (state, bx) = jittered::<D>(cells, 0.3, masses, 3);
    let kernel = Lucy::new(D, H).expect("kernel");
    let mut md = EamEngine::new(
        EosEmbedding::new(CubicFluid { rho0: 0.55 }, EmbeddingForm::ClosedForm),
        KernelDensity::new(kernel),
        NoPair,
        hood(&bx, H, kind),
    )
    .expect("eam")
    .with_addons(addons::<D>(with_addons))
    .expect("addons");
    let a = accelerations(&mut md, &state);
    let forces: Vec<Vector<D>> = a.iter().zip(&state.masses).map(|(a, m)| a * *m).collect();
    let scale = forces.iter().map(|f| f.norm()).fold(0.0, f64::max);
    let step = 1e-5;
    let mut worst = 0.0f64;
    for i in (0..state.len()).step_by(3) {
        for k in 0..D {
            let mut s = state.clone();
            s.positions[i][k] += step;
            let up = md.potential_energy(&mut s).expect("energy");
            s.positions[i][k] -= 2.0 * step;
            let down = md.potential_energy(&mut s).expect("energy");
            worst = worst.max((forces[i][k] + (up - down) / (2.0 * step)).abs() / scale);
        }
    }
    worst
}

#[test]
fn eam_forces_are_minus_the_energy_gradient() {
    for kind in [ListKind::Full, ListKind::Half] {
        let e2 = eam_force_error::<2>(&[0.7, 1.3], false, kind, 10);
        let e2a = eam_force_error::<2>(&[0.7, 1.3], true, kind, 10);
        let e3 = eam_force_error::<3>(&[0.7, 1.3], true, kind, 7);
        eprintln!(
            "EAM force vs finite differences, {kind:?}: 2D {e2:.1e}, 2D with add-ons {e2a:.1e}, 3D with add-ons {e3:.1e}"
        );
        assert!(e2 < 3e-8 && e2a < 3e-8 && e3 < 3e-8);
    }
}

#[test]
fn converse_mapping_gives_the_eos_back() {
    let cubic = CubicFluid { rho0: 0.55 };
    let eos = EmbeddingEos::new(EosEmbedding::new(cubic, EmbeddingForm::PressureOverRho2), 0.7, 0.0).expect("eos");
    for k in 1..50 {
        let rho = 0.05 * k as f64;
        assert!((eos.pressure(rho) - cubic.pressure(rho)).abs() < 1e-14 * cubic.pressure(rho).abs().max(1.0));
        assert!((eos.specific_energy(rho) - cubic.specific_energy(rho)).abs() < 1e-15);
    }
    assert!(EmbeddingEos::new(EosEmbedding::new(cubic, EmbeddingForm::PressureOverRho2), 0.0, 0.0).is_err());
}

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("isomorph-md-eam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// Energy and force differences between the setfl-driven engine and the analytic model.
fn setfl_accuracy<E: EquationOfState + Clone>(
    eos: E,
    mass: f64,
    core: Option<CorePotential>,
    n: usize,
) -> (f64, f64, Setfl) {
    let kernel = Lucy::new(2, H).expect("kernel");
    let grid = SetflGrid { nrho: n, rho_max: 3.0, nr: n };
    let setfl = setfl_from_embedding(
        &EosEmbedding::new(eos.clone(), EmbeddingForm::PressureOverRho2),
        mass,
        &kernel,
        core.as_ref(),
        &grid,
        "test",
    )
    .expect("tables");
    let path = temp_path(&format!("m{mass}-{n}-{}.eam.alloy", core.is_some()));
    setfl.write(&path).expect("write");
    let back = Setfl::read(&path).expect("read");
    assert_eq!(back, setfl, "the file round-trips exactly");

    let (state, bx) = jittered::<2>(10, 0.3, &[mass], 5);
    let cutoff = setfl.cutoff;
    let mut from_file = setfl_engine(&back, "file", hood(&bx, cutoff, ListKind::Full)).expect("engine");
    let mut analytic = EamEngine::new(
        EosEmbedding::new(eos, EmbeddingForm::PressureOverRho2),
        KernelDensity::new(kernel.clone()),
        NoPair,
        hood(&bx, cutoff, ListKind::Full),
    )
    .expect("eam")
    .with_addons(AddOns::new(core, None))
    .expect("addons");
    let a_file = accelerations(&mut from_file, &state);
    let a_model = accelerations(&mut analytic, &state);
    let (mut s1, mut s2) = (state.clone(), state.clone());
    let e_file = from_file.potential_energy(&mut s1).expect("energy");
    let e_model = analytic.potential_energy(&mut s2).expect("energy");
    let w0 = kernel.value(0.0);
    let density_error =
        s1.density.iter().zip(&s2.density).map(|(rho_bar, rho)| (rho_bar + mass * w0 - rho).abs()).fold(0.0, f64::max);
    eprintln!("  setfl m = {mass}, N = {n}: largest |rho_bar + m w(0) - rho| = {density_error:.1e}");
    assert!(density_error < 1e-9, "LAMMPS's host density excludes the self term: {density_error:e}");
    ((e_file - e_model).abs() / e_model.abs(), relative_difference(&a_model, &a_file), setfl)
}

/// The stated accuracy of a setfl file written from a model and read back, as LAMMPS
/// interpolates it (h = 3, 2D, unit-spacing jittered lattice, N = Nrho = Nr points):
///
/// - `F(rho_bar)`: LAMMPS's cubic Hermite with fourth-order slopes is exact for the cubic
///   fluid's quadratic `F` away from the two end nodes, `O(drho^4)` otherwise (polytrope).
/// - `f(r) = m w(r)`: `w` is a quartic in `r`, reproduced to round-off except in the first two
///   intervals (pairs closer than `2 dr`, absent here) and the last two before the cutoff,
///   where LAMMPS's end slopes are first and second order and `w ~ (h - r)^3`: there the
///   slope error is about `|w'''(h)| dr^2 / 6` (`2e-9` at `N = 10^4`), which is what limits
///   forces; values are off by `~1e-13`.
///
/// Measured (relative energy; largest force difference over the largest force):
/// cubic m = rho0 = 1: 2e-15, 1e-12; cubic m = 0.7, rho0 = 0.55 with the core potential in
/// `r phi`: 2e-15, 5e-11; polytrope gamma = 1.4: 0, 6e-12; the same with N = 1000: 4e-12,
/// 1.4e-6. Bounds asserted: energy 1e-12 and force 1e-8 at N = 10^4; 1e-10 and 1e-5 at
/// N = 10^3 (the `dr^2` scaling of the end-interval slope error).
#[test]
fn setfl_round_trip_reproduces_the_model() {
    let core = CorePotential::new(0.05, 0.9).expect("core");
    let cases: Vec<(String, f64, f64, f64, f64)> = vec![
        {
            let (e, f, _) = setfl_accuracy(CubicFluid { rho0: 1.0 }, 1.0, None, 10_000);
            ("cubic, m = rho0 = 1".into(), e, f, 1e-12, 1e-8)
        },
        {
            let (e, f, _) = setfl_accuracy(CubicFluid { rho0: 0.55 }, 0.7, Some(core), 10_000);
            ("cubic m = 0.7 rho0 = 0.55 with core".into(), e, f, 1e-12, 1e-8)
        },
        {
            let (e, f, _) = setfl_accuracy(Polytrope { k: 1.0, gamma: 1.4 }, 1.0, None, 10_000);
            ("polytrope gamma = 1.4".into(), e, f, 1e-12, 1e-8)
        },
        {
            let (e, f, _) = setfl_accuracy(Polytrope { k: 1.0, gamma: 1.4 }, 1.0, None, 1_000);
            ("polytrope gamma = 1.4, Nrho = Nr = 1000".into(), e, f, 1e-10, 1e-5)
        },
    ];
    for (name, e, f, energy_bound, force_bound) in cases {
        eprintln!(
            "setfl {name}: relative energy difference {e:.1e} (bound {energy_bound:e}), force {f:.1e} (bound {force_bound:e})"
        );
        assert!(e < energy_bound && f < force_bound, "{name}: energy {e:e}, force {f:e}");
    }
}

#[test]
fn spam_twin_of_a_setfl_file() {
    // SPAM with the file's EOS (P = rho^2 F'(rho - m w(0))/m) against the file-driven MD.
    let kernel = Lucy::new(2, H).expect("kernel");
    let mass = 0.7;
    let grid = SetflGrid { nrho: 5000, rho_max: 3.0, nr: 10_000 };
    let setfl = setfl_from_embedding(
        &EosEmbedding::new(Polytrope { k: 1.0, gamma: 1.4 }, EmbeddingForm::PressureOverRho2),
        mass,
        &kernel,
        None,
        &grid,
        "t",
    )
    .expect("tables");
    let (state, bx) = jittered::<2>(10, 0.3, &[mass], 9);
    let mut md = setfl_engine(&setfl, "file", hood(&bx, H, ListKind::Full)).expect("engine");
    let eos = SetflEos::new(&setfl, "file").expect("eos");
    isomorph::registry::check_setfl_density(&setfl, &kernel, "file").expect("f = m w");
    let mut spam = SpamEngine::new(eos, kernel, hood(&bx, H, ListKind::Full)).expect("spam");
    let d = relative_difference(&accelerations(&mut spam, &state), &accelerations(&mut md, &state));
    // The two interpolate f(r) (MD) and evaluate w(r) (SPAM): equal to the spline's accuracy.
    eprintln!("SPAM twin of a setfl file: accelerations differ by {d:.1e}");
    assert!(d < 1e-8, "{d:e}");
    // The converse of the tabulated embedding with the self term as offset, at the level of F.
    let tab = TabulatedEmbedding::from_setfl(&setfl, "file")
        .expect("embedding")
        .with_offset(mass * Lucy::new(2, H).expect("k").value(0.0));
    let back = EmbeddingEos::new(tab, mass, 0.0).expect("eos");
    let poly = Polytrope { k: 1.0, gamma: 1.4 };
    for k in 1..20 {
        let rho = 0.2 + 0.1 * k as f64;
        assert!((back.pressure(rho) - poly.pressure(rho)).abs() < 1e-9 * poly.pressure(rho));
    }
}

#[test]
fn host_density_beyond_the_table_is_an_error() {
    let kernel = Lucy::new(2, H).expect("kernel");
    let grid = SetflGrid { nrho: 100, rho_max: 0.5, nr: 100 };
    let setfl = setfl_from_embedding(
        &EosEmbedding::new(CubicFluid { rho0: 1.0 }, EmbeddingForm::PressureOverRho2),
        1.0,
        &kernel,
        None,
        &grid,
        "t",
    )
    .expect("tables");
    let (state, bx) = jittered::<2>(10, 0.1, &[1.0], 1);
    let mut md = setfl_engine(&setfl, "small.eam.alloy", hood(&bx, H, ListKind::Full)).expect("engine");
    let mut s = state.clone();
    let mut rates = Rates::<2>::new(s.len(), false);
    let e = md.compute_rates(&mut s, &mut rates).expect_err("rho_bar ~ 0.83 > 0.5");
    assert!(matches!(e, CoreError::Unstable { .. }) && e.to_string().contains("particle 0"), "{e}");
    // A writer asked for densities outside the EOS's domain says so.
    let table = isomorph::core::eos::Tabulated::parse("0.5 0\n1 1\n2 3\n", "t").expect("table");
    let e = setfl_from_embedding(
        &EosEmbedding::new(table, EmbeddingForm::PressureOverRho2),
        1.0,
        &kernel,
        None,
        &SetflGrid { nrho: 100, rho_max: 1.0, nr: 100 },
        "t",
    )
    .expect_err("rho = m w(0) = 0.18 is below the table");
    assert!(e.to_string().contains("domain"), "{e}");
}

fn parse_err(text: &str) -> (Option<usize>, String) {
    match Setfl::parse(text, "bad.eam.alloy").expect_err("an error") {
        CoreError::Parse { line, message, .. } => (line, message),
        // Not a parse error: a line no test expects, so the caller's assertion fails.
        other => (Some(usize::MAX), format!("expected a parse error, got {other}")),
    }
}

#[test]
fn bad_setfl_files_are_errors_with_their_line() {
    let kernel = Lucy::new(2, H).expect("kernel");
    let grid = SetflGrid { nrho: 12, rho_max: 2.0, nr: 11 };
    let good = setfl_from_embedding(
        &EosEmbedding::new(CubicFluid { rho0: 1.0 }, EmbeddingForm::PressureOverRho2),
        1.0,
        &kernel,
        None,
        &grid,
        "t",
    )
    .expect("tables")
    .to_text()
    .expect("text");
    assert!(Setfl::parse(&good, "good").is_ok());
    let lines: Vec<&str> = good.lines().collect();
    // 12 values of F on lines 7-9 (5, 5, 2), 11 of f(r) on lines 10-12, 11 of r phi on 13-15.
    assert_eq!(lines.len(), 15);

    // One value missing: the file ends early.
    let mut short = lines.clone();
    let last = short.pop().expect("line");
    let (line, m) = parse_err(&(short.join("\n") + "\n"));
    assert_eq!(line, Some(14));
    assert!(m.contains("ends") && m.contains("r*phi"), "{m}");
    let mut cut: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    cut[14] = last.split_whitespace().skip(1).collect::<Vec<_>>().join(" ");
    let (line, m) = parse_err(&(cut.join("\n") + "\n"));
    assert_eq!(line, Some(15));
    assert!(m.contains("only 10 of its 11"), "{m}");
    // One value too many.
    let (line, m) = parse_err(&(good.clone() + "1.0\n"));
    assert_eq!(line, Some(16));
    assert!(m.contains("unexpected"), "{m}");
    // A wrong count in the header shifts the tables: too few values for the announced Nrho.
    let mut wrong: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    wrong[4] = wrong[4].replacen("12 ", "13 ", 1);
    let (line, m) = parse_err(&(wrong.join("\n") + "\n"));
    assert_eq!(line, Some(15));
    assert!(m.contains("Nrho = 13"), "{m}");
    // Non-numbers, with their table and line.
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad[10] = bad[10].replacen(' ', " x1.5 ", 1);
    let (line, m) = parse_err(&(bad.join("\n") + "\n"));
    assert_eq!(line, Some(11));
    assert!(m.contains("x1.5") && m.contains("density"), "{m}");
    let mut nan: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    nan[7] = "nan ".to_string() + &nan[7];
    let (line, m) = parse_err(&(nan.join("\n") + "\n"));
    assert_eq!(line, Some(8));
    assert!(m.contains("not finite"), "{m}");
    // Header lines.
    let mut h: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    h[4] = "12 0.1 11 0.3".into();
    assert_eq!(parse_err(&(h.join("\n") + "\n")).0, Some(5));
    h[4] = "12 0.1 eleven 0.3 3.0".into();
    assert_eq!(parse_err(&(h.join("\n") + "\n")).0, Some(5));
    let mut e2: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    e2[3] = "2 X Y".into();
    let (line, m) = parse_err(&(e2.join("\n") + "\n"));
    assert_eq!(line, Some(4));
    assert!(m.contains("single-element"), "{m}");
    let mut e6: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    e6[5] = "0 -1.0 0 none".into();
    assert_eq!(parse_err(&(e6.join("\n") + "\n")).0, Some(6));
    assert_eq!(parse_err("a\nb\n").0, Some(2));
}

#[test]
fn embeddings_know_their_domain() {
    let e = EosEmbedding::new(CubicFluid { rho0: 1.0 }, EmbeddingForm::PressureOverRho2);
    assert!(e.check_density(0.0).is_err() && e.check_density(f64::NAN).is_err() && e.check_density(0.5).is_ok());
    assert_eq!(e.derivative(0.7, 1.2), 0.7 * CubicFluid { rho0: 1.0 }.pressure_over_rho2(1.2));
}
