//! The smooth-particle applied mechanics (SPAM) engines of isomorph.
//!
//! - [`SpamEngine`]: a barotropic fluid, any [`EquationOfState`](isomorph_core::eos::EquationOfState):
//!   densities by summation (self term included), pressures from `P(rho)`, accelerations from
//!   the symmetric equation of motion, with the core's kernel, neighbour lists, boxes and
//!   integrators. It is the exact twin of embedded-atom MD.
//! - [`continuum::ContinuumEngine`]: non-barotropic SPAM with an energy equation, viscosity,
//!   conduction, gravity, damping and image walls.
//!
//! ```
//! use isomorph_core::{kernel::{Lucy, WeightFunction}, geometry::SimulationBox, eos::LucyFluid,
//!     neighbour::ListKind, neighbourhood::Neighbourhood, state::ParticleState, Vector};
//! use isomorph_spam::SpamEngine;
//!
//! let bx = SimulationBox::<2>::periodic(Vector::<2>::new(10.0, 10.0)).unwrap();
//! let hood = Neighbourhood::new(bx, 3.0, 0.3, ListKind::Full, None).unwrap();
//! let kernel = Lucy::new(2, 3.0).unwrap();
//! let w0 = kernel.value(0.0);
//! let mut spam = SpamEngine::new(LucyFluid, kernel, hood).unwrap();
//! let mut state = ParticleState::new(vec![Vector::<2>::new(5.0, 5.0)], vec![1.0]).unwrap();
//! spam.compute_density(&mut state).unwrap();
//! // A lone particle's density is its own self term, m w(0).
//! assert_eq!(state.density[0], w0);
//! ```

pub mod continuum;
pub mod engine;

pub use continuum::{ContinuumEngine, ContinuumPhysics, ImageWalls, WallState};
pub use engine::SpamEngine;
