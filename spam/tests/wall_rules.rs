//! The image-temperature rules of walls with a temperature (`model.walls.image_temperature`,
//! THEORY.md 9.4) on a strongly stratified layer: the Rayleigh-Benard case `Delta T/T_m = 1.5`
//! (`T_b = 1.75`, `T_t = 0.25`, `g L/T_m = 1.5`: the conduction state's density is uniform) of
//! papers/rayleigh-benard, with Lucy's kernel at `h = 4`, one-pass viscosity and conduction.
//!
//! - The rules' formulas: the geometric rule `T_w^2/T` (its geometric mean with the source is
//!   `T_w`), the split rule's pressure the positive one's.
//! - The layer starts on its conduction profile with the rows within `h` of the cold wall made
//!   hotter than `2 T_w`: the linear rule `2 T_w - T` stops at once (a negative image energy);
//!   the split rule runs, and its images conduct with `2 T_w - T` (negative) while their
//!   pressure stays positive.
//! - Left to relax, the split-rule layer holds both wall temperatures: the heat the wall
//!   images exchange with the reals (summed here from the engine's own image temperatures)
//!   comes in at the bottom and goes out at the top at the conduction rate, and the profile's
//!   line meets the wall temperatures.

use isomorph_core::Vector;
use isomorph_core::eos::{AnyThermalEos, IdealGas};
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::integrator::{Dynamics, Integrator, IntegratorKind, Rates};
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::lattice::{Lattice, LatticeKind};
use isomorph_core::model::{ImageTemperature, Viscosity, ViscousOperator};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::state::ParticleState;
use isomorph_spam::continuum::{
    ContinuumEngine, ContinuumPhysics, ImageWalls, InitialEnergy, WallState, image_temperature, image_temperature_of,
    image_temperature_slope_of,
};

const H: f64 = 4.0;
const T_BOTTOM: f64 = 1.75;
const T_TOP: f64 = 0.25;
const KAPPA: f64 = 2.0;

type Engine = ContinuumEngine<2, AnyThermalEos, Lucy>;

/// The layer: a triangular lattice of 10 x 18 sites at number density 1 (height 16.75),
/// periodic across, image walls below (hot) and above (cold), gravity `1.5 T_m/L`.
fn layer(rule: ImageTemperature) -> (Engine, ParticleState<2>, f64) {
    let lattice = Lattice::<2>::new(LatticeKind::Triangular, [10, 18], 1.0, Vector::<2>::zeros()).expect("lattice");
    let extent = lattice.extent();
    let height = extent[1];
    let bx =
        SimulationBox::<2>::new(Vector::<2>::zeros(), extent, [Boundary::Periodic, Boundary::Reflecting]).expect("box");
    let hood = Neighbourhood::new(bx, H, 0.3, ListKind::Full, None).expect("neighbourhood");
    let physics = ContinuumPhysics {
        viscosity: Some(Viscosity { shear: 1.0, bulk: 0.0, operator: ViscousOperator::OnePass }),
        conductivity: Some(KAPPA),
        conduction_operator: ViscousOperator::OnePass,
        gravity: Some(Vector::<2>::new(0.0, -(T_BOTTOM - T_TOP) / height)),
        ..Default::default()
    };
    let eos = AnyThermalEos::IdealGas(IdealGas { gamma: 2.0 });
    let wall = |t: f64| WallState { velocity: Vector::<2>::zeros(), temperature: Some(t), slip: false };
    let walls = ImageWalls { axis: 1, lower: Some(wall(T_BOTTOM)), upper: Some(wall(T_TOP)), image_rule: rule };
    let engine = ContinuumEngine::new(eos, Lucy::new(2, H).expect("kernel"), hood, physics, InitialEnergy::AsGiven)
        .expect("engine")
        .with_image_walls(walls)
        .expect("walls");
    let positions = lattice.positions();
    let n = positions.len();
    let mut state = ParticleState::new(positions, vec![1.0; n]).expect("state");
    // The conduction profile (gamma = 2: e = T), the rows within h of the cold wall 0.6 hotter:
    // between 0.85 and 1.21 there, above 2 T_top = 0.5.
    state.specific_energy = state
        .positions
        .iter()
        .map(|x| {
            let linear = T_BOTTOM - (T_BOTTOM - T_TOP) * x[1] / height;
            if height - x[1] < H { linear + 0.6 } else { linear }
        })
        .collect();
    (engine, state, height)
}

