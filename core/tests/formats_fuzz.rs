//! Property tests of the file readers: over arbitrary bytes, over lines built from the
//! formats' own words, and over good files with random mutations, the extended-XYZ and setfl
//! readers never panic, finish in bounded time, and whatever they accept is a valid state;
//! and whatever the writer writes reads back bit for bit.
//!
//! `ISOMORPH_FUZZ_CASES=N` sets the cases per property (default 400) for a longer session.

use isomorph_core::Vector;
use isomorph_core::geometry::{Boundary, SimulationBox};
use isomorph_core::io::{
    ExtxyzFrame, ExtxyzReader, extxyz_frame, extxyz_frame_with_forces, parse_extxyz, parse_extxyz_frames,
};
use isomorph_core::setfl::Setfl;
use isomorph_core::state::ParticleState;
use proptest::prelude::*;
use std::time::{Duration, Instant};

/// A hang detector, not a speed test: inputs are a few kB, parses take microseconds.
const TIME_LIMIT: Duration = Duration::from_secs(2);

fn cases() -> u32 {
    std::env::var("ISOMORPH_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(400)
}

/// What an accepted frame must satisfy.
fn check_frame<const D: usize>(frame: &ExtxyzFrame<D>) {
    let s = &frame.state;
    assert!(!s.is_empty());
    assert_eq!(s.velocities.len(), s.len());
    assert_eq!(s.masses.len(), s.len());
    assert!(s.masses.iter().all(|m| m.is_finite() && *m >= f64::MIN_POSITIVE), "{:?}", s.masses);
    assert!(s.positions.iter().chain(&s.velocities).all(|x| x.iter().all(|c| c.is_finite())));
    assert!(s.density.iter().chain(&s.specific_energy).all(|x| x.is_finite()));
    assert!(s.time.is_finite());
    let _ = frame.simulation_box();
}

/// Every reader over `text`: no panic, bounded time, valid results.
fn read_all_ways(bytes: &[u8]) {
    let start = Instant::now();
    let text = String::from_utf8_lossy(bytes);
    if let Ok(f) = parse_extxyz::<1>(&text, "fuzz.xyz") {
        check_frame(&f);
    }
    if let Ok(f) = parse_extxyz::<2>(&text, "fuzz.xyz") {
        check_frame(&f);
    }
    if let Ok(f) = parse_extxyz::<3>(&text, "fuzz.xyz") {
        check_frame(&f);
    }
    if let Ok(frames) = parse_extxyz_frames::<2>(&text, "fuzz.xyz") {
        frames.iter().for_each(check_frame);
    }
    for frame in ExtxyzReader::<3, _>::new(bytes, "fuzz.xyz").flatten() {
        check_frame(&frame);
    }
    if let Ok(s) = Setfl::parse(&text, "fuzz.eam.alloy") {
        assert!(s.nrho() >= 5 && s.nr() >= 5 && s.r_phi.len() == s.nr());
        assert!(s.drho.is_finite() && s.dr.is_finite() && s.rho_max().is_finite());
        s.embedding_spline().expect("an accepted table makes a spline");
        s.density_spline().expect("an accepted table makes a spline");
    }
    assert!(start.elapsed() < TIME_LIMIT, "{:?} for {} bytes", start.elapsed(), bytes.len());
}

/// Words the formats use, and numbers at the edges of what they hold.
const WORDS: &[&str] = &[
    "0",
    "1",
    "2",
    "5",
    "-1",
    "1e12",
    "1000000000000",
    "18446744073709551615",
    "18446744073709551616",
    "0.5",
    "-0.0",
    "1e-310",
    "1e308",
    "1e400",
    "nan",
    "inf",
    "-inf",
    "X",
    "A",
    "T",
    "F",
    "Lattice=\"2 0 0 0 2 0 0 0 2\"",
    "Lattice=\"",
    "Properties=species:S:1:pos:R:3",
    "Properties=type:S:1:pos:R:3:masses:R:1:velo:R:3",
    "Properties=pos:R:3:masses:R:0",
    "Properties=pos:R:18446744073709551615:x:R:1",
    "Properties=species:S:1:pos:R:2:momenta:R:2:masses:R:1",
    "pbc=\"T T F\"",
    "pbc=\"T\"",
    "boundaries=\"periodic reflecting\"",
    "boundaries=\"open reflecting-lower reflecting-upper\"",
    "Origin=\"0 0 0\"",
    "Time=1e400",
    "Step=-1",
    "=",
    "\"",
    ":",
    "1 X",
    "\t",
];

fn word_line() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(WORDS), 0..8).prop_map(|w| w.join(" "))
}

