//! Several simulated robots in one world (`roomtour run --robots N`, a world's `robots:`):
//! rooms split and each inspected once, no footprint overlaps, a lost robot's rooms taken over,
//! exact replays, and located errors for bad fleet input.

use std::collections::BTreeSet;

use roomtour_missions::output::report::{Report, RoomStatus};

use super::{exits, roomtour, scratch, text};

const MAP: &str = "tests/data/maps/small-office.yaml";
const MISSION: &str = "missions/inspect-rooms.yaml";

fn read(path: &std::path::Path) -> Report {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("invalid report: {e}\n{text}"))
}

/// Runs the inspection on the small office with `extra` arguments; returns the report.
fn run(dir: &std::path::Path, name: &str, extra: &[&str], code: i32) -> Report {
    let report = dir.join(format!("{name}.json"));
    exits(
        roomtour()
            .args([
                "run", MISSION, "--map", MAP, "--seed", "1", "--quiet", "--report",
            ])
            .arg(&report)
            .args(extra),
        code,
    );
    read(&report)
}

#[test]
fn fleet_of_three_inspects_every_room_once_without_overlaps() {
    let dir = scratch("fleet-three");
    let one = run(&dir, "one", &[], 0);
    let three = run(&dir, "three", &["--robots", "3"], 0);
    assert_eq!(three.outcome, "succeeded");
    assert_eq!(three.rooms.len(), one.rooms.len());
    for room in &three.rooms {
        assert_eq!(room.status, RoomStatus::Inspected, "room {}", room.id);
    }
    let fleet = three.fleet.as_ref().expect("a fleet section");
    assert_eq!(fleet.robots.len(), 3);
    assert_eq!(fleet.overlaps, Some(0));
    assert!(fleet.reallocations.is_empty());
    // Each room was inspected by exactly one robot.
    let mut seen = BTreeSet::new();
    for r in &fleet.robots {
        assert_eq!(r.outcome, "succeeded", "{}", r.name);
        for id in &r.rooms {
            assert!(seen.insert(*id), "room {id} inspected twice");
        }
    }
    let all: BTreeSet<u32> = three.rooms.iter().map(|r| r.id).collect();
    assert_eq!(seen, all);
    // Faster than one robot, and seeing as much
    let (s1, s3) = (one.sim.unwrap(), three.sim.unwrap());
    assert!(
        fleet.makespan_s < 0.75 * s1.sim_time_s,
        "{} vs {}",
        fleet.makespan_s,
        s1.sim_time_s
    );
    // (within half a percent of the floor: the robots start elsewhere, and see from there).
    assert!(
        s3.coverage >= s1.coverage - 0.005,
        "{} vs {}",
        s3.coverage,
        s1.coverage
    );
    // One robot has no fleet section (the report stays as it was).
    assert!(one.fleet.is_none());
}

#[test]
fn fleet_robot_loss_hands_its_rooms_to_the_others() {
    let dir = scratch("fleet-loss");
    let world = dir.join("world.yaml");
    std::fs::write(
        &world,
        "seed: 1\nfailures:\n  robot_loss: {robot: r2, at_s: 30}\n",
    )
    .unwrap();
    let r = run(
        &dir,
        "loss",
        &["--robots", "3", "--world", world.to_str().unwrap()],
        0,
    );
    assert_eq!(r.outcome, "succeeded", "{:?}", r.outcome_reason);
    for room in &r.rooms {
        assert_eq!(room.status, RoomStatus::Inspected, "room {}", room.id);
    }
    let fleet = r.fleet.unwrap();
    let lost = &fleet.robots[1];
    assert_eq!((lost.name.as_str(), lost.outcome.as_str()), ("r2", "lost"));
    assert!((lost.lost_at_s.unwrap() - 30.0).abs() < 1e-6);
    assert!(!fleet.reallocations.is_empty());
    for m in &fleet.reallocations {
        assert_eq!(m.from, "r2");
        assert_ne!(m.to, "r2");
        assert!(
            fleet
                .robots
                .iter()
                .any(|x| x.name == m.to && x.rooms.contains(&m.room))
        );
    }
    assert_eq!(fleet.overlaps, Some(0));
}

#[test]
fn fleet_same_seed_replays_exactly() {
    let dir = scratch("fleet-replay");
    let mut reports = Vec::new();
    let mut pictures = Vec::new();
    for i in 0..2 {
        let picture = dir.join(format!("p{i}.png"));
        let mut r = run(
            &dir,
            &format!("r{i}"),
            &["--robots", "3", "--picture", picture.to_str().unwrap()],
            0,
        );
        r.wall_time_s = 0.0;
        reports.push(serde_json::to_string(&r).unwrap());
        pictures.push(std::fs::read(&picture).unwrap());
    }
    assert_eq!(reports[0], reports[1]);
    // The picture draws every robot's trajectory: identical too.
    assert!(pictures[0] == pictures[1], "the trajectories differ");
}

