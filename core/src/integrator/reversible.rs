//! The bit-reversible leapfrog (Levesque and Verlet 1993; THEORY.md 11.5): positions and
//! velocities are integers on a fixed grid, the accelerations are rounded onto the same grid,
//! and the step is the leapfrog in integer arithmetic:
//!
//! ```text
//! X_{n+1} = X_n + V_{n+1/2},     A_{n+1} = round(a(x_{n+1}) dt^2 / dx),     V_{n+3/2} = V_{n+1/2} + A_{n+1}
//! ```
//!
//! `X` counts grid cells `dx` from the box's lower corner and `V` is the displacement of the
//! next step in cells. Integer addition is exact, so the map is a bijection whose inverse is
//! itself with `V` negated: reversing the velocities and taking `n` steps returns the start
//! bit for bit, however chaotic the flow, as long as `a` is the same function of the
//! positions on the way back (it is, up to the last bit of a floating-point force, which the
//! rounding absorbs unless the force lies within an ulp of a half-cell boundary).
//!
//! The reported (synchronous) velocity is `v_n = (V_{n+1/2} - A_n/2) dx/dt`, computed as
//! `(2V - A) dx/(2 dt)`: negating it and starting again gives `V' = A_n - V_{n+1/2} =
//! -V_{n-1/2}`, the exact reversal.
//!
//! The grid along each axis is `L/2^40` of the box length `L`, so a periodic axis holds
//! exactly `2^40` cells and wrapping is integer arithmetic; without a box the grid is
//! `2^-34`. Reflecting walls (a floating-point reflection is not on the grid) and rates that
//! depend on the velocities (whose integer form would not be reversible) are refused.

use super::{Dynamics, Rates};
use crate::error::{CoreError, Result};
use crate::state::ParticleState;
use crate::vector::Vector;

/// Cells per box length along each axis.
const GRID_BITS: i32 = 40;
/// The grid spacing without a box.
const FREE_GRID_BITS: i32 = -34;
/// Integers beyond this magnitude are refused (an f64 holds integers exactly below 2^53).
const LIMIT: f64 = 4_503_599_627_370_496.0; // 2^52

/// What the reversible leapfrog carries between steps: the integer state.
#[derive(Clone, Debug)]
pub(super) struct IntegerState<const D: usize> {
    origin: Vector<D>,
    /// Grid spacing per axis.
    spacing: [f64; D],
    /// `dt^2/dx` per axis: acceleration to cells.
    kick_factor: [f64; D],
    /// `dx/(2 dt)` per axis: `2V - A` to velocity.
    velocity_factor: [f64; D],
    /// Cells per box length along periodic axes (`None`: not periodic).
    period: [Option<i64>; D],
    lengths: Vector<D>,
    dt: f64,
    positions: Vec<[i64; D]>,
    /// `V_{n+1/2}`.
    steps: Vec<[i64; D]>,
    /// `A_n`.
    kicks: Vec<[i64; D]>,
}

/// The reversible leapfrog's integers (grid positions, half-step velocities, last kicks) and
/// the time step they were made for: what a checkpoint must keep of it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IntegerCells<const D: usize> {
    /// The time step of the grid's velocity and kick factors.
    pub dt: f64,
    /// Positions in cells from the box's lower corner.
    pub positions: Vec<[i64; D]>,
    /// `V_{n+1/2}`, cells per step.
    pub steps: Vec<[i64; D]>,
    /// `A_n`, cells per step squared.
    pub kicks: Vec<[i64; D]>,
}

/// Why the reversible leapfrog cannot run `dynamics`, if it cannot.
pub(super) fn refusal<const D: usize>(dynamics: &(impl Dynamics<D> + ?Sized)) -> Option<CoreError> {
    if dynamics.rates_depend_on_velocity() {
        return Some(CoreError::invalid(
            "integrator",
            "an engine whose rates depend on the positions only for reversible-leapfrog (MD, barotropic SPAM, the Lucy fluid); this engine's rates depend on the velocities or specific energies (viscosity, conduction, an energy equation or a drag), whose integer form is not reversible: use velocity-verlet, leapfrog or rk4",
        ));
    }
    if let Some(hood) = dynamics.neighbourhood()
        && let Some(axis) = (0..D).find(|&a| {
            let b = hood.bx.boundaries()[a];
            b.has_lower_wall() || b.has_upper_wall()
        })
    {
        return Some(CoreError::invalid(
            "integrator",
            format!(
                "periodic or open boundaries for reversible-leapfrog (a reflection at a wall is floating-point arithmetic, off the integer grid); axis {axis} has a reflecting wall"
            ),
        ));
    }
    None
}