fn word_text() -> impl Strategy<Value = String> {
    prop::collection::vec(word_line(), 0..14).prop_map(|l| l.join("\n"))
}

/// A good two-frame trajectory with forces, two masses and a wall.
fn good_trajectory() -> String {
    let bx = SimulationBox::<2>::new(
        Vector::<2>::new(0.0, -1.0),
        Vector::<2>::new(6.0, 5.0),
        [Boundary::Periodic, Boundary::ReflectingLower],
    )
    .expect("box");
    let positions = (0..6).map(|k| Vector::<2>::new(k as f64 + 0.25, 0.5 * k as f64 - 0.5)).collect();
    let mut s = ParticleState::new(positions, vec![0.7, 1.3, 0.7, 1.3, 0.7, 1.3]).expect("state");
    s.velocities = (0..6).map(|k| Vector::<2>::new(0.1 * k as f64, -1.0 / (k as f64 + 3.0))).collect();
    let acc: Vec<Vector<2>> = (0..6).map(|k| Vector::<2>::new(-0.01 * k as f64, 0.02)).collect();
    let mut text = extxyz_frame_with_forces(&s, &bx, Some(&acc));
    s.step = 10;
    s.time = 0.5;
    text.push_str(&extxyz_frame_with_forces(&s, &bx, Some(&acc)));
    text
}

fn good_setfl() -> String {
    let values = |n: usize, f: fn(f64) -> f64| -> Vec<f64> { (0..n).map(|k| f(k as f64)).collect() };
    Setfl {
        comments: ["fuzz".into(), "seed".into(), "file".into()],
        element: "X".into(),
        atomic_number: 0,
        mass: 1.0,
        lattice_constant: 0.0,
        lattice_type: "none".into(),
        drho: 0.1,
        dr: 0.2,
        cutoff: 2.0,
        embedding: values(12, |k| (0.1 * k - 1.0).powi(2)),
        density: values(11, |k| (1.0 - 0.1 * k).max(0.0).powi(3)),
        r_phi: values(11, |k| 0.05 * k),
    }
    .to_text()
    .expect("a good table")
}

