//! Bit-for-bit regression: the sha256 of what a set of runs writes, against hashes recorded
//! from an earlier commit (`tests/golden/hashes.json`), so that a refactor that should change
//! no number cannot change one unnoticed.
//!
//! Each case runs the `isomorph` binary and hashes what it wrote:
//! - trajectories and final states in extended XYZ by their numbers only (the bits of every
//!   numeric column of every atom line, and `Time`, `Step` and `Lattice`), so that a new
//!   column name or species label does not count as a change and a changed bit does;
//! - LAMMPS dumps, data files, input decks and potential files byte for byte;
//! - JSON (summaries, reports) with wall-clock timings and file paths removed.
//!
//! To record new hashes after a deliberate change of the numbers (say why in the commit):
//! `ISOMORPH_RECORD_GOLDEN=1 cargo test --release --test golden`.

// A test that cannot read what a run wrote reports what and why.
#![allow(clippy::panic)]

mod common;

use common::{binary, fresh_dir};
use serde_json::Value;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn golden() -> PathBuf {
    root().join("tests").join("golden")
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Keys whose values are timings or paths, not results.
const VOLATILE: &[&str] = &["seconds", "atom_steps_per_second", "files", "time_seconds"];

fn strip(value: &mut Value) {
    match value {
        Value::Object(map) => {
            for key in VOLATILE {
                map.remove(*key);
            }
            for v in map.values_mut() {
                strip(v);
            }
        }
        Value::Array(list) => list.iter_mut().for_each(strip),
        // Paths name where the checkout is, not what was computed.
        Value::String(text) => {
            *text = text.replace(env!("CARGO_TARGET_TMPDIR"), "<tmp>").replace(env!("CARGO_MANIFEST_DIR"), "<root>");
        }
        _ => {}
    }
}

fn json_hash(text: &str) -> String {
    let mut value: Value = serde_json::from_str(text).unwrap_or_else(|e| panic!("JSON output: {e}\n{text}"));
    strip(&mut value);
    hex(&Sha256::digest(value.to_string().as_bytes()))
}

/// The numbers of an extended-XYZ file: per frame the count, `Time`, `Step`, `Lattice`, and
/// every token of every atom line that parses as a number, as its bits.
fn xyz_hash(text: &str) -> String {
    let mut hasher = Sha256::new();
    let mut lines = text.lines();
    while let Some(count) = lines.next() {
        let n: usize = count.trim().parse().unwrap_or_else(|_| panic!("frame count, got {count:?}"));
        hasher.update(n.to_le_bytes());
        let header = lines.next().expect("comment line");
        for key in ["Time=", "Step=", "Lattice=\""] {
            if let Some(at) = header.find(key) {
                let rest = &header[at + key.len()..];
                let end = if key.ends_with('"') { rest.find('"') } else { rest.find(' ') }.unwrap_or(rest.len());
                for token in rest[..end].split_whitespace() {
                    let x: f64 = token.parse().expect("a number in the header");
                    hasher.update(x.to_bits().to_le_bytes());
                }
            }
        }
        for _ in 0..n {
            let line = lines.next().expect("atom line");
            for token in line.split_whitespace() {
                if let Ok(x) = token.parse::<f64>() {
                    hasher.update(x.to_bits().to_le_bytes());
                }
            }
        }
    }
    hex(&hasher.finalize())
}

fn file_hash(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let text = || String::from_utf8(bytes.clone()).expect("text output");
    if name.ends_with(".xyz") {
        xyz_hash(&text())
    } else if name.ends_with(".json") {
        json_hash(&text())
    } else {
        hex(&Sha256::digest(&bytes))
    }
}

/// Runs the binary with `args`, asserts success, and hashes its JSON stdout (if `json`) and
/// every file it left in `out` (by name).
fn run_case(name: &str, args: &[String], out: &Path, json: bool, hashes: &mut BTreeMap<String, String>) {
    let result = binary().args(args).output().expect("the binary starts");
    assert!(
        result.status.success(),
        "{name}: isomorph {} failed:\n{}",
        args.join(" "),
        String::from_utf8_lossy(&result.stderr)
    );
    if json {
        hashes.insert(format!("{name}/stdout"), json_hash(&String::from_utf8_lossy(&result.stdout)));
    }
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(out).map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect()).unwrap_or_default();
    files.sort();
    for f in files {
        if f.is_file() {
            let file = f.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
            if file.ends_with(".png") {
                continue;
            }
            hashes.insert(format!("{name}/{file}"), file_hash(&f));
        }
    }
}

fn s(parts: &[&str]) -> Vec<String> {
    parts.iter().map(|p| p.to_string()).collect()
}

