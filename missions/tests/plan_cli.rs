//! `roomtour plan` through the binary: JSON shape, the closed tour, unreachable rooms, the
//! picture, and exit code 2 on bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{read_json, roomtour, succeeds, temp_dir, u64s};

use std::path::Path;

/// A bare P5 image (0.05 m/px): three 3 × 3 m rooms in a row joined by 1 m doors, and a
/// fourth room below the first that no door reaches. Walls are 0.2 m (4 px).
fn write_building(path: &Path) -> (usize, usize) {
    let (w, h) = (4 + 3 * 64, 4 + 2 * 64);
    let mut px = vec![0u8; w * h];
    for r in 0..h {
        for c in 0..w {
            let in_room = c % 64 >= 4 && r % 64 >= 4 && c < w - 4 && r < h - 4;
            let door = (14..34).contains(&r) && c % 64 < 4 && c > 4 && c < w - 4;
            if in_room || door {
                px[r * w + c] = 255;
            }
        }
    }
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    bytes.extend_from_slice(&px);
    std::fs::write(path, bytes).unwrap();
    (w, h)
}

#[test]
fn plan_writes_json_and_picture() {
    let dir = temp_dir("plan-ok");
    let map = dir.join("building.pgm");
    let (w, h) = write_building(&map);
    let (json, picture) = (dir.join("plan.json"), dir.join("plan.png"));
    // The start: in the first room (image x 30 px = 1.5 m; y up from the bottom).
    let start_y = (h as f64 - 40.0) * 0.05;
    succeeds(
        roomtour()
            .arg("plan")
            .arg(&map)
            .arg(format!("--start=1.5,{start_y}"))
            .arg("--json")
            .arg(&json)
            .arg("--picture")
            .arg(&picture),
        "",
    );
    let report: serde_json::Value = read_json(&json);
    let rooms = report["rooms"].as_array().unwrap();
    assert!(rooms.len() >= 4, "{} rooms", rooms.len());
    let n = rooms.len() + 1;
    let matrix = report["distance_matrix_m"].as_array().unwrap();
    assert_eq!(matrix.len(), n);
    assert!(matrix.iter().all(|row| row.as_array().unwrap().len() == n));
    let order: Vec<u64> = u64s(&report["order"]);
    let unreachable: Vec<u64> = u64s(&report["unreachable"]);
    // Every room is either in the tour or reported unreachable, exactly once.
    let mut all: Vec<u64> = order.iter().chain(&unreachable).copied().collect();
    all.sort_unstable();
    let ids: Vec<u64> = rooms.iter().map(|r| r["id"].as_u64().unwrap()).collect();
    assert_eq!(all, ids);
    // The closed room (below the first: its centre has y < 3.2 m) is unreachable.
    assert!(!unreachable.is_empty());
    for id in &unreachable {
        let room = rooms
            .iter()
            .find(|r| r["id"].as_u64() == Some(*id))
            .unwrap();
        assert!(room["centre"][1].as_f64().unwrap() < 3.2, "{room}");
        let i = ids.iter().position(|x| x == id).unwrap() + 1;
        assert!(matrix[0][i].is_null(), "no path from the start");
    }
    // The tour length is the sum of its legs in the matrix.
    let at = |i: usize, j: usize| matrix[i][j].as_f64().unwrap();
    let idx = |id: u64| ids.iter().position(|x| *x == id).unwrap() + 1;
    let mut len = 0.0;
    let mut prev = 0;
    for id in &order {
        len += at(prev, idx(*id));
        prev = idx(*id);
    }
    len += at(prev, 0);
    let reported = report["tour_length_m"].as_f64().unwrap();
    assert!((len - reported).abs() < 1e-6, "{len} vs {reported}");
    assert_eq!(report["solver"], "exact");
    let p = image::open(&picture).unwrap();
    assert_eq!((p.width() as usize, p.height() as usize), (w, h));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn robots_split_the_rooms_and_each_room_is_done_once() {
    let dir = temp_dir("fleet");
    let map = dir.join("building.pgm");
    let (_, h) = write_building(&map);
    let (json, picture) = (dir.join("fleet.json"), dir.join("fleet.png"));
    let start_y = (h as f64 - 40.0) * 0.05;
    let out = roomtour()
        .arg("plan")
        .arg(&map)
        .args(["--robots", "2"])
        .arg(format!("--start=1.5,{start_y}"))
        .arg(format!("--start=8.0,{start_y}"))
        .arg("--json")
        .arg(&json)
        .arg("--picture")
        .arg(&picture)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("robot 2:") && stdout.contains("makespan"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let fleet = &report["fleet"];
    let robots = fleet["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 2);
    let mut done: Vec<u64> = robots
        .iter()
        .flat_map(|r| {
            r["order"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
        })
        .collect();
    done.sort_unstable();
    let mut reachable: Vec<u64> = report["order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    reachable.sort_unstable();
    assert_eq!(done, reachable, "every reachable room exactly once");
    assert_eq!(fleet["unreachable"], report["unreachable"]);
    // Two robots at opposite ends of the row of rooms finish sooner than one.
    let (span, one) = (
        fleet["makespan_s"].as_f64().unwrap(),
        fleet["one_robot_s"].as_f64().unwrap(),
    );
    assert!(span < one, "{span} vs {one}");
    assert!(
        robots
            .iter()
            .all(|r| !r["order"].as_array().unwrap().is_empty())
    );
    assert!(image::open(&picture).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_exits_2() {
    let dir = temp_dir("plan-bad");
    let map = dir.join("building.pgm");
    write_building(&map);
    let cases: Vec<Vec<String>> = vec![
        vec![dir.join("missing.pgm").display().to_string()],
        vec![map.display().to_string(), "--start".into(), "1;2".into()],
        vec![map.display().to_string(), "--start=-50,-50".into()],
        vec![map.display().to_string(), "--robot-radius=-1".into()],
        vec![
            map.display().to_string(),
            "--exact-limit".into(),
            "17".into(),
        ],
        vec![map.display().to_string(), "--robots".into(), "0".into()],
        vec![
            map.display().to_string(),
            "--start=1,1".into(),
            "--start=2,2".into(),
        ],
        vec![
            map.display().to_string(),
            "--robots=2".into(),
            "--speed=0".into(),
        ],
        vec![
            map.display().to_string(),
            "--robots=2".into(),
            "--work-s-per-m2=-1".into(),
        ],
    ];
    for args in cases {
        let out = roomtour().arg("plan").args(&args).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!out.stderr.is_empty());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
