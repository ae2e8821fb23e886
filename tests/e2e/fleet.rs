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
        .map(|x| (x["id"].as_u64().unwrap(), x["status"].as_str().unwrap().into()))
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
    let _ = repo();
}
