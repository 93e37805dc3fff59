//! The corpus of format files under `tests/formats/`: every bad file fails with the error text
//! its `expected.json` gives (which names the file and line), through each reader that takes
//! the format; every good file reads, with the counts its `expected.json` gives.
//!
//! Extended-XYZ files are read as 2D unless their name contains `_3d`; names starting with
//! `frames_` are bad in a later frame, so only the readers of all frames see them.

use isomorph_core::io::{parse_extxyz, parse_extxyz_frames, read_extxyz, read_extxyz_frame_at, read_extxyz_frames};
use isomorph_core::setfl::Setfl;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn corpus(kind: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("tests").join("formats").join(kind)
}

fn expectations(dir: &Path) -> BTreeMap<String, Value> {
    let text = std::fs::read_to_string(dir.join("expected.json")).expect("expected.json");
    serde_json::from_str(&text).expect("expected.json is an object")
}

fn data_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("corpus folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n != "expected.json")
        .collect();
    names.sort();
    names
}

/// The messages of every reader that should refuse `path`, as `(reader, message or None if it
/// accepted the file)`.
fn xyz_errors<const D: usize>(path: &Path, all_frames_only: bool) -> Vec<(&'static str, Option<String>)> {
    let name = path.display().to_string();
    let text = std::fs::read(path).ok().and_then(|b| String::from_utf8(b).ok());
    let mut out = Vec::new();
    out.push(("read_extxyz_frames", read_extxyz_frames::<D>(path).err().map(|e| e.to_string())));
    out.push(("read_extxyz_frame_at(-1)", read_extxyz_frame_at::<D>(path, -1, "frame").err().map(|e| e.to_string())));
    if let Some(text) = &text {
        out.push(("parse_extxyz_frames", parse_extxyz_frames::<D>(text, &name).err().map(|e| e.to_string())));
    }
    if !all_frames_only {
        out.push(("read_extxyz", read_extxyz::<D>(path).err().map(|e| e.to_string())));
        if let Some(text) = &text {
            out.push(("parse_extxyz", parse_extxyz::<D>(text, &name).err().map(|e| e.to_string())));
        }
    }
    out
}

fn setfl_errors(path: &Path) -> Vec<(&'static str, Option<String>)> {
    let mut out = vec![("Setfl::read", Setfl::read(path).err().map(|e| e.to_string()))];
    if let Some(text) = std::fs::read(path).ok().and_then(|b| String::from_utf8(b).ok()) {
        out.push(("Setfl::parse", Setfl::parse(&text, &path.display().to_string()).err().map(|e| e.to_string())));
    }
    out
}

#[test]
fn every_bad_file_fails_with_its_expected_message() {
    let dir = corpus("bad");
    let expected = expectations(&dir);
    let files = data_files(&dir);
    for name in expected.keys() {
        assert!(files.contains(name), "expected.json names {name}, which does not exist");
    }
    let mut failures = Vec::new();
    for name in &files {
        let Some(Value::String(want)) = expected.get(name) else {
            failures.push(format!("{name}: no error text in expected.json"));
            continue;
        };
        let path = dir.join(name);
        let results = if name.ends_with(".xyz") {
            let frames_only = name.starts_with("frames_");
            if name.contains("_3d") { xyz_errors::<3>(&path, frames_only) } else { xyz_errors::<2>(&path, frames_only) }
        } else if name.ends_with(".eam.alloy") {
            setfl_errors(&path)
        } else {
            failures.push(format!("{name}: no reader for this kind of file"));
            continue;
        };
        for (reader, message) in results {
            match message {
                None => failures.push(format!("{name}: {reader} accepted it")),
                Some(m) if !m.contains(want.as_str()) => {
                    failures.push(format!("{name}: {reader} said\n    {m}\n  expected it to contain\n    {want}"))
                }
                Some(_) => {}
            }
        }
    }
    assert!(files.len() >= 80, "the corpus has {} bad files", files.len());
    assert!(failures.is_empty(), "{} of {} bad files:\n{}", failures.len(), files.len(), failures.join("\n"));
}

fn check_good_xyz<const D: usize>(path: &Path, want: &Value) -> Result<(), String> {
    let frames = read_extxyz_frames::<D>(path).map_err(|e| e.to_string())?;
    let first = read_extxyz::<D>(path).map_err(|e| e.to_string())?;
    let boundaries: Value = match first.boundaries {
        Some(b) => serde_json::to_value(b.to_vec()).map_err(|e| e.to_string())?,
        None => Value::Null,
    };
    let got = serde_json::json!({
        "frames": frames.len(),
        "particles": first.state.len(),
        "dimension": D,
        "velocities": first.has_velocities,
        "boundaries": boundaries,
    });
    if &got != want {
        return Err(format!("read {got}, expected {want}"));
    }
    if let Some(bx) = first.simulation_box().map_err(|e| e.to_string())? {
        first.state.validate(&bx).map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[test]
fn every_good_file_reads() {
    let dir = corpus("good");
    let expected = expectations(&dir);
    let files = data_files(&dir);
    assert_eq!(files, expected.keys().cloned().collect::<Vec<_>>(), "good files and expected.json");
    let mut failures = Vec::new();
    for name in &files {
        let path = dir.join(name);
        let want = &expected[name];
        let result = if name.ends_with(".xyz") {
            match want["dimension"].as_u64() {
                Some(3) => check_good_xyz::<3>(&path, want),
                _ => check_good_xyz::<2>(&path, want),
            }
        } else {
            Setfl::read(&path).map_err(|e| e.to_string()).and_then(|s| {
                let got = serde_json::json!({"nrho": s.nrho(), "nr": s.nr()});
                if &got == want { Ok(()) } else { Err(format!("read {got}, expected {want}")) }
            })
        };
        if let Err(e) = result {
            failures.push(format!("{name}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_ase_file_gives_velocities_from_momenta_and_masses() {
    let frame = read_extxyz::<3>(corpus("good").join("ase_written_3d.xyz")).expect("reads");
    assert_eq!(frame.state.masses, [39.9, 39.9, 20.0, 20.0]);
    assert_eq!(frame.state.velocities[2][2], -0.3 / 20.0);
    assert_eq!(frame.cell.map(|c| c.1), Some([true, true, false]));
}
