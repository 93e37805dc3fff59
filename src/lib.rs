//! isomorph: smooth-particle applied mechanics (SPAM) and molecular dynamics (MD) on one
//! shared core, to show, measure and teach their trajectory isomorphisms.
//!
//! This crate is the facade: it re-exports the [`core`], [`md`] and [`spam`] crates and holds
//! what the command line and the Python package build on: the model registry that turns a
//! scene's model into an engine or its twin ([`registry`]), and the commands, each a use of
//! the core's one run loop: running a scene ([`run`]), the twin comparisons ([`compare`]),
//! Lyapunov exponents ([`lyapunov`]), the benchmark ([`bench`]), the verification problems
//! ([`verification`]), smooth fields of a trajectory ([`fields`]), the LAMMPS deck
//! ([`lammps`]), studies of speed, accuracy and stability over many runs ([`study`]), and a
//! simulation stepped on demand, for the Python package ([`session`]). The `isomorph` binary
//! (`src/main.rs`) only parses arguments and prints.

pub use isomorph_core as core;
pub use isomorph_md as md;
pub use isomorph_spam as spam;

pub mod bench;
pub mod compare;
pub mod fields;
pub mod lammps;
pub mod lyapunov;
pub mod plot;
pub mod registry;
pub mod run;
pub mod scenes;
pub mod session;
pub mod study;
pub mod verification;

/// Dispatches a const-generic function on a runtime dimension.
#[macro_export]
macro_rules! with_dimension {
    ($dim:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $dim {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            d => Err($crate::core::CoreError::invalid("dimension", format!("1, 2 or 3, got {d}"))),
        }
    };
}