#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the `k`-th token (counted over the file) by a word.
    Token(usize, &'static str),
    DeleteLine(usize),
    DuplicateLine(usize),
    InsertLine(usize, String),
    FlipByte(usize, u8),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), prop::sample::select(WORDS)).prop_map(|(k, w)| Mutation::Token(k, w)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (any::<usize>(), word_line()).prop_map(|(k, l)| Mutation::InsertLine(k, l)),
        2 => (any::<usize>(), any::<u8>()).prop_map(|(k, b)| Mutation::FlipByte(k, b)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn mutate(text: &str, mutations: &[Mutation]) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        let current = String::from_utf8_lossy(&bytes).into_owned();
        let mut lines: Vec<String> = current.split('\n').map(str::to_string).collect();
        let pick = |k: usize, len: usize| if len == 0 { 0 } else { k % len };
        match m {
            Mutation::Token(k, word) => {
                let tokens: Vec<(usize, usize)> = lines
                    .iter()
                    .enumerate()
                    .flat_map(|(l, line)| (0..line.split_whitespace().count()).map(move |t| (l, t)))
                    .collect();
                if tokens.is_empty() {
                    continue;
                }
                let (l, t) = tokens[pick(*k, tokens.len())];
                let mut words: Vec<&str> = lines[l].split_whitespace().collect();
                words[t] = word;
                lines[l] = words.join(" ");
            }
            Mutation::DeleteLine(k) => {
                let at = pick(*k, lines.len());
                if at < lines.len() {
                    lines.remove(at);
                }
            }
            Mutation::DuplicateLine(k) => {
                let at = pick(*k, lines.len());
                if let Some(line) = lines.get(at).cloned() {
                    lines.insert(at, line);
                }
            }
            Mutation::InsertLine(k, line) => lines.insert(pick(*k, lines.len() + 1), line.clone()),
            Mutation::FlipByte(k, b) => {
                let at = pick(*k, bytes.len());
                if at < bytes.len() {
                    bytes[at] ^= b | 1;
                }
                continue;
            }
            Mutation::Truncate(k) => {
                bytes.truncate(pick(*k, bytes.len() + 1));
                continue;
            }
        }
        bytes = lines.join("\n").into_bytes();
    }
    bytes
}

fn config() -> ProptestConfig {
    ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..2048)) {
        read_all_ways(&bytes);
    }

    #[test]
    fn lines_of_format_words_never_panic(text in word_text()) {
        read_all_ways(text.as_bytes());
    }

    #[test]
    fn mutated_trajectories_never_panic(mutations in prop::collection::vec(mutation(), 1..5)) {
        read_all_ways(&mutate(&good_trajectory(), &mutations));
    }

    #[test]
    fn mutated_setfl_files_never_panic(mutations in prop::collection::vec(mutation(), 1..5)) {
        read_all_ways(&mutate(&good_setfl(), &mutations));
    }

    #[test]
    fn what_the_writer_writes_reads_back_bit_for_bit(
        particles in prop::collection::vec(
            (
                prop::array::uniform3(-1e3..1e3f64),
                prop::array::uniform3(prop::num::f64::NORMAL | prop::num::f64::ZERO),
                prop_oneof![Just(1.0), Just(0.7), 1e-200..1e200f64],
            ),
            1..12,
        ),
        kinds in prop::array::uniform3(prop::sample::select(vec![
            Boundary::Periodic, Boundary::Open, Boundary::Reflecting, Boundary::ReflectingLower, Boundary::ReflectingUpper,
        ])),
        time in -1e6..1e6f64,
        step in any::<u64>(),
    ) {
        let bx = SimulationBox::<3>::new(Vector::<3>::new(-1e3, -1e3, -1e3), Vector::<3>::new(2e3, 2e3, 2e3), kinds)
            .expect("box");
        let positions = particles.iter().map(|p| Vector::<3>::from(p.0)).collect();
        let masses = particles.iter().map(|p| p.2).collect();
        let mut s = ParticleState::new(positions, masses).expect("state");
        s.velocities = particles.iter().map(|p| Vector::<3>::from(p.1)).collect();
        // The writer wraps positions into periodic axes; the state it was given had them inside.
        for x in &mut s.positions {
            bx.wrap(x);
        }
        s.time = time;
        s.step = step;
        let text = extxyz_frame(&s, &bx);
        let back: ExtxyzFrame<3> = parse_extxyz(&text, "round.xyz").expect("our own file reads");
        prop_assert_eq!(&back.state, &s);
        prop_assert_eq!(back.boundaries, Some(kinds));
        prop_assert_eq!(back.simulation_box().expect("box"), Some(bx));
    }
}

#[test]
fn the_seeds_are_good_files() {
    let frames = parse_extxyz_frames::<2>(&good_trajectory(), "seed.xyz").expect("reads");
    assert_eq!(frames.len(), 2);
    Setfl::parse(&good_setfl(), "seed.eam.alloy").expect("reads");
}