fn rates(engine: &mut Engine, state: &mut ParticleState<2>) -> isomorph_core::Result<Rates<2>> {
    let mut rates = Rates::<2>::new(state.len(), true);
    engine.compute_rates(state, &mut rates)?;
    Ok(rates)
}

/// The heat each wall's images give the reals per unit time, by the one-pass pair sum
/// `m_i 2 kappa m_j (w'/r)(T_i - T_j)/(rho_i rho_j)` (THEORY.md 8.14) over real `i` and image
/// `j`: the images rebuilt here (the mirror point, the source's mass and density), their
/// temperatures the engine's (`temperatures()` after the reals, in the engine's order: each
/// real's lower image, then its upper one). Returns (bottom in, top out).
fn wall_heat(engine: &Engine, state: &ParticleState<2>, height: f64) -> (f64, f64) {
    let n = state.len();
    let temperatures = engine.temperatures();
    let kernel = engine.kernel();
    let width = engine.neighbourhood().bx.lengths()[0];
    let mut images = Vec::new();
    for (i, x) in state.positions.iter().enumerate() {
        if x[1] < H {
            images.push((i, Vector::<2>::new(x[0], -x[1]), false));
        }
        if height - x[1] < H {
            images.push((i, Vector::<2>::new(x[0], 2.0 * height - x[1]), true));
        }
    }
    assert_eq!(images.len(), temperatures.len() - n, "the engine's image count");
    let (mut bottom, mut top) = (0.0, 0.0);
    for (k, &(j, y, upper)) in images.iter().enumerate() {
        let t_image = temperatures[n + k];
        for (i, x) in state.positions.iter().enumerate() {
            let mut dx = x[0] - y[0];
            dx -= width * (dx / width).round();
            let r2 = dx * dx + (x[1] - y[1]).powi(2);
            if r2 >= H * H {
                continue;
            }
            let (mi, mj, rho_i, rho_j) = (state.masses[i], state.masses[j], state.density[i], state.density[j]);
            let heat =
                mi * 2.0 * KAPPA * mj * kernel.derivative_over_r_r2(r2) * (temperatures[i] - t_image) / (rho_i * rho_j);
            if upper { top -= heat } else { bottom += heat }
        }
    }
    (bottom, top)
}

#[test]
fn geometric_and_split_rules_formulas() {
    let tw = 0.25;
    for t in [0.05, 0.25, 0.3, 0.49, 1.0, 7.0] {
        let g = image_temperature_of(ImageTemperature::Geometric, tw, t);
        assert!(g > 0.0 && ((g * t).sqrt() - tw).abs() < 1e-15, "geometric at {t}: {g}");
        let numeric = (image_temperature_of(ImageTemperature::Geometric, tw, t * (1.0 + 1e-7)) - g) / (t * 1e-7);
        let slope = image_temperature_slope_of(ImageTemperature::Geometric, tw, t);
        assert!((numeric - slope).abs() < 1e-5 * slope.abs(), "geometric slope at {t}: {numeric} vs {slope}");
        // The split rule's images have the positive rule's energy, and conduct along the line.
        assert_eq!(image_temperature_of(ImageTemperature::Split, tw, t), image_temperature(tw, t));
        assert_eq!(image_temperature_slope_of(ImageTemperature::Split, tw, t), -1.0);
        assert_eq!(image_temperature_of(ImageTemperature::Linear, tw, t), 2.0 * tw - t);
    }
}

