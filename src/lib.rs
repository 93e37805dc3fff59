//! isomorph: smooth-particle applied mechanics (SPAM) and molecular dynamics (MD) on one
//! shared core, to show, measure and teach their trajectory isomorphisms.
//!
//! This crate is the facade: it re-exports the [`core`], [`md`] and [`spam`] crates and holds
//! what the command line builds on: turning a scene into an engine ([`engines`]), running it
//! ([`run`]), the twin comparisons ([`compare`]) and the benchmark ([`bench`]).

pub use isomorph_core as core;
pub use isomorph_md as md;
pub use isomorph_spam as spam;

pub mod bench;
pub mod compare;
pub mod engines;
pub mod fields;
pub mod lammps;
pub mod lyapunov;
pub mod plot;
pub mod run;
pub mod scenes;
pub mod validate;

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
