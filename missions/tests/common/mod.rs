//! Helpers shared by the tests that run the `roomtour` binary's map subcommands.
#![allow(dead_code, clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub fn roomtour() -> Command {
    Command::new(env!("CARGO_BIN_EXE_roomtour"))
}

/// A scratch directory for one test of one file (`what`: e.g. `plan-ok`).
pub fn temp_dir(what: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roomtour-{what}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `cmd` and checks that it succeeded (else shows its stderr, after `context`).
pub fn succeeds(cmd: &mut Command, context: &str) -> Output {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{context}{err}");
    out
}

/// A JSON file the run wrote.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A JSON array of unsigned integers.
pub fn u64s(v: &serde_json::Value) -> Vec<u64> {
    let items = v.as_array().unwrap();
    items.iter().map(|x| x.as_u64().unwrap()).collect()
}
