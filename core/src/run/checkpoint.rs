//! Checkpoints: everything the next step of a run depends on, so that a run stopped and
//! resumed writes the bytes an uninterrupted run writes.
//!
//! A step depends on the state (positions, velocities, masses, densities, specific energies,
//! step and time), on what the integrator carries (velocity Verlet's rates were evaluated at
//! predicted velocities, so they cannot be recomputed from the state; leapfrog's staggered
//! velocities), and on the neighbour list: the positions it was built from decide when it is
//! rebuilt next, and the build decides the order of every pair sum. No run draws random
//! numbers after its initial state, so there is no generator state to keep.
//!
//! Every `f64` is stored as its bits (a JSON integer), so nothing depends on how a decimal
//! is parsed back.

use super::Simulation;
use crate::error::{CoreError, Result};
use crate::integrator::{IntegerCells, IntegratorCarry, Rates};
use crate::neighbour::ListUpkeep;
use crate::observables::Thermo;
use crate::state::ParticleState;
use crate::vector::Vector;
use serde::{Deserialize, Serialize};

/// Bits of a list of numbers.
pub fn to_bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|x| x.to_bits()).collect()
}

/// Numbers from their bits.
pub fn from_bits(bits: &[u64]) -> Vec<f64> {
    bits.iter().map(|&b| f64::from_bits(b)).collect()
}

/// Bits of a list of vectors, component after component.
pub fn vectors_to_bits<const D: usize>(values: &[Vector<D>]) -> Vec<u64> {
    values.iter().flat_map(|v| v.iter().map(|x| x.to_bits())).collect()
}

/// Vectors from [`vectors_to_bits`]; `what` names the list in errors.
pub fn vectors_from_bits<const D: usize>(bits: &[u64], what: &str) -> Result<Vec<Vector<D>>> {
    if !bits.len().is_multiple_of(D) {
        return Err(CoreError::invalid(
            format!("checkpoint {what}"),
            format!("{D} components per vector, got {} numbers", bits.len()),
        ));
    }
    Ok(bits.chunks_exact(D).map(|c| Vector::<D>::from_fn(|i, _| f64::from_bits(c[i]))).collect())
}

/// A thermodynamic sample, bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ThermoBits {
    /// Step.
    pub step: u64,
    /// time, kinetic, potential, total, temperature, pressure.
    pub values: [u64; 6],
}

impl From<&Thermo> for ThermoBits {
    fn from(t: &Thermo) -> Self {
        let values = [t.time, t.kinetic, t.potential, t.total, t.temperature, t.pressure].map(f64::to_bits);
        Self { step: t.step, values }
    }
}

impl From<&ThermoBits> for Thermo {
    fn from(t: &ThermoBits) -> Self {
        let [time, kinetic, potential, total, temperature, pressure] = t.values.map(f64::from_bits);
        Self { step: t.step, time, kinetic, potential, total, temperature, pressure }
    }
}

/// A particle state, bit for bit.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StateBits {
    /// Steps taken.
    pub step: u64,
    /// Time.
    pub time: u64,
    /// Positions, `D` numbers each.
    pub positions: Vec<u64>,
    /// Velocities, `D` numbers each.
    pub velocities: Vec<u64>,
    /// Masses.
    pub masses: Vec<u64>,
    /// Densities.
    pub density: Vec<u64>,
    /// Specific energies.
    pub specific_energy: Vec<u64>,
}

impl StateBits {
    /// The bits of `state`.
    pub fn of<const D: usize>(state: &ParticleState<D>) -> Self {
        Self {
            step: state.step,
            time: state.time.to_bits(),
            positions: vectors_to_bits(&state.positions),
            velocities: vectors_to_bits(&state.velocities),
            masses: to_bits(&state.masses),
            density: to_bits(&state.density),
            specific_energy: to_bits(&state.specific_energy),
        }
    }

    /// The state again; an error if the lists disagree in length.
    pub fn state<const D: usize>(&self) -> Result<ParticleState<D>> {
        let positions = vectors_from_bits::<D>(&self.positions, "positions")?;
        let n = positions.len();
        let velocities = vectors_from_bits::<D>(&self.velocities, "velocities")?;
        for (what, len) in [
            ("velocities", velocities.len()),
            ("masses", self.masses.len()),
            ("density", self.density.len()),
            ("specific_energy", self.specific_energy.len()),
        ] {
            if len != n {
                return Err(CoreError::invalid(
                    format!("checkpoint {what}"),
                    format!("one per particle ({n}), got {len}"),
                ));
            }
        }
        let mut state = ParticleState::new(positions, from_bits(&self.masses))?;
        state.velocities = velocities;
        state.density = from_bits(&self.density);
        state.specific_energy = from_bits(&self.specific_energy);
        state.step = self.step;
        state.time = f64::from_bits(self.time);
        Ok(state)
    }
}

/// What a simulation carries into its next step besides its state: the integrator's carry
/// and the neighbour list's upkeep, bit for bit.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CarryBits {
    /// Held accelerations.
    pub accelerations: Vec<u64>,
    /// Held energy rates.
    pub energy_rates: Vec<u64>,
    /// The held rates belong to the current state's step.
    pub primed: bool,
    /// The engine's last evaluation was at the current state.
    pub rates_current: bool,
    /// Leapfrog's staggered velocities.
    pub half_velocities: Vec<u64>,
    /// Leapfrog's staggered energies.
    pub half_energies: Vec<u64>,
    /// The neighbour list, if the engine holds one.
    pub list: Option<UpkeepBits>,
    /// The reversible leapfrog's integers, flattened per particle and axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integers: Option<IntegerBits>,
}

