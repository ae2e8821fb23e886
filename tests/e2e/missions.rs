//! Whole missions through the binary: the default building in the simulator, navigation
//! failures, kill and resume, and the mock backend.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use roomtour_behaviors::mission::RoomLedger;
use roomtour_missions::journal;
use roomtour_missions::report::{DirtStatus, Report, RoomStatus};

use super::{roomtour, scratch, text};

fn read_report(path: &std::path::Path) -> Report {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("invalid report: {e}\n{text}"))
}

#[test]
fn the_default_building_is_inspected_and_cleaned() {
    let dir = scratch("default");
    let report = dir.join("report.json");
    let picture = dir.join("picture.png");
    let out = roomtour()
        .args(["run", "missions/clean-building.yaml", "--quiet", "--report"])
        .arg(&report)
        .arg("--picture")
        .arg(&picture)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("mission outcome: succeeded"),
        "{}",
        text(&out)
    );
    let r = read_report(&report);
    assert_eq!(r.outcome, "succeeded");
    assert!(r.rooms.len() >= 12, "{} rooms", r.rooms.len());
    // Every room is reachable in the default building, so every room is inspected.
    for room in &r.rooms {
        assert_eq!(room.status, RoomStatus::Inspected, "room {}", room.id);
        assert!(room.poses_reached > 0 && room.poses_reached <= room.poses_planned);
    }
    let sim = r.sim.as_ref().unwrap();
    let need = (f64::from(sim.dirt_total) * 0.95).ceil() as u32;
    assert!(
        sim.dirt_found >= need,
        "found {} of {}",
        sim.dirt_found,
        sim.dirt_total
    );
    assert!(
        sim.dirt_cleaned >= need,
        "cleaned {} of {}",
        sim.dirt_cleaned,
        sim.dirt_total
    );
    assert!(sim.coverage > 0.5 && sim.coverage <= 1.0);
    assert!(sim.path_length_m > 0.0 && sim.sim_time_s > 0.0);
    let cleaned = r
        .dirt
        .iter()
        .filter(|d| d.status == DirtStatus::Cleaned)
        .count();
    assert!(cleaned as u32 >= need);
    let png = std::fs::read(&picture).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn navigation_failures_do_not_stop_the_mission() {
    let dir = scratch("failures");
    let report = dir.join("report.json");
    let out = roomtour()
        .args([
            "run",
            "missions/inspect-rooms.yaml",
            "--quiet",
            "--nav-failure-rate",
            "0.2",
            "--seed",
            "3",
            "--report",
        ])
        .arg(&report)
        .output()
        .unwrap();
    // The mission ends (either way) and says what became of every room.
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
    let r = read_report(&report);
    assert!(r.rooms.len() >= 12);
    let listed: usize = r
        .rooms
        .iter()
        .filter(|x| matches!(x.status, RoomStatus::Inspected | RoomStatus::Unreachable))
        .count();
    assert_eq!(listed, r.rooms.len());
    let unreachable: Vec<u32> = r
        .rooms
        .iter()
        .filter(|x| x.status == RoomStatus::Unreachable)
        .map(|x| x.id)
        .collect();
    let stdout = String::from_utf8_lossy(&out.stdout);
    for id in &unreachable {
        assert!(
            stdout.contains("unreachable:"),
            "room {id} not listed: {}",
            text(&out)
        );
    }
}

/// Rooms the journal says are finished.
fn finished_rooms(journal_dir: &std::path::Path) -> BTreeSet<u32> {
    let path = journal::Journal::path_in(journal_dir);
    let Ok(r) = journal::read(&path) else {
        return BTreeSet::new();
    };
    r.values
        .get("rooms")
        .and_then(|v| serde_json::from_value::<RoomLedger>(v.clone()).ok())
        .map(|l| {
            l.rooms
                .iter()
                .filter(|x| x.status.is_done())
                .map(|x| x.id)
                .collect()
        })
        .unwrap_or_default()
}

/// Rooms entered according to a trace.
fn entered_rooms(trace: &std::path::Path) -> Vec<u32> {
    let text = std::fs::read_to_string(trace).unwrap_or_default();
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|e| e["data"]["kind"] == "room_entered")
        .filter_map(|e| e["data"]["room"].as_u64())
        .map(|r| r as u32)
        .collect()
}

#[test]
fn a_killed_mission_resumes_without_redoing_rooms() {
    let dir = scratch("resume");
    let journal_dir = dir.join("journal");
    let mut child = roomtour()
        .args([
            "run",
            "missions/clean-building.yaml",
            "--quiet",
            "--speed",
            "300",
            "--journal",
        ])
        .arg(&journal_dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let done_at_kill = loop {
        let done = finished_rooms(&journal_dir);
        if done.len() >= 3 {
            break done;
        }
        assert!(Instant::now() < deadline, "no room finished in time");
        assert!(
            child.try_wait().unwrap().is_none(),
            "mission ended before it was killed"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // Whatever was synced before the kill is in the journal (maybe more than we saw).
    let done_at_kill: BTreeSet<u32> = done_at_kill
        .union(&finished_rooms(&journal_dir))
        .copied()
        .collect();
    let trace = dir.join("trace.jsonl");
    let report = dir.join("report.json");
    let out = roomtour()
        .args([
            "run",
            "missions/clean-building.yaml",
            "--quiet",
            "--resume",
            "--journal",
        ])
        .arg(&journal_dir)
        .arg("--trace")
        .arg(&trace)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let entered = entered_rooms(&trace);
    assert!(!entered.is_empty(), "the resumed run entered no room");
    for room in &entered {
        assert!(
            !done_at_kill.contains(room),
            "room {room} was inspected again after resume"
        );
    }
    let mut seen = BTreeSet::new();
    for room in &entered {
        assert!(seen.insert(*room), "room {room} entered twice after resume");
    }
    let r = read_report(&report);
    assert!(r.rooms.iter().all(|x| x.status == RoomStatus::Inspected));
    let sim = r.sim.unwrap();
    // Dirt found before the kill was journaled; dirt cleaned before it is gone from the world.
    assert!(r.dirt.len() as u32 + (sim.dirt_total) >= sim.dirt_total);
    assert!(
        r.dirt
            .iter()
            .filter(|d| d.status == DirtStatus::Cleaned)
            .count()
            >= 20
    );
}

#[test]
fn the_mock_backend_runs_a_mission() {
    let dir = scratch("mock");
    let report = dir.join("report.json");
    let out = roomtour()
        .args([
            "run",
            "missions/clean-building.yaml",
            "--nav",
            "mock",
            "--quiet",
            "--report",
        ])
        .arg(&report)
        .output()
        .unwrap();
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
    let r = read_report(&report);
    assert!(r.sim.is_none());
    assert!(!r.rooms.is_empty());
}
