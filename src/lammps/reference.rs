//! The forces and energy of the initial state that the export checks its potential files
//! against: the engines' own (the model as the twins run it) and the same engines fed with
//! the exported tables as LAMMPS interpolates them. No second physics: both sides are runs
//! of the engines.

use isomorph_core::Result;
use isomorph_core::geometry::SimulationBox;
use isomorph_core::integrator::{Dynamics, Rates};
use isomorph_core::neighbour::ListKind;
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::pairs::sum_pair_scalars;
use isomorph_core::scene::Scene;
use isomorph_core::state::ParticleState;
use isomorph_core::vector::Vector;
use std::collections::BTreeMap;

/// Energy and forces of a model on a configuration, and the largest sum over one particle of
/// the magnitudes of its pair forces (the scale below which its net force is cancellation).
pub struct Fields<const D: usize> {
    /// Potential energy.
    pub energy: f64,
    /// Force on each particle.
    pub forces: Vec<Vector<D>>,
    /// The largest gross pair force of a particle.
    pub gross: f64,
}

/// A full neighbour list over the initial state (whatever list the scene asks for, so that
/// every particle sees all its pairs), and the smallest pair distance within `range`
/// (infinite without pairs).
pub fn full_neighbourhood<const D: usize>(
    scene: &Scene,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    range: f64,
) -> Result<(Neighbourhood<D>, f64)> {
    let mut hood =
        Neighbourhood::new(bx.clone(), range, scene.neighbour.skin, ListKind::Full, scene.neighbour.capacity)?;
    hood.prepare(state)?;
    let range2 = range * range;
    let mut r_min = f64::INFINITY;
    for i in 0..state.len() {
        for (j, shift) in hood.list.neighbours_of(i) {
            let r2 = (state.positions[i] - state.positions[j] + shift).norm_squared();
            if r2 < range2 {
                r_min = r_min.min(r2.sqrt());
            }
        }
    }
    Ok((hood, r_min))
}

/// The forces (`m a`) and potential energy `engine` computes for `state`, with `gross` the
/// gross pair-force scale of the same evaluation (`gross(engine, evaluated state)`).
pub fn engine_fields<const D: usize, E: Dynamics<D>>(
    engine: &mut E,
    state: &ParticleState<D>,
    gross: impl FnOnce(&E, &ParticleState<D>) -> f64,
) -> Result<Fields<D>> {
    let mut s = state.clone();
    let mut rates = Rates::<D>::new(s.len(), engine.evolves_specific_energy());
    engine.compute_rates(&mut s, &mut rates)?;
    let evaluation = engine.observe(&mut s)?;
    let forces = rates.accelerations.iter().zip(&s.masses).map(|(a, m)| *a * *m).collect();
    Ok(Fields { energy: evaluation.potential_energy, forces, gross: gross(engine, &s) })
}

/// The largest over particles of `sum_j |f(i, j, r2)| r`, over a full list: the gross pair
/// force of a pair scalar `f` (force over distance).
pub fn gross_pair_force<const D: usize>(
    hood: &Neighbourhood<D>,
    state: &ParticleState<D>,
    force_over_r: impl Fn(usize, usize, f64) -> f64 + Sync,
) -> f64 {
    let mut gross = vec![0.0; state.len()];
    sum_pair_scalars(&hood.list, &state.positions, |i, j, r2| (force_over_r(i, j, r2) * r2.sqrt()).abs(), &mut gross);
    gross.iter().fold(0.0f64, |a, &b| a.max(b))
}

/// The largest difference of two force fields relative to the largest force of the first,
/// and the relative difference of their energies. `None` for the forces when they vanish
/// by symmetry (a perfect lattice: the largest force below 1e-9 of the gross pair force),
/// where a relative error means nothing.
pub fn field_errors<const D: usize>(exact: &Fields<D>, approx: &Fields<D>) -> (Option<f64>, f64) {
    let scale = exact.forces.iter().fold(0.0f64, |a, f| a.max(f.norm()));
    let diff = exact.forces.iter().zip(&approx.forces).fold(0.0f64, |a, (f, g)| a.max((f - g).norm()));
    let force = (scale > 1e-9 * exact.gross).then(|| relative(diff, scale));
    (force, relative((exact.energy - approx.energy).abs(), exact.energy.abs()))
}

/// Records the initial-state errors in `errors` (or a note when the forces vanish).
pub fn record_initial_errors(
    errors: &mut BTreeMap<String, f64>,
    notes: &mut Vec<String>,
    (force, energy): (Option<f64>, f64),
) {
    match force {
        Some(f) => {
            errors.insert("initial_state_force".to_string(), f);
        }
        None => notes.push(
            "the initial forces vanish by symmetry (a perfect lattice), so their interpolation error is not measured; add lattice.jitter for a force comparison".into(),
        ),
    }
    errors.insert("initial_state_energy".to_string(), energy);
}

/// `err / scale`, or `err` when the scale is 0.
pub fn relative(err: f64, scale: f64) -> f64 {
    if scale > 0.0 { err / scale } else { err }
}
