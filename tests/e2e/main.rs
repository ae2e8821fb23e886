//! End-to-end tests of the `roomtour` binary (registered as a test of roomtour-missions so
//! that Cargo builds the binary and names it in `CARGO_BIN_EXE_roomtour`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod broken;
mod determinism;
mod fleet;
mod fleet_file;
mod hostile;
mod missions;
mod reliability;
mod ros2_options;
mod scenario;
mod soak;
mod soft_cancel;
mod viewer_abuse;

use std::path::PathBuf;
use std::process::{Command, Output};

/// The binary under test.
pub fn roomtour() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_roomtour"));
    c.current_dir(repo());
    c
}

/// `roomtour run MISSION --quiet`, for more arguments to follow.
pub fn quiet_run(mission: &str) -> Command {
    let mut c = roomtour();
    c.args(["run", mission, "--quiet"]);
    c
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roomtour-e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cmd` to its end and checks that it exited with `code` (else shows its output).
pub fn exits(cmd: &mut Command, code: i32) -> Output {
    let out = cmd.output().unwrap();
    assert_eq!(out.status.code(), Some(code), "{}", text(&out));
    out
}

/// Checks that a run's stdout holds `says` (else shows its output).
pub fn assert_says(out: &Output, says: &str) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(says), "{}", text(out));
}

/// stdout and stderr of a run, for messages.
pub fn text(o: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