/// The reversible leapfrog's integer state (`IntegerCells`), flattened.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct IntegerBits {
    /// The time step, as bits.
    pub dt: u64,
    /// Grid positions.
    pub positions: Vec<i64>,
    /// Half-step velocities in cells per step.
    pub steps: Vec<i64>,
    /// Last kicks.
    pub kicks: Vec<i64>,
}

fn flatten<const D: usize>(cells: &[[i64; D]]) -> Vec<i64> {
    cells.iter().flatten().copied().collect()
}

fn unflatten<const D: usize>(flat: &[i64], what: &str) -> Result<Vec<[i64; D]>> {
    if !flat.len().is_multiple_of(D) {
        return Err(CoreError::invalid(
            format!("checkpoint {what}"),
            format!("a multiple of {D} integers, got {}", flat.len()),
        ));
    }
    Ok(flat.chunks_exact(D).map(|c| std::array::from_fn(|a| c[a])).collect())
}

/// A neighbour list's upkeep, bit for bit.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct UpkeepBits {
    /// Built at all.
    pub built: bool,
    /// Positions of the last build.
    pub reference: Vec<u64>,
    /// Built from unwrapped positions.
    pub built_unwrapped: bool,
    /// Largest displacement at the last upkeep.
    pub last_displacement: u64,
}

impl CarryBits {
    /// What `sim` carries.
    pub fn of<const D: usize>(sim: &Simulation<D>) -> Self {
        let carry = sim.integrator.carry();
        let list = sim.engine.dynamics.neighbourhood().map(|hood| {
            let upkeep = hood.list.upkeep();
            UpkeepBits {
                built: upkeep.built,
                reference: vectors_to_bits(&upkeep.reference),
                built_unwrapped: upkeep.built_unwrapped,
                last_displacement: upkeep.last_displacement.to_bits(),
            }
        });
        Self {
            accelerations: vectors_to_bits(&carry.rates.accelerations),
            energy_rates: to_bits(&carry.rates.energy_rates),
            primed: carry.primed,
            rates_current: carry.rates_current,
            half_velocities: vectors_to_bits(&carry.half_velocities),
            half_energies: to_bits(&carry.half_energies),
            list,
            integers: carry.integers.as_ref().map(|g| IntegerBits {
                dt: g.dt.to_bits(),
                positions: flatten(&g.positions),
                steps: flatten(&g.steps),
                kicks: flatten(&g.kicks),
            }),
        }
    }

    /// Puts the carry into `sim` (built for the same stage, holding the checkpoint's state).
    pub fn restore<const D: usize>(&self, sim: &mut Simulation<D>) -> Result<()> {
        let carry = IntegratorCarry {
            rates: Rates {
                accelerations: vectors_from_bits::<D>(&self.accelerations, "accelerations")?,
                energy_rates: from_bits(&self.energy_rates),
            },
            primed: self.primed,
            rates_current: self.rates_current,
            half_velocities: vectors_from_bits::<D>(&self.half_velocities, "half_velocities")?,
            half_energies: from_bits(&self.half_energies),
            integers: match &self.integers {
                Some(bits) => Some(IntegerCells {
                    dt: f64::from_bits(bits.dt),
                    positions: unflatten::<D>(&bits.positions, "integer positions")?,
                    steps: unflatten::<D>(&bits.steps, "integer velocities")?,
                    kicks: unflatten::<D>(&bits.kicks, "integer kicks")?,
                }),
                None => None,
            },
        };
        if carry.rates.accelerations.len() != sim.state.len() {
            return Err(CoreError::invalid(
                "checkpoint accelerations",
                format!("one per particle ({}), got {}", sim.state.len(), carry.rates.accelerations.len()),
            ));
        }
        sim.integrator.restore_carry(&*sim.engine.dynamics, carry)?;
        match (&self.list, sim.engine.dynamics.neighbourhood_mut()) {
            (Some(bits), Some(hood)) => {
                let upkeep = ListUpkeep {
                    built: bits.built,
                    reference: vectors_from_bits::<D>(&bits.reference, "neighbour reference")?,
                    built_unwrapped: bits.built_unwrapped,
                    last_displacement: f64::from_bits(bits.last_displacement),
                };
                let crate::neighbourhood::Neighbourhood { bx, list } = hood;
                list.restore_upkeep(&upkeep, bx)
            }
            (None, None) => Ok(()),
            _ => Err(CoreError::invalid(
                "checkpoint",
                "a checkpoint of the same engine (one holds a neighbour list, the other not)",
            )),
        }
    }
}

/// Where a loop stopped part way, for [`run_loop_resumed`](super::run_loop_resumed): the
/// samples so far (the first is the loop's start, the reference of the energy drift), the
/// largest drift and the warnings given.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LoopProgress {
    /// Steps taken in the loop.
    pub steps: u64,
    /// Samples so far.
    pub thermo: Vec<ThermoBits>,
    /// Largest relative energy drift so far.
    pub max_relative_energy_drift: u64,
    /// Warnings given.
    pub warnings: Vec<String>,
}
