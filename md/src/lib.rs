//! The molecular-dynamics engines of isomorph.
//!
//! Pair potentials implement [`PairPotential`]; [`MdEngine`] integrates Newton's equations
//! for any of them with the core's integrators, neighbour lists and boxes. [`EamEngine`] does
//! the same for embedded-atom models (any [`Embedding`]), the twins of barotropic SPAM.
//!
//! ```
//! use isomorph_core::{kernel::Lucy, geometry::SimulationBox, neighbour::ListKind,
//!     neighbourhood::Neighbourhood, integrator::{Integrator, IntegratorKind},
//!     state::ParticleState, Vector};
//! use isomorph_md::{LucyPair, MdEngine};
//!
//! let bx = SimulationBox::<2>::periodic(Vector::<2>::new(10.0, 10.0)).unwrap();
//! let hood = Neighbourhood::new(bx, 3.0, 0.3, ListKind::Full, None).unwrap();
//! let mut md = MdEngine::new(LucyPair::new(Lucy::new(2, 3.0).unwrap()), hood).unwrap();
//! let mut state = ParticleState::new(
//!     vec![Vector::<2>::new(4.0, 5.0), Vector::<2>::new(5.0, 5.0)], vec![1.0, 1.0]).unwrap();
//! let mut vv = Integrator::new(IntegratorKind::VelocityVerlet);
//! vv.step(&mut md, &mut state, 0.01).unwrap();
//! // The soft repulsion pushes the pair apart, symmetrically.
//! assert!(state.velocities[0].x < 0.0 && state.velocities[1].x > 0.0);
//! assert_eq!(state.velocities[0].x, -state.velocities[1].x);
//! ```

pub mod eam;
pub mod engine;
pub mod potential;

pub use eam::{
    DensityFunction, EamEngine, Embedding, EmbeddingEos, EosEmbedding, KernelDensity, NoPair, SetflGrid,
    TabulatedDensity, TabulatedEmbedding, TabulatedPair,
};
pub use engine::MdEngine;
pub use potential::{LucyPair, PairPotential};
