//! A fleet robot's share of the rooms: `roomtour run --rooms` / `--map-checksum` (what a
//! `roomtour serve` goal's `rooms` and `map_checksum` parameters become), and `roomtour fleet`'s
//! checks of fleet files, which need no robot.

use super::{exits, repo, roomtour, scratch, text};

/// The three-room map the ROS 2 fleet test runs on (room ids 1, 2, 3 with the default method).
const MAP: &str = "tests/ros2/maps/three-rooms.yaml";

fn report(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn run_visits_only_the_rooms_given() {
    let dir = scratch("rooms-subset");
    let out = dir.join("report.json");
    exits(
        roomtour()
            .args(["run", "missions/inspect-rooms.yaml", "--map", MAP, "-q"])
            .args(["--rooms", "3,1", "--report"])
            .arg(&out),
        0,
    );
    let r = report(&out);
    let mut rooms: Vec<(u64, String)> = r["rooms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            (
                x["id"].as_u64().unwrap(),
                x["status"].as_str().unwrap().into(),
            )
        })
        .collect();
    rooms.sort();
    assert_eq!(
        rooms,
        vec![(1, "inspected".into()), (3, "inspected".into())],
        "{r}"
    );
}

#[test]
fn rooms_the_map_lacks_and_another_maps_checksum_are_refused_before_motion() {
    let out = exits(
        roomtour()
            .args(["run", "missions/inspect-rooms.yaml", "--map", MAP, "-q"])
            .args(["--rooms", "2,9"]),
        1,
    );
    let all = text(&out);
    assert!(
        all.contains("rooms [9] are not in this map's segmentation (its rooms: [1, 2, 3])"),
        "{all}"
    );
    assert!(all.contains("path 0.0 m"), "the robot moved: {all}");
    let out = exits(
        roomtour()
            .args(["run", "missions/inspect-rooms.yaml", "--map", MAP, "-q"])
            .args(["--map-checksum", "0123456789abcdef"]),
        1,
    );
    let all = text(&out);
    assert!(
        all.contains("differs from 0123456789abcdef") && all.contains("segmented with voronoi"),
        "{all}"
    );
    assert!(all.contains("path 0.0 m"), "the robot moved: {all}");
}

/// Writes a fleet file into `dir` whose map and missions folder are the repository's.
fn fleet_file(dir: &std::path::Path, robots: &str, extra: &str) -> std::path::PathBuf {
    let root = repo().canonicalize().unwrap();
    let text = format!(
        "version: 1\nmap: {}/{MAP}\nmission: inspect-rooms.yaml\nmissions: {}/missions\n{extra}robots:\n{robots}",
        root.display(),
        root.display()
    );
    let path = dir.join("fleet.yaml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_good_fleet_file_checks_and_its_checksum_is_the_one_run_accepts() {
    let dir = scratch("fleet-good");
    let file = fleet_file(
        &dir,
        "  - {name: r1, start: [0.5, 2.0]}\n  - {name: r2}\n",
        "",
    );
    // --check: nothing is sent, no DDS socket opens.
    let out = exits(roomtour().args(["fleet", "--check"]).arg(&file), 0);
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(stdout.contains("3 rooms [1, 2, 3] (voronoi)"), "{stdout}");
    let sum = stdout
        .split("rooms checksum ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap()
        .to_string();
    assert_eq!(sum.len(), 16, "{stdout}");
    exits(
        roomtour()
            .args(["run", "missions/inspect-rooms.yaml", "--map", MAP, "-q"])
            .args(["--rooms", "2", "--map-checksum", &sum]),
        0,
    );
}

#[test]
fn every_problem_of_a_fleet_file_is_located_before_anything_is_sent() {
    let dir = scratch("fleet-bad");
    let robots = "  - {name: r1, start: [0.5, 2.0]}\n\
                  \x20 - {name: r1, namespace: robots}\n\
                  \x20 - {name: 2x, start: [1e9, 0]}\n\
                  \x20 - {name: r4, namespace: /r1, parameters: {rooms: [1]}}\n\
                  \x20 - {name: r5, parameters: {seed: -3}}\n";
    let file = fleet_file(&dir, robots, "method: watershed\nspeed_mps: 0\n");
    let out = exits(roomtour().args(["fleet", "--check"]).arg(&file), 2);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    let f = file.display().to_string();
    for (line, needle) in [
        (5, "method: unknown method `watershed`"),
        (6, "speed_mps 0; expected a speed > 0 m/s"),
        (9, "robots[1].name \"r1\": another robot has this name"),
        (
            9,
            "robots[1].namespace \"robots\": expected an absolute ROS namespace",
        ),
        (10, "robots[2].name \"2x\": expected letters, digits and _"),
        (
            10,
            "robots[2].start [1000000000, 0]: expected finite map coordinates",
        ),
        (11, "robots[3].namespace \"/r1\": another robot uses it"),
        (
            11,
            "robots[3].parameters.rooms: the fleet sets rooms and map_checksum itself",
        ),
        (
            12,
            "robots[4].parameters.seed: an integer; expected an integer >= 0",
        ),
    ] {
        let at = format!("{f}:{line}:");
        assert!(
            err.lines()
                .any(|l| l.starts_with(&at) && l.contains(needle)),
            "no `{needle}` at line {line}:\n{err}"
        );
    }
    assert!(err.contains("9 errors found; nothing was sent"), "{err}");
    // An unknown field and a mission outside the missions folder.
    let file = fleet_file(&dir, "  - {name: r1, colour: red}\n", "");
    let out = exits(roomtour().args(["fleet", "--check"]).arg(&file), 2);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        err.contains(&format!(
            "{}:6:16: error: fleet: unknown field `colour`",
            file.display()
        )),
        "{err}"
    );
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("mission: inspect-rooms.yaml", "mission: ../Cargo.toml")
        .replace(", colour: red", "");
    std::fs::write(&file, text).unwrap();
    let out = exits(roomtour().args(["fleet", "--check"]).arg(&file), 2);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        err.contains(&format!("{}:3:", file.display()))
            && err.contains("leaves the missions folder"),
        "{err}"
    );
}
