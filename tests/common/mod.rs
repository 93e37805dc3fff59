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
