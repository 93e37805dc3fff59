//! Property tests of scene input (issue 10): over arbitrary bytes, over scenes built from the
//! schema's own keys and hostile values, over good scenes with random byte mutations, and over
//! `--set KEY=VALUE` with arbitrary values, loading a scene never panics and finishes in
//! bounded time; a scene that loads and is small enough to build builds its initial state,
//! which is finite.
//!
//! `ISOMORPH_FUZZ_CASES=N` sets the cases per property (default 300) for a longer session.

use isomorph_core::scene::Scene;
use proptest::prelude::*;
use std::time::{Duration, Instant};

/// A hang detector, not a speed test.
const TIME_LIMIT: Duration = Duration::from_secs(5);

fn cases() -> u32 {
    std::env::var("ISOMORPH_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300)
}

fn config() -> ProptestConfig {
    ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() }
}

const GOOD: &str = r#"{
  "dimension": 2,
  "lattice": { "kind": "triangular", "count": 64 },
  "temperature": 0.1,
  "seed": 3,
  "engine": "spam",
  "model": { "kind": "lucy", "h": 3.0 },
  "dt": 0.01,
  "steps": 10,
  "neighbour": { "skin": 0.3, "list": "full" },
  "output": { "every": 5, "thermo_every": 5, "formats": ["extxyz"] }
}"#;

/// Loads `text` as a scene and, when it loads and is small, builds its initial state: no
/// panic, bounded time, and an accepted state is finite.
fn load(text: &str) {
    let start = Instant::now();
    if let Ok(scene) = Scene::from_json(text, "fuzz.json") {
        build_small(&scene);
    }
    assert!(start.elapsed() < TIME_LIMIT, "took {:?} on {text:?}", start.elapsed());
}

fn build_small(scene: &Scene) {
    let small = scene.memory_estimate().is_some_and(|e| e.particles <= 5000.0);
    if !small || scene.initial_state.is_some() {
        return;
    }
    let check = |positions: Vec<f64>, velocities: Vec<f64>| {
        assert!(positions.iter().chain(&velocities).all(|x| x.is_finite()));
    };
    match scene.dimension {
        1 => {
            if let Ok((s, _)) = scene.initial_state::<1>() {
                check(s.positions.iter().map(|x| x[0]).collect(), s.velocities.iter().map(|v| v[0]).collect());
            }
        }
        2 => {
            if let Ok((s, _)) = scene.initial_state::<2>() {
                check(
                    s.positions.iter().flat_map(|x| x.iter().copied()).collect(),
                    s.velocities.iter().flat_map(|v| v.iter().copied()).collect(),
                );
            }
        }
        _ => {
            if let Ok((s, _)) = scene.initial_state::<3>() {
                check(
                    s.positions.iter().flat_map(|x| x.iter().copied()).collect(),
                    s.velocities.iter().flat_map(|v| v.iter().copied()).collect(),
                );
            }
        }
    }
}

/// Keys of the schema and the `--set` aliases.
const KEYS: &[&str] = &[
    "dimension",
    "lattice.count",
    "lattice.cells",
    "lattice.kind",
    "lattice.number_density",
    "temperature",
    "velocities",
    "memory_limit_gib",
    "mass",
    "species_masses",
    "seed",
    "engine",
    "model",
    "model.h",
    "model.kind",
    "dt",
    "steps",
    "stages",
    "stages.0.steps",
    "integrator",
    "boundaries",
    "box.lengths",
    "neighbour.skin",
    "neighbour.list",
    "output.every",
    "output.thermo_every",
    "output.formats",
    "n",
    "h",
    "skin",
    "list",
    "every",
];

/// Values a hostile user would try.
fn hostile_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1e400".to_string()),
        Just("-1e400".to_string()),
        Just("1e-320".to_string()),
        Just("1e300".to_string()),
        Just("-0".to_string()),
        Just("0".to_string()),
        Just("18446744073709551616".to_string()),
        Just("1000000000000".to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        Just("[1e12, 1e12]".to_string()),
        Just("[4294967296, 4294967296]".to_string()),
        Just(r#"{"a": 1, "a": 2}"#.to_string()),
        Just("null".to_string()),
        Just("true".to_string()),
        Just("\"\"".to_string()),
        Just("[[[[[[[[".to_string()),
        any::<i64>().prop_map(|x| x.to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        "[ -~]{0,24}",
    ]
}

/// A byte mutation of a good scene.
fn mutate(text: &str, edits: &[(usize, u8, u8)]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, byte, kind) in edits {
        let at = at % (bytes.len() + 1);
        match kind % 3 {
            0 if at < bytes.len() => bytes[at] = byte,
            1 => bytes.insert(at, byte),
            _ if at < bytes.len() => {
                bytes.remove(at);
            }
            _ => {}
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,400}") {
        load(&text);
    }

    #[test]
    fn mutated_good_scenes_never_panic(edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..6)) {
        load(&mutate(GOOD, &edits));
    }

    #[test]
    fn hostile_overrides_never_panic(sets in prop::collection::vec((prop::sample::select(KEYS), hostile_value()), 1..4)) {
        let start = Instant::now();
        let scene = Scene::from_json(GOOD, "good.json").expect("the good scene loads");
        let overrides: Vec<String> = sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
        if let Ok(changed) = scene.with_overrides(&overrides) {
            build_small(&changed);
        }
        prop_assert!(start.elapsed() < TIME_LIMIT, "took {:?} on {overrides:?}", start.elapsed());
    }

    #[test]
    fn scenes_of_schema_keys_and_hostile_values_never_panic(sets in prop::collection::vec((prop::sample::select(KEYS), hostile_value()), 1..6)) {
        // The same keys and values written into the file itself, top-level and nested.
        let mut value: serde_json::Value = serde_json::from_str(GOOD).expect("good JSON");
        for (key, raw) in &sets {
            let parsed = serde_json::from_str(raw).unwrap_or_else(|_| serde_json::Value::String(raw.clone()));
            let mut at = &mut value;
            let parts: Vec<&str> = key.split('.').collect();
            for part in &parts[..parts.len() - 1] {
                if !at.get(*part).is_some_and(serde_json::Value::is_object) {
                    at[*part] = serde_json::json!({});
                }
                at = &mut at[*part];
            }
            at[parts[parts.len() - 1]] = parsed;
        }
        load(&value.to_string());
    }
}

#[test]
fn the_good_scene_loads_and_builds() {
    let scene = Scene::from_json(GOOD, "good.json").expect("loads");
    let (state, _) = scene.initial_state::<2>().expect("builds");
    assert!(state.len() >= 60);
}
