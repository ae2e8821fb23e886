//! `roomtour segment` through the binary: outputs, JSON shape, and exit code 2 on bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{read_json, roomtour, succeeds, temp_dir};

use std::path::{Path, PathBuf};

fn shipped_map() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../behaviors/tests/data/two_rooms.yaml")
}

#[test]
fn segment_writes_labels_picture_and_json() {
    let dir = temp_dir("cli-seg");
    let (labels, picture, json) = (dir.join("l.png"), dir.join("p.png"), dir.join("r.json"));
    succeeds(
        roomtour()
            .arg("segment")
            .arg(shipped_map())
            .args(["--method", "distance-tree", "--labels"])
            .arg(&labels)
            .arg("--picture")
            .arg(&picture)
            .arg("--json")
            .arg(&json),
        "",
    );
    let report: serde_json::Value = read_json(&json);
    assert_eq!(report["method"], "distance-tree");
    assert_eq!(report["resolution"], 0.1);
    // The shipped map's 0.1 m cells are the default work cells already.
    assert_eq!(report["work_cell_m"], 0.1);
    assert!(report["timing_ms"]["segment"].as_f64().unwrap() >= 0.0);
    let rooms = report["rooms"].as_array().unwrap();
    assert_eq!(rooms.len(), 2);
    for (i, room) in rooms.iter().enumerate() {
        assert_eq!(room["id"], i + 1);
        for key in [
            "area_m2",
            "centroid",
            "centre",
            "bbox_px",
            "bbox_m",
            "neighbours",
        ] {
            assert!(!room[key].is_null(), "missing {key}");
        }
    }
    let l = image::open(&labels).unwrap();
    assert_eq!(
        (l.width(), l.height(), l.color()),
        (48, 24, image::ColorType::L16)
    );
    let p = image::open(&picture).unwrap();
    assert_eq!((p.width(), p.height()), (48, 24));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_method_runs() {
    for m in ["distance-tree", "voronoi", "distance", "morphological"] {
        succeeds(
            roomtour()
                .arg("segment")
                .arg(shipped_map())
                .args(["--method", m]),
            &format!("{m}: "),
        );
    }
}

#[test]
fn invalid_input_exits_with_2_and_a_clear_message() {
    let dir = temp_dir("cli-bad");
    let bad_yaml = dir.join("bad.yaml");
    std::fs::write(&bad_yaml, "image: x.pgm\nresolution: -1\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["segment".into(), dir.join("none.png").display().to_string()],
            "none.png",
        ),
        (
            vec!["segment".into(), bad_yaml.display().to_string()],
            "resolution",
        ),
        (
            vec![
                "segment".into(),
                shipped_map().display().to_string(),
                "--method".into(),
                "magic".into(),
            ],
            "magic",
        ),
        (
            vec![
                "segment".into(),
                shipped_map().display().to_string(),
                "--work-cell=-1".into(),
            ],
            "work-cell",
        ),
    ];
    for (args, needle) in cases {
        let out = roomtour().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn segment_pools_to_the_work_cell_size_asked_for() {
    let dir = temp_dir("cli-work");
    for (work, want, rooms) in [("0.2", 0.2, 2), ("0", 0.1, 2)] {
        let json = dir.join(format!("w{work}.json"));
        succeeds(
            roomtour()
                .arg("segment")
                .arg(shipped_map())
                .args(["--work-cell", work, "--json"])
                .arg(&json),
            "",
        );
        let report: serde_json::Value = read_json(&json);
        assert_eq!(report["work_cell_m"], want);
        assert_eq!(report["rooms"].as_array().unwrap().len(), rooms, "{work}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