/// `value` (in grid cells) rounded to an integer, or an error naming particle `i`.
fn to_cells<const D: usize>(value: f64, what: &str, i: usize, state: &ParticleState<D>) -> Result<i64> {
    if value.is_finite() && value.abs() < LIMIT {
        Ok(value.round() as i64)
    } else {
        Err(CoreError::Unstable {
            step: state.step,
            time: state.time,
            reason: format!(
                "particle {i}'s {what} is {value} grid cells, not a finite integer the reversible grid can hold; the time step is probably too large"
            ),
        })
    }
}

impl<const D: usize> IntegerState<D> {
    /// The integer state of `state` for steps of `dt`: positions rounded to the grid (and
    /// written back, so the state holds exactly what the integers say), the rates at those
    /// positions, and the half-step velocities from the state's velocities.
    pub(super) fn start(
        dynamics: &mut (impl Dynamics<D> + ?Sized),
        state: &mut ParticleState<D>,
        rates: &mut Rates<D>,
        dt: f64,
    ) -> Result<Self> {
        if let Some(refused) = refusal(dynamics) {
            return Err(refused);
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::invalid("dt", format!("a finite time step > 0, got {dt}")));
        }
        let mut grid = Self::grid(dynamics, dt, state.len());
        for (i, x) in state.positions.iter().enumerate() {
            let mut cells = [0i64; D];
            for a in 0..D {
                // Not wrapped here: between list builds positions may lie outside a
                // periodic box, and the list's image shifts expect them where they are.
                cells[a] = to_cells((x[a] - grid.origin[a]) / grid.spacing[a], "position", i, state)?;
            }
            grid.positions.push(cells);
        }
        grid.write_positions(state);
        dynamics.compute_rates(state, rates)?;
        grid.kicks = grid.round_kicks(rates, state)?;
        for (i, v) in state.velocities.iter().enumerate() {
            let mut half = [0i64; D];
            for a in 0..D {
                // v = (2V - A) dx/(2 dt), so 2V = round(v/factor) + A.
                let twice = to_cells(v[a] / grid.velocity_factor[a], "velocity", i, state)? + grid.kicks[i][a];
                half[a] = twice.div_euclid(2);
            }
            grid.steps.push(half);
        }
        grid.write_velocities(state);
        Ok(grid)
    }

    /// The empty grid for `dynamics`' box and steps of `dt`, with room for `n` particles.
    fn grid(dynamics: &(impl Dynamics<D> + ?Sized), dt: f64, n: usize) -> Self {
        let (origin, lengths, period, spacing) = match dynamics.neighbourhood() {
            Some(hood) => {
                let bx = &hood.bx;
                let lengths = *bx.lengths();
                let spacing: [f64; D] = std::array::from_fn(|a| lengths[a] * 2f64.powi(-GRID_BITS));
                let period: [Option<i64>; D] = std::array::from_fn(|a| bx.is_periodic(a).then_some(1i64 << GRID_BITS));
                (*bx.lower(), lengths, period, spacing)
            }
            None => (Vector::<D>::zeros(), Vector::<D>::zeros(), [None; D], [2f64.powi(FREE_GRID_BITS); D]),
        };
        Self {
            origin,
            kick_factor: std::array::from_fn(|a| dt * dt / spacing[a]),
            velocity_factor: std::array::from_fn(|a| spacing[a] / (2.0 * dt)),
            spacing,
            period,
            lengths,
            dt,
            positions: Vec::with_capacity(n),
            steps: Vec::with_capacity(n),
            kicks: Vec::with_capacity(n),
        }
    }

    /// The integers a checkpoint keeps: everything else is the grid of the box and `dt`.
    pub(super) fn cells(&self) -> IntegerCells<D> {
        IntegerCells {
            dt: self.dt,
            positions: self.positions.clone(),
            steps: self.steps.clone(),
            kicks: self.kicks.clone(),
        }
    }

    /// The integer state a checkpoint kept, on the grid of `dynamics`' box.
    pub(super) fn from_cells(dynamics: &(impl Dynamics<D> + ?Sized), cells: IntegerCells<D>) -> Result<Self> {
        let n = cells.positions.len();
        if cells.steps.len() != n || cells.kicks.len() != n {
            return Err(CoreError::invalid(
                "checkpoint integers",
                format!("as many half-step velocities and kicks as positions ({n})"),
            ));
        }
        let mut grid = Self::grid(dynamics, cells.dt, n);
        grid.positions = cells.positions;
        grid.steps = cells.steps;
        grid.kicks = cells.kicks;
        Ok(grid)
    }

    /// Whether this integer state was made for steps of `dt` and `n` particles.
    pub(super) fn fits(&self, n: usize, dt: f64) -> bool {
        self.positions.len() == n && self.dt == dt
    }

    fn write_positions(&self, state: &mut ParticleState<D>) {
        for (x, cells) in state.positions.iter_mut().zip(&self.positions) {
            for a in 0..D {
                x[a] = self.origin[a] + cells[a] as f64 * self.spacing[a];
            }
        }
    }

    fn write_velocities(&self, state: &mut ParticleState<D>) {
        for ((v, half), kick) in state.velocities.iter_mut().zip(&self.steps).zip(&self.kicks) {
            for a in 0..D {
                v[a] = (2 * half[a] - kick[a]) as f64 * self.velocity_factor[a];
            }
        }
    }

    fn round_kicks(&self, rates: &Rates<D>, state: &ParticleState<D>) -> Result<Vec<[i64; D]>> {
        let mut kicks = Vec::with_capacity(rates.accelerations.len());
        for (i, acc) in rates.accelerations.iter().enumerate() {
            let mut k = [0i64; D];
            for a in 0..D {
                k[a] = to_cells(acc[a] * self.kick_factor[a], "acceleration", i, state)?;
            }
            kicks.push(k);
        }
        Ok(kicks)
    }

    /// One step: drift by `V`, rates at the new grid positions, kick by the rounded rates.
    pub(super) fn step(
        &mut self,
        dynamics: &mut (impl Dynamics<D> + ?Sized),
        state: &mut ParticleState<D>,
        rates: &mut Rates<D>,
    ) -> Result<()> {
        for (i, (x, v)) in self.positions.iter_mut().zip(&self.steps).enumerate() {
            for a in 0..D {
                let moved = x[a].checked_add(v[a]).filter(|c| (*c as f64).abs() < LIMIT);
                x[a] = moved.ok_or_else(|| CoreError::Unstable {
                    step: state.step,
                    time: state.time,
                    reason: format!(
                        "particle {i} left the reversible integer grid; the time step is probably too large"
                    ),
                })?;
            }
        }
        self.write_positions(state);
        dynamics.after_drift(state)?;
        dynamics.compute_rates(state, rates)?;
        self.kicks = self.round_kicks(rates, state)?;
        for (v, k) in self.steps.iter_mut().zip(&self.kicks) {
            for a in 0..D {
                v[a] += k[a];
            }
        }
        self.write_velocities(state);
        Ok(())
    }

    /// After the engine's end of step: a periodic wrap moved some positions by a box length;
    /// the same wrap in integers (exactly `2^40` cells), then the grid positions written back.
    pub(super) fn follow_wrap(&mut self, state: &mut ParticleState<D>) {
        for (x, cells) in state.positions.iter().zip(self.positions.iter_mut()) {
            for a in 0..D {
                let Some(p) = self.period[a] else { continue };
                let on_grid = self.origin[a] + cells[a] as f64 * self.spacing[a];
                if x[a] != on_grid {
                    let jumps = ((on_grid - x[a]) / self.lengths[a]).round() as i64;
                    cells[a] -= jumps * p;
                }
            }
        }
        self.write_positions(state);
    }
}
