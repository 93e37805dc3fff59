//! Particle state as structure-of-arrays.

use crate::error::{CoreError, Result};
use crate::geometry::SimulationBox;
use crate::vector::Vector;
use rayon::prelude::*;

/// Positions, velocities and masses, plus the per-particle fields the engines fill in.
///
/// `density` and `specific_energy` are written by an engine each time it evaluates the
/// state: for SPAM the smooth-particle density and `e_i`; for MD the same density sum (for
/// comparison) and the particle's share of the potential energy per unit mass.
#[derive(Debug, PartialEq)]
pub struct ParticleState<const D: usize> {
    /// Positions (unwrapped between neighbour-list builds).
    pub positions: Vec<Vector<D>>,
    /// Velocities.
    pub velocities: Vec<Vector<D>>,
    /// Masses.
    pub masses: Vec<f64>,
    /// Per-particle density, as the engine last computed it.
    pub density: Vec<f64>,
    /// Per-particle energy per unit mass, as the engine last computed (or integrated) it.
    pub specific_energy: Vec<f64>,
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
}

/// `clone_from` field by field, into the arrays already held: a run that keeps a copy of
/// every step's state (the last good state of a run that may blow up) then neither allocates
/// nor holds two copies at once (a derived `clone_from` clones the whole state, then drops the
/// old copy).
impl<const D: usize> Clone for ParticleState<D> {
    fn clone(&self) -> Self {
        Self {
            positions: self.positions.clone(),
            velocities: self.velocities.clone(),
            masses: self.masses.clone(),
            density: self.density.clone(),
            specific_energy: self.specific_energy.clone(),
            time: self.time,
            step: self.step,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        copy_into(&mut self.positions, &source.positions);
        copy_into(&mut self.velocities, &source.velocities);
        copy_into(&mut self.masses, &source.masses);
        copy_into(&mut self.density, &source.density);
        copy_into(&mut self.specific_energy, &source.specific_energy);
        self.time = source.time;
        self.step = source.step;
    }
}

/// `target = source`, in the storage `target` holds, copied in parallel pieces when the
/// lengths already agree (a run's copy of every step's state: a serial copy was 2% of a step,
/// on one thread).
fn copy_into<T: Copy + Send + Sync>(target: &mut Vec<T>, source: &[T]) {
    if target.len() == source.len() {
        target.par_chunks_mut(crate::ELEMENT_PIECE).zip(source.par_chunks(crate::ELEMENT_PIECE)).for_each(|(t, s)| {
            t.copy_from_slice(s);
        });
    } else {
        target.clear();
        target.extend_from_slice(source);
    }
}

impl<const D: usize> ParticleState<D> {
    /// A state at rest with the given positions and masses.
    pub fn new(positions: Vec<Vector<D>>, masses: Vec<f64>) -> Result<Self> {
        let n = positions.len();
        if masses.len() != n {
            return Err(CoreError::invalid("masses", format!("one mass per particle ({n}), got {}", masses.len())));
        }
        Ok(Self {
            velocities: vec![Vector::<D>::zeros(); n],
            positions,
            masses,
            density: vec![0.0; n],
            specific_energy: vec![0.0; n],
            time: 0.0,
            step: 0,
        })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Checks that the state can be simulated in `bx`: at least one particle, finite
    /// positive masses, finite positions and velocities, and every particle inside the box
    /// along walled and periodic axes.
    pub fn validate(&self, bx: &SimulationBox<D>) -> Result<()> {
        if self.is_empty() {
            return Err(CoreError::invalid("n", "at least one particle, got 0"));
        }
        for (i, m) in self.masses.iter().enumerate() {
            if !(m.is_finite() && *m >= f64::MIN_POSITIVE) {
                let why =
                    if *m > 0.0 { " (below the smallest normal double 2.2e-308, where 1/m overflows)" } else { "" };
                return Err(CoreError::invalid(
                    format!("mass of particle {i}"),
                    format!("a finite mass > 0, got {m:?}{why}"),
                ));
            }
        }
        for (name, values) in [("density", &self.density), ("specific energy", &self.specific_energy)] {
            if let Some((i, x)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(CoreError::invalid(format!("{name} of particle {i}"), format!("a finite number, got {x}")));
            }
        }
        for (i, (x, v)) in self.positions.iter().zip(&self.velocities).enumerate() {
            if x.iter().any(|c| !c.is_finite()) {
                return Err(CoreError::invalid(
                    format!("position of particle {i}"),
                    format!("finite coordinates, got {:?}", x.as_slice()),
                ));
            }
            if v.iter().any(|c| !c.is_finite()) {
                return Err(CoreError::invalid(
                    format!("velocity of particle {i}"),
                    format!("finite components, got {:?}", v.as_slice()),
                ));
            }
            let kinetic = 0.5 * self.masses[i] * v.norm_squared();
            if !kinetic.is_finite() {
                return Err(CoreError::invalid(
                    format!("velocity of particle {i}"),
                    format!(
                        "a speed whose kinetic energy m v^2/2 a double can hold, got {:?} (m = {})",
                        v.as_slice(),
                        self.masses[i]
                    ),
                ));
            }
            if !bx.contains(x) {
                return Err(CoreError::invalid(
                    format!("position of particle {i}"),
                    format!(
                        "a point inside the box {:?}..{:?} (walled and periodic axes), got {:?}",
                        bx.lower().as_slice(),
                        bx.upper().as_slice(),
                        x.as_slice()
                    ),
                ));
            }
        }
        Ok(())
    }
}