#[test]
fn fleet_bad_robots_and_robot_loss_are_located() {
    let dir = scratch("fleet-bad");
    for (name, world, says) in [
        (
            "dup",
            "robots:\n  - name: a\n  - name: a\n",
            "world.yaml:3:11: robots[1].name: \"a\" names two robots",
        ),
        (
            "loss",
            "failures:\n  robot_loss: {robot: r9x, at_s: 5}\n",
            "world.yaml:2:23: failures.robot_loss.robot",
        ),
        (
            "time",
            "robots: [{name: a}, {name: b}]\nfailures:\n  robot_loss: {robot: b, at_s: -1}\n",
            "world.yaml:3:32: failures.robot_loss.at_s",
        ),
        ("field", "robots:\n  - {name: a, speed: 3}\n", "world.yaml"),
    ] {
        let path = dir.join("world.yaml");
        std::fs::write(&path, world).unwrap();
        let out = exits(
            roomtour()
                .args(["run", MISSION, "--map", MAP, "--quiet", "--world"])
                .arg(&path)
                .args(["--robots", "2"]),
            2,
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{name}: {}", text(&out));
    }
    // More robots than the world names, and a robot number beyond the fleet.
    let path = dir.join("world.yaml");
    std::fs::write(&path, "robots: [{name: a}, {name: b}]\n").unwrap();
    let out = exits(
        roomtour()
            .args(["run", MISSION, "--map", MAP, "--quiet", "--world"])
            .arg(&path)
            .args(["--robots", "3"]),
        2,
    );
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("the world names 2 robots but --robots asks for 3"),
        "{}",
        text(&out)
    );
    std::fs::write(&path, "failures:\n  robot_loss: {robot: r4, at_s: 5}\n").unwrap();
    let out = exits(
        roomtour()
            .args(["run", MISSION, "--map", MAP, "--quiet", "--world"])
            .arg(&path)
            .args(["--robots", "3"]),
        2,
    );
    assert!(
        String::from_utf8_lossy(&out.stderr).contains(
            "failures.robot_loss.robot: \"r4\" is not a robot of this fleet (r1, r2, r3)"
        ),
        "{}",
        text(&out)
    );
}

const CLEAN: &str = "missions/clean-building.yaml";

/// Runs the cleaning mission on the small office with 3 robots; returns the report.
fn clean_three(dir: &std::path::Path, name: &str) -> Report {
    let report = dir.join(format!("{name}.json"));
    exits(
        roomtour()
            .args([
                "run", CLEAN, "--map", MAP, "--seed", "1", "--quiet", "--robots", "3", "--report",
            ])
            .arg(&report),
        0,
    );
    read(&report)
}

#[test]
fn fleet_of_three_cleans_every_spot_once() {
    use roomtour_missions::output::report::DirtStatus;
    let dir = scratch("fleet-clean");
    let r = clean_three(&dir, "clean");
    // Every robot changes tool at the wagon whichever robot saw its marker.
    assert_eq!(r.outcome, "succeeded", "{:?}", r.outcome_reason);
    let fleet = r.fleet.as_ref().expect("a fleet section");
    assert_eq!(fleet.overlaps, Some(0));
    for robot in &fleet.robots {
        assert_eq!(robot.outcome, "succeeded", "{}", robot.name);
    }
    let sim = r.sim.as_ref().unwrap();
    assert_eq!(sim.dirt_found, sim.dirt_total);
    assert_eq!(sim.dirt_cleaned, sim.dirt_total);
    // The report's dirt is the fleet's: each spot once (no two within the merge distance, as
    // two robots' own ledgers would list it), and every one cleaned.
    assert!(!r.dirt.is_empty());
    for (i, a) in r.dirt.iter().enumerate() {
        assert_eq!(a.status, DirtStatus::Cleaned, "spot at ({}, {})", a.x, a.y);
        for b in &r.dirt[i + 1..] {
            assert!(
                (a.x - b.x).hypot(a.y - b.y) >= 0.4,
                "spot ({}, {}) listed twice",
                a.x,
                a.y
            );
        }
    }
}

#[test]
fn fleet_cleaning_replays_exactly() {
    let dir = scratch("fleet-clean-replay");
    let mut reports = Vec::new();
    for i in 0..2 {
        let mut r = clean_three(&dir, &format!("r{i}"));
        r.wall_time_s = 0.0;
        reports.push(serde_json::to_string(&r).unwrap());
    }
    assert_eq!(reports[0], reports[1]);
}
