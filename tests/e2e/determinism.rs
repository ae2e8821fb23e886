//! Exact replay: two runs of one mission with one seed write the same report and the same
//! trace, apart from the host's own times (`t`, `wall_ms`, the report's `wall_time_s`).

use std::path::Path;

use serde_json::Value;

use super::{exits, roomtour, scratch};

/// What two runs must agree on: the report without its wall time, and every trace line
/// without the host's times (the robot's `sim_time` stays: it is part of the run).
struct Run {
    report: Value,
    trace: Vec<Value>,
}

fn run(dir: &Path, name: &str, args: &[&str]) -> Run {
    let report = dir.join(format!("{name}.json"));
    let trace = dir.join(format!("{name}.jsonl"));
    exits(
        roomtour()
            .arg("run")
            .args(args)
            .args(["--quiet", "--report"])
            .arg(&report)
            .arg("--trace")
            .arg(&trace),
        0,
    );
    let mut report: Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    report.as_object_mut().unwrap().remove("wall_time_s");
    let trace = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(|line| {
            let mut v: Value = serde_json::from_str(line).unwrap();
            if let Some(obj) = v.as_object_mut() {
                obj.remove("t");
                obj.remove("wall_ms");
            }
            v
        })
        .collect();
    Run { report, trace }
}

/// Runs `args` twice and compares; returns the number of trace lines.
fn twice(name: &str, args: &[&str]) -> usize {
    let dir = scratch(name);
    let a = run(&dir, "a", args);
    let b = run(&dir, "b", args);
    assert_eq!(a.report, b.report, "the reports differ");
    assert_eq!(a.trace.len(), b.trace.len(), "the traces differ in length");
    for (i, (x, y)) in a.trace.iter().zip(&b.trace).enumerate() {
        assert_eq!(x, y, "trace line {} differs", i + 1);
    }
    let _ = std::fs::remove_dir_all(&dir);
    a.trace.len()
}

#[test]
fn a_seed_replays_exactly_with_25_spots() {
    // The default building and world (25 spots), with navigation failures for variety: every
    // behaviour runs, detection included.
    let lines = twice(
        "replay-25",
        &[
            "missions/clean-building.yaml",
            "--seed",
            "7",
            "--nav-failure-rate",
            "0.1",
        ],
    );
    assert!(lines > 1000, "{lines} trace lines");
}

/// 100 000 spots: about 30 s per run in a release build. `cargo test --release --test e2e --
/// --ignored seed_replays` (or `scripts/check-determinism.sh`).
#[test]
#[ignore = "slow: two missions with 100 000 dirt spots"]
fn a_seed_replays_exactly_with_100000_spots() {
    twice(
        "replay-100000",
        &[
            "missions/inspect-rooms.yaml",
            "--dirt",
            "100000",
            "--seed",
            "3",
        ],
    );
}
