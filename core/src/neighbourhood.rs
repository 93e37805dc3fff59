//! A box together with the neighbour list over it: what every engine needs to find pairs
//! and keep particles inside their boundaries, held once and shared by both engines.

use crate::error::{CoreError, Result};
use crate::geometry::SimulationBox;
use crate::neighbour::{ListKind, NeighbourList};
use crate::state::ParticleState;
use rayon::prelude::*;

/// The box and the Verlet list over it.
#[derive(Clone, Debug)]
pub struct Neighbourhood<const D: usize> {
    /// The box.
    pub bx: SimulationBox<D>,
    /// The neighbour list.
    pub list: NeighbourList<D>,
}

impl<const D: usize> Neighbourhood<D> {
    /// A neighbourhood for interactions of range `cutoff`.
    pub fn new(bx: SimulationBox<D>, cutoff: f64, skin: f64, kind: ListKind, capacity: Option<usize>) -> Result<Self> {
        Ok(Self { bx, list: NeighbourList::new(cutoff, skin, kind, capacity)? })
    }

    /// Checks that the list covers an interaction of range `range` (`what` names it in the
    /// error).
    pub fn require_range(&self, range: f64, what: &str) -> Result<()> {
        if self.list.cutoff() < range {
            return Err(CoreError::invalid(
                "neighbour cutoff",
                format!("at least {what} {range}, got {}", self.list.cutoff()),
            ));
        }
        Ok(())
    }

    /// Makes the list valid for `state`'s positions (inside a step: no wrapping).
    pub fn prepare(&mut self, state: &ParticleState<D>) -> Result<()> {
        self.list.ensure(&state.positions, &self.bx).map(|_| ())
    }

    /// After a step: reflect particles at walls, then wrap and rebuild if due.
    pub fn end_of_step(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.apply_walls(state)?;
        self.list.maintain(&mut state.positions, &self.bx).map(|_| ())
    }

    /// Mirrors particles that crossed a reflecting wall back inside (reversing their normal
    /// velocity); an error if one is still outside or not finite, which only an unstable run
    /// produces.
    pub fn apply_walls(&self, state: &mut ParticleState<D>) -> Result<()> {
        let walled = self.bx.boundaries().iter().any(|b| b.has_lower_wall() || b.has_upper_wall());
        if !walled {
            // Nothing to reflect: only the check that every coordinate is finite, as one
            // integer reduction over the exponent bits that the compiler vectorises (this
            // runs twice a step over every particle).
            const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
            let non_finite = state
                .positions
                .par_chunks(crate::ELEMENT_PIECE)
                .map(|piece| {
                    let mut flag = 0u64;
                    for x in piece {
                        for c in x.iter() {
                            flag |= u64::from(c.to_bits() & EXPONENT == EXPONENT);
                        }
                    }
                    flag
                })
                .reduce(|| 0, |a, b| a | b);
            if non_finite == 0 {
                return Ok(());
            }
        }
        for (i, (x, v)) in state.positions.iter_mut().zip(state.velocities.iter_mut()).enumerate() {
            if !self.bx.reflect(x, v) || x.iter().any(|c| !c.is_finite()) {
                return Err(CoreError::Unstable {
                    step: state.step,
                    time: state.time,
                    reason: format!(
                        "particle {i} left the box or its position is not finite ({:?}); the time step is probably too large",
                        x.as_slice()
                    ),
                });
            }
        }
        Ok(())
    }
}
