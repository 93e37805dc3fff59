//! Property tests of the tabulated-EOS reader (issue 10): over arbitrary text, over tables of
//! hostile numbers, and over good tables with random byte mutations, `Tabulated::parse` never
//! panics and finishes in bounded time; a table it accepts gives finite pressures and energies
//! inside its density range.
//!
//! `ISOMORPH_FUZZ_CASES=N` sets the cases per property (default 300) for a longer session.

use isomorph_core::eos::{EquationOfState, Tabulated};
use proptest::prelude::*;
use std::time::{Duration, Instant};

/// A hang detector, not a speed test.
const TIME_LIMIT: Duration = Duration::from_secs(5);

fn config() -> ProptestConfig {
    let cases = std::env::var("ISOMORPH_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

const GOOD: &str = "# rho P\n0.8 -0.128\n1.0 0.0\n1.2 0.288\n1.5 1.125\n2.0 4.0\n";

/// Parses `text`; if accepted, evaluates the table across its range: nothing may panic, take
/// longer than the limit, or give a non-finite value inside the range.
fn check(text: &str) -> Result<(), TestCaseError> {
    let start = Instant::now();
    if let Ok(table) = Tabulated::parse(text, "fuzz.table") {
        let (low, high) = table.domain();
        for k in 0..=16 {
            let rho = low + (high - low) * f64::from(k) / 16.0;
            let p = table.pressure(rho);
            let e = table.specific_energy(rho);
            prop_assert!(p.is_finite() && e.is_finite(), "rho = {rho}: P = {p}, e = {e} in\n{text}");
        }
    }
    prop_assert!(start.elapsed() < TIME_LIMIT, "took {:?}", start.elapsed());
    Ok(())
}

fn hostile_number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:e}")),
        (-3.0f64..3.0).prop_map(|x| format!("{x}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("1e400".to_string()),
        Just("-0".to_string()),
        Just("4.9e-324".to_string()),
        "[0-9eE+.-]{1,12}",
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_text_never_panics(text in "(?s).{0,400}") {
        check(&text)?;
    }

    #[test]
    fn tables_of_hostile_numbers_never_panic(rows in prop::collection::vec((hostile_number(), hostile_number()), 0..12)) {
        let text: String = rows.iter().map(|(a, b)| format!("{a} {b}\n")).collect();
        check(&text)?;
    }

    #[test]
    fn mutated_good_tables_never_panic(edits in prop::collection::vec((0usize..GOOD.len(), any::<u8>()), 1..6)) {
        let mut bytes = GOOD.as_bytes().to_vec();
        for (at, byte) in edits {
            bytes[at] = byte;
        }
        check(&String::from_utf8_lossy(&bytes))?;
    }
}

#[test]
fn the_good_table_is_accepted() {
    assert!(Tabulated::parse(GOOD, "good.table").is_ok());
}
