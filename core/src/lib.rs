//! The shared core of isomorph: everything the SPAM and MD engines have in common.
//!
//! - [`kernel`]: Lucy's weight function in 1D, 2D and 3D;
//! - [`geometry`]: boxes with periodic, open or reflecting axes;
//! - [`neighbour`] and [`pairs`]: cell + Verlet lists and the pair loops over them;
//! - [`neighbourhood`]: a box with its list, as an engine holds them;
//! - [`state`]: structure-of-arrays particle state;
//! - [`integrator`]: velocity Verlet, leapfrog and RK4 against one [`integrator::Dynamics`] trait;
//! - [`observables`]: energies, temperature, momentum, virial pressure;
//! - [`scene`], [`lattice`]: scene files and initial states;
//! - [`io`]: file formats;
//! - [`run`]: the one run loop, its observers and outputs;
//! - [`model`]: typed models, parsed once when a scene loads;
//! - [`setfl`]: LAMMPS `eam/alloy` potential files and LAMMPS's interpolation of them;
//! - [`eos`]: equations of state, barotropic `P(rho)` and thermal `P(rho, e)`, below both engines;
//! - [`addons`]: Hamiltonian add-ons both twins share (core potential, density-gradient energy).

/// Particles per parallel piece of an element-wise update (kicks, drift, `a = F/m`, per-particle
/// factors): fixed, and each element is computed on its own, so the bits never depend on the
/// number of threads.
pub(crate) const ELEMENT_PIECE: usize = 4096;

pub mod addons;
pub mod eos;
pub mod error;
pub mod fields;
pub mod geometry;
pub mod integrator;
pub mod io;
pub mod kernel;
pub mod lattice;
pub mod model;
pub mod neighbour;
pub mod neighbourhood;
pub mod observables;
pub mod pair_terms;
pub mod pairs;
pub mod rng;
pub mod run;
pub mod scene;
pub mod setfl;
pub mod state;
pub mod vector;

pub use error::{CoreError, Result};
pub use vector::Vector;