#[test]
fn the_linear_rule_stops_where_the_split_rule_runs() {
    let (mut linear, mut state, height) = layer(ImageTemperature::Linear);
    let err = rates(&mut linear, &mut state.clone()).expect_err("images colder than 0 K");
    assert!(err.to_string().contains("specific energy"), "{err}");

    let (mut split, _, _) = layer(ImageTemperature::Split);
    rates(&mut split, &mut state).expect("the split rule's images have a positive energy");
    let n = state.len();
    let temperatures = split.temperatures();
    let hot_sources: Vec<f64> =
        state.positions.iter().zip(&temperatures[..n]).filter(|(x, _)| height - x[1] < H).map(|(_, &t)| t).collect();
    assert!(hot_sources.iter().all(|&t| t > 2.0 * T_TOP), "the start is hot next to the cold wall");
    let mut expected: Vec<f64> = hot_sources.iter().map(|t| 2.0 * T_TOP - t).collect();
    let mut negative: Vec<f64> = temperatures[n..].iter().copied().filter(|&t| t < 0.0).collect();
    expected.sort_by(f64::total_cmp);
    negative.sort_by(f64::total_cmp);
    assert_eq!(negative.len(), expected.len(), "one image below 0 per hot source");
    for (a, b) in negative.iter().zip(&expected) {
        assert!((a - b).abs() < 1e-12, "conduction temperature {a} of an image, expected 2 T_w - T = {b}");
    }
}

#[test]
fn the_split_rule_holds_both_wall_temperatures_at_strong_stratification() {
    let (mut engine, mut state, height) = layer(ImageTemperature::Split);
    let width = engine.neighbourhood().bx.lengths()[0];
    let conduction = KAPPA * (T_BOTTOM - T_TOP) / height * width;
    let mut integrator = Integrator::<2>::new(IntegratorKind::VelocityVerlet);
    // 600 time units, 2.1 diffusion times L^2 rho c_p/kappa (the slowest mode decays by e^-21).
    let dt = 0.2;
    for _ in 0..3000 {
        integrator.step(&mut engine, &mut state, dt).expect("step");
    }
    integrator.evaluate(&mut engine, &mut state).expect("evaluate");
    let (bottom, top) = wall_heat(&engine, &state, height);
    let (nu_bottom, nu_top) = (bottom / conduction, top / conduction);
    assert!((nu_bottom - nu_top).abs() < 0.01, "heat in {nu_bottom}, out {nu_top} (Nu)");
    assert!((nu_bottom - 1.0).abs() < 0.03 && (nu_top - 1.0).abs() < 0.03, "Nu {nu_bottom}, {nu_top}");
    // The profile's least-squares line meets the wall temperatures.
    let n = state.len() as f64;
    let temperatures = &engine.temperatures()[..state.len()];
    let (sy, st) = (state.positions.iter().map(|x| x[1]).sum::<f64>(), temperatures.iter().sum::<f64>());
    let (my, mt) = (sy / n, st / n);
    let sxy: f64 = state.positions.iter().zip(temperatures).map(|(x, t)| (x[1] - my) * (t - mt)).sum();
    let sxx: f64 = state.positions.iter().map(|x| (x[1] - my).powi(2)).sum();
    let slope = sxy / sxx;
    let (at_bottom, at_top) = (mt - slope * my, mt + slope * (height - my));
    let dt_wall = T_BOTTOM - T_TOP;
    // (The geometric rule T_w^2/T, whose images are hotter than the line's, leaves the top wall
    // at 0.264, 0.9% of Delta T off, and Nu = 0.986; the split rule 0.2499.)
    assert!((at_bottom - T_BOTTOM).abs() < 0.003 * dt_wall, "T at the bottom wall {at_bottom}");
    assert!((at_top - T_TOP).abs() < 0.003 * dt_wall, "T at the top wall {at_top}");
    let hottest = temperatures.iter().copied().fold(0.0, f64::max);
    assert!(hottest < T_BOTTOM, "no particle hotter than the hot wall: {hottest}");
}
