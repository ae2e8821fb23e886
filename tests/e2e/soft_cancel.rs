//! Ctrl-C once is a soft cancel: a mission that routes `preempted` to a return drives the
//! robot back to the start in the simulator.

use std::process::Stdio;
use std::time::{Duration, Instant};

use serde_json::Value;

use crate::{roomtour, scratch};

/// The trace's domain events named `name`.
fn domain<'a>(trace: &'a [Value], name: &'a str) -> impl Iterator<Item = &'a Value> + 'a {
    trace
        .iter()
        .filter(move |e| e["event"] == "domain" && e["name"] == name)
}

fn read_trace(path: &std::path::Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

fn pose(v: &Value) -> (f64, f64) {
    (
        v["pose"]["x"].as_f64().unwrap(),
        v["pose"]["y"].as_f64().unwrap(),
    )
}

#[test]
fn a_soft_cancel_returns_the_robot_to_the_start() {
    let dir = scratch("soft-cancel");
    let (report, trace) = (dir.join("report.json"), dir.join("trace.jsonl"));
    let mut child = roomtour()
        .args([
            "run",
            "missions/examples/return-on-cancel.yaml",
            "--speed",
            "10",
            "--report",
        ])
        .arg(&report)
        .arg("--trace")
        .arg(&trace)
        .stdout(std::fs::File::create(dir.join("out")).unwrap())
        .stderr(std::fs::File::create(dir.join("err")).unwrap())
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    // Cancel once the first room is inspected, while the robot is out in the building.
    let start = Instant::now();
    while domain(&read_trace(&trace), "room_inspected")
        .next()
        .is_none()
    {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no room inspected"
        );
        assert!(child.try_wait().unwrap().is_none(), "roomtour ended early");
        std::thread::sleep(Duration::from_millis(100));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let signalled = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            signalled.elapsed() < Duration::from_secs(120),
            "no end after the cancel"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let out = std::fs::read_to_string(dir.join("out")).unwrap();
    let err = std::fs::read_to_string(dir.join("err")).unwrap();
    let context = format!("--- stdout\n{out}\n--- stderr\n{err}");
    assert_eq!(status.code(), Some(1), "{context}");
    assert!(
        err.contains("Ctrl-C: cancelling the active state"),
        "{context}"
    );
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["outcome"], "cancelled", "{context}");
    assert!(out.contains("return to the start: done"), "{context}");
    let events = read_trace(&trace);
    // The cancel reached a state inside the room loop, and the machine took the return.
    let cancelled = events
        .iter()
        .position(|e| e["event"] == "preempt_requested")
        .expect("a state got the cancel");
    assert!(
        events[cancelled]["path"]
            .as_str()
            .unwrap()
            .starts_with("RETURN_ON_CANCEL/ROOMS/"),
        "{}",
        events[cancelled]
    );
    let entered_return = events
        .iter()
        .position(|e| e["event"] == "enter" && e["path"] == "RETURN_ON_CANCEL/RETURN_CANCELLED");
    assert!(entered_return.is_some_and(|i| i > cancelled));
    // Back where it started (GoToStart's tolerance is 0.5 m), with rooms left undone.
    let start_pose = domain(&events, "robot_pose").next().unwrap();
    let returned = domain(&events, "returned")
        .last()
        .expect("a returned event");
    let (a, b) = (pose(&start_pose["data"]), pose(&returned["data"]));
    let d = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    assert!(d <= 0.5 + 1e-9, "stopped {d:.2} m from the start");
    let rooms = r["rooms"].as_array().unwrap();
    assert!(
        rooms.iter().any(|x| x["status"] == "not_attempted"),
        "the cancel came before the last room: {rooms:?}"
    );
}

/// `do: cancel_state` in a mock scenario routes the cancel; `do: preempt` stops everything.
#[test]
fn a_scenario_can_cancel_the_active_state() {
    let out = roomtour()
        .args(["test", "tests/data/missions/return-on-cancel.test.yaml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", crate::text(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("2 passed, 0 failed"));
}
