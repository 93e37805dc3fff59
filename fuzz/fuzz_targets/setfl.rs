//! Any bytes as a setfl (`eam/alloy`) file: a value or an error, never a panic, and an accepted
//! file's tables make LAMMPS's splines.
#![no_main]

use isomorph_core::setfl::Setfl;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(s) = Setfl::parse(text, "fuzz.eam.alloy") {
            assert!(s.nrho() >= 5 && s.nr() >= 5 && s.r_phi.len() == s.nr());
            assert!(s.rho_max().is_finite());
            assert!(s.embedding_spline().is_ok() && s.density_spline().is_ok() && s.pair_spline().is_ok());
        }
    }
});
