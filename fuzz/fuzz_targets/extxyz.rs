//! Any bytes, as an extended-XYZ file in 1, 2 and 3 dimensions, first frame and all frames:
//! the readers return a value or an error, never panic, and what they accept is valid.
#![no_main]

use isomorph_core::io::{ExtxyzFrame, ExtxyzReader, parse_extxyz};
use libfuzzer_sys::fuzz_target;

fn check<const D: usize>(frame: &ExtxyzFrame<D>) {
    let s = &frame.state;
    assert!(!s.is_empty() && s.masses.len() == s.len() && s.velocities.len() == s.len());
    assert!(s.masses.iter().all(|m| m.is_finite() && *m >= f64::MIN_POSITIVE));
    assert!(s.positions.iter().chain(&s.velocities).all(|x| x.iter().all(|c| c.is_finite())));
    let _ = frame.simulation_box();
}

fuzz_target!(|data: &[u8]| {
    for frame in ExtxyzReader::<3, _>::new(data, "fuzz.xyz").flatten() {
        check(&frame);
    }
    for frame in ExtxyzReader::<2, _>::new(data, "fuzz.xyz").flatten() {
        check(&frame);
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(frame) = parse_extxyz::<1>(text, "fuzz.xyz") {
            check(&frame);
        }
    }
});