fn all_hashes() -> BTreeMap<String, String> {
    let mut hashes = BTreeMap::new();
    let scenes = root().join("tests").join("scenes");
    let data = golden().join("data");
    let builtin = |name: &str| -> PathBuf {
        let dir = fresh_dir("golden", &format!("scene-{name}"));
        let out = binary().args(["scene", name]).output().expect("binary");
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, &out.stdout).expect("write scene");
        path
    };
    let lucy = builtin("lucy");
    let eam = builtin("eam");
    let every =
        ["--set", "steps=100", "--set", "output.every=50", "--set", "output.formats=[\"extxyz\",\"lammps-dump\"]"];

    // `isomorph run` on the built-in twins, each engine, and variants.
    let runs: Vec<(&str, PathBuf, Vec<&str>)> = vec![
        ("lucy-md", lucy.clone(), vec![]),
        ("lucy-spam", lucy.clone(), vec!["--set", "engine=spam"]),
        ("lucy-md-masses", lucy.clone(), vec!["--set", "species_masses=[0.7,1.3]", "--set", "lattice.jitter=0.05"]),
        (
            "lucy-spam-rk4-half",
            lucy.clone(),
            vec!["--set", "engine=spam", "--set", "integrator=rk4", "--set", "list=half"],
        ),
        ("lucy-md-leapfrog", lucy.clone(), vec!["--set", "integrator=leapfrog"]),
        ("eam-md", eam.clone(), vec![]),
        ("eam-spam", eam.clone(), vec!["--set", "engine=spam"]),
        (
            "eam-md-core-masses",
            eam.clone(),
            vec!["--set", "species_masses=[0.7,1.3]", "--set", "model.core={\"eps\":0.05,\"sigma\":1.0}"],
        ),
        (
            "barotropic-spam-gradient",
            eam.clone(),
            vec![
                "--set",
                "engine=spam",
                "--set",
                "model={\"kind\":\"barotropic\",\"h\":3.0,\"eos\":{\"kind\":\"tait\",\"b\":0.14285714285714285,\"rho0\":1.0,\"gamma\":7.0},\"gradient\":{\"c\":0.5},\"core\":{\"eps\":0.02,\"sigma\":0.9}}",
            ],
        ),
        (
            "barotropic-md-polytrope",
            eam.clone(),
            vec![
                "--set",
                "model={\"kind\":\"barotropic\",\"h\":3.0,\"eos\":{\"kind\":\"polytrope\",\"k\":0.3333333333333333,\"gamma\":3.0}}",
            ],
        ),
    ];
    for (name, scene, extra) in runs {
        let out = fresh_dir("golden", name);
        let mut args = s(&["run", scene.to_str().expect("path"), "--out", out.to_str().expect("path")]);
        args.extend(s(&every));
        args.extend(s(&extra));
        run_case(name, &args, &out, false, &mut hashes);
    }

    // Scene files: the good cases, continuum physics, stages, walls.
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    for group in ["good", "continuum", "stages"] {
        let mut list: Vec<PathBuf> = std::fs::read_dir(scenes.join(group))
            .expect("scene folder")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                let n = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
                n.ends_with(".json") && !n.starts_with("bad") && n != "expected.json"
            })
            .collect();
        list.sort();
        for p in list {
            let stem = p.file_stem().and_then(|n| n.to_str()).unwrap_or_default().to_string();
            files.push((format!("{group}-{stem}"), p));
        }
    }
    for stem in ["walls_conduction", "walls_one_pass"] {
        files.push((format!("golden-{stem}"), data.join(format!("{stem}.json"))));
    }
    for (name, scene) in files {
        let out = fresh_dir("golden", &name);
        let args = s(&["run", scene.to_str().expect("path"), "--out", out.to_str().expect("path")]);
        run_case(&name, &args, &out, false, &mut hashes);
    }

    // A tabulated equation of state (a file beside the scene).
    {
        let out = fresh_dir("golden", "tabulated");
        let scene = out.join("tabulated.json");
        std::fs::copy(data.join("cubic.dat"), out.join("cubic.dat")).expect("copy table");
        let text = std::fs::read_to_string(&eam).expect("eam scene");
        let mut value: Value = serde_json::from_str(&text).expect("scene");
        value["engine"] = "spam".into();
        value["steps"] = 100.into();
        value["temperature"] = 0.01.into();
        value["model"] =
            serde_json::json!({"kind": "barotropic", "h": 3.0, "eos": {"kind": "tabulated", "file": "cubic.dat"}});
        std::fs::write(&scene, value.to_string()).expect("write scene");
        let run = out.join("run");
        let args = s(&["run", scene.to_str().expect("path"), "--out", run.to_str().expect("path")]);
        run_case("tabulated", &args, &run, false, &mut hashes);
    }

    // LAMMPS decks, and a setfl model read back from one.
    for (name, scene, extra) in [
        ("export-lucy", lucy.clone(), vec!["--set", "lattice.jitter=0.05", "--set", "n=400"]),
        ("export-eam", eam.clone(), vec!["--set", "n=400"]),
        (
            "export-eam-masses-core",
            eam.clone(),
            vec![
                "--set",
                "n=400",
                "--set",
                "species_masses=[0.7,1.3]",
                "--set",
                "model.core={\"eps\":0.05,\"sigma\":1.0}",
            ],
        ),
    ] {
        let out = fresh_dir("golden", name);
        let mut args =
            s(&["export-lammps", scene.to_str().expect("path"), "--out", out.to_str().expect("path"), "--json"]);
        args.extend(s(&extra));
        run_case(name, &args, &out, true, &mut hashes);
    }
    {
        // The export-eam case above left its deck here.
        let file = Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden").join("export-eam").join("isomorph.eam.alloy");
        let out = fresh_dir("golden", "setfl-md");
        let scene = out.join("setfl.json");
        let text = std::fs::read_to_string(&eam).expect("eam scene");
        let mut value: Value = serde_json::from_str(&text).expect("scene");
        value["steps"] = 100.into();
        value["lattice"]["count"] = 400.into();
        value["lattice"].as_object_mut().expect("lattice").remove("cells");
        value["model"] = serde_json::json!({"kind": "eam", "h": 3.0, "setfl": file.to_str().expect("path")});
        std::fs::write(&scene, value.to_string()).expect("write scene");
        for engine in ["md", "spam"] {
            let run = out.join(engine);
            let args = s(&[
                "run",
                scene.to_str().expect("path"),
                "--out",
                run.to_str().expect("path"),
                "--set",
                &format!("engine={engine}"),
            ]);
            run_case(&format!("setfl-{engine}"), &args, &run, false, &mut hashes);
        }
    }

    // The commands that print reports.
    let reports: Vec<(&str, Vec<String>)> = vec![
        ("compare-lucy", s(&["compare", "lucy", "--json", "--set", "steps=200"])),
        (
            "compare-lucy-masses",
            s(&["compare", "lucy", "--json", "--set", "steps=100", "--set", "species_masses=[0.7,1.3]"]),
        ),
        ("compare-eam", s(&["compare", "eam", "--json", "--set", "steps=400"])),
        ("compare-tait", s(&["compare", "--eos", "tait", "--json", "--set", "steps=100"])),
        ("validate-all", s(&["validate", "all", "--json"])),
    ];
    for (name, args) in reports {
        let out = fresh_dir("golden", name);
        run_case(name, &args, &out, true, &mut hashes);
    }
    {
        let out = fresh_dir("golden", "lyapunov-lucy");
        let args = s(&["lyapunov", "lucy", "--json", "--set", "steps=400", "--out", out.to_str().expect("path")]);
        run_case("lyapunov-lucy", &args, &out, true, &mut hashes);
    }
    {
        let input = fresh_dir("golden", "fields-input");
        let mut run = s(&["run", lucy.to_str().expect("path"), "--out", input.to_str().expect("path")]);
        run.extend(s(&every));
        assert!(binary().args(&run).status().expect("binary").success());
        let out = fresh_dir("golden", "fields");
        let traj = input.join("trajectory.xyz");
        let args = s(&[
            "fields",
            traj.to_str().expect("path"),
            "--frame",
            "-1",
            "--field",
            "e",
            "--out",
            out.to_str().expect("path"),
            "--json",
        ]);
        run_case("fields", &args, &out, true, &mut hashes);
    }
    hashes
}

#[test]
fn outputs_are_bit_for_bit_those_recorded() {
    let path = golden().join("hashes.json");
    let hashes = all_hashes();
    if std::env::var_os("ISOMORPH_RECORD_GOLDEN").is_some() {
        let text = serde_json::to_string_pretty(&hashes).expect("hashes as JSON");
        std::fs::write(&path, text + "\n").expect("write hashes.json");
        eprintln!("recorded {} hashes into {}", hashes.len(), path.display());
        return;
    }
    let recorded: BTreeMap<String, String> =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("tests/golden/hashes.json")).expect("hashes");
    let mut differences = Vec::new();
    for (key, want) in &recorded {
        match hashes.get(key) {
            None => differences.push(format!("{key}: no longer produced")),
            Some(got) if got != want => differences.push(format!("{key}: changed")),
            _ => {}
        }
    }
    for key in hashes.keys().filter(|k| !recorded.contains_key(*k)) {
        differences.push(format!("{key}: new (not recorded)"));
    }
    assert!(
        differences.is_empty(),
        "{} of {} outputs differ from the recording:\n{}",
        differences.len(),
        recorded.len(),
        differences.join("\n")
    );
}
