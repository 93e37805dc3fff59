//! What the command-line integration tests share.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The `isomorph` binary under test.
pub fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_isomorph"))
}

/// An empty folder `group/name` under Cargo's temporary folder for integration tests.
pub fn fresh_dir(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(group).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create test folder");
    dir
}

/// Runs `isomorph run SCENE --out OUT` and asserts that it fails with an error that
/// mentions `needle` and leaves neither a summary nor a trajectory behind.
pub fn assert_run_fails_naming(scene: &Path, out: &Path, needle: &str) {
    let result = binary().arg("run").arg(scene).arg("--out").arg(out).output().expect("binary");
    let stderr = String::from_utf8_lossy(&result.stderr);
    let name = scene.display();
    assert!(!result.status.success(), "{name} should fail");
    assert!(stderr.contains(needle), "{name}: {stderr:?} should mention {needle}");
    assert!(!out.join("summary.json").exists(), "{name} left a summary");
    assert!(!out.join("trajectory.xyz").exists(), "{name} left a trajectory");
}
