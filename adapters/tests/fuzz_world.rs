//! Fuzzing of the world loader with structured world files (proptest): every field of the
//! format with good, wrong-kind, huge, tiny and non-finite values. A world either loads with
//! every number inside its range, or is refused naming the file (and, for a value that
//! fails its range, the field and its line and column).
//!
//! `PROPTEST_CASES=20000 cargo test -p roomtour-adapters --test fuzz_world` runs more cases;
//! failures are kept in `adapters/tests/fuzz_world.proptest-regressions`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use roomtour_adapters::sim::{World, WorldError};

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (-50.0f64..50.0).prop_map(|v| format!("{v:.3}")),
        1 => (0.0f64..1.0).prop_map(|v| format!("{v:.3}")),
        2 => prop::sample::select(vec![
            "1e300", "-1e300", "1e-300", "1e-9", "1e-12", "1e9", ".nan", ".inf", "-.inf", "0",
            "2", "-1", "\"x\"", "[]", "~", "true",
        ])
        .prop_map(str::to_string),
    ]
}

fn label() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => "[a-z/]{1,10}",
        1 => prop::sample::select(vec!["\"\\e[2J\"", "\"a\\0b\"", "\"\\n\"", "\"\"", "\" \""])
            .prop_map(str::to_string),
    ]
}

const ROBOT: &[&str] = &[
    "radius_m",
    "max_linear_m_s",
    "max_angular_rad_s",
    "step_m",
    "step_rad",
    "tool_change_s",
    "wagon_reach_m",
    "clean_s",
    "clean_radius_m",
    "clean_reach_m",
    "bogus",
];
const CAMERA: &[&str] = &["range_m", "fov_deg", "height_m", "noise_m", "frame_rate_hz"];
const FAILURES: &[&str] = &["navigation", "tool_change", "cleaning", "detection_miss"];

fn world() -> impl Strategy<Value = String> {
    (
        prop::option::of((number(), number(), number())),
        prop::collection::vec((number(), number(), number()), 0..3),
        prop::collection::vec((label(), number(), number()), 0..3),
        prop::option::of((number(), number(), label())),
        prop::collection::vec((number(), number(), number(), number(), number()), 0..2),
        prop::collection::vec((prop::sample::select(FAILURES), number()), 0..3),
        prop::collection::vec((prop::sample::select(ROBOT), number()), 0..4),
        prop::collection::vec((prop::sample::select(CAMERA), number()), 0..3),
    )
        .prop_map(
            |(start, dirt, markers, wagon, blocked, failures, robot, camera)| {
                let mut s = String::from("seed: 3\n");
                if let Some((x, y, yaw)) = start {
                    s.push_str(&format!("start: {{x: {x}, y: {y}, yaw: {yaw}}}\n"));
                }
                s.push_str("dirt:\n");
                for (x, y, r) in &dirt {
                    s.push_str(&format!("  - {{x: {x}, y: {y}, radius: {r}}}\n"));
                }
                if dirt.is_empty() {
                    s.push_str("  []\n");
                }
                s.push_str("markers:\n");
                for (l, x, y) in &markers {
                    s.push_str(&format!("  - label: {l}\n    x: {x}\n    y: {y}\n"));
                }
                if markers.is_empty() {
                    s.push_str("  []\n");
                }
                if let Some((x, y, tool)) = wagon {
                    s.push_str(&format!("wagon: {{x: {x}, y: {y}, tools: [{tool}]}}\n"));
                }
                s.push_str("blocked:\n");
                for (a, b, c, d, t) in &blocked {
                    s.push_str(&format!(
                        "  - {{at_s: {t}, min: [{a}, {b}], max: [{c}, {d}]}}\n"
                    ));
                }
                if blocked.is_empty() {
                    s.push_str("  []\n");
                }
                s.push_str("failures:\n");
                for (k, v) in &failures {
                    s.push_str(&format!("  {k}: {v}\n"));
                }
                if failures.is_empty() {
                    s.push_str("  {}\n");
                }
                s.push_str("robot:\n");
                for (k, v) in &robot {
                    s.push_str(&format!("  {k}: {v}\n"));
                }
                s.push_str("  camera:\n");
                for (k, v) in &camera {
                    s.push_str(&format!("    {k}: {v}\n"));
                }
                if camera.is_empty() {
                    s.push_str("    {}\n");
                }
                s
            },
        )
}

proptest! {
    #[test]
    fn the_world_loader_accepts_only_worlds_in_range(text in world()) {
        match World::parse(&text, "w.yaml") {
            Ok(w) => {
                prop_assert!(w.validate().is_ok());
                let r = &w.robot;
                prop_assert!(r.step_m >= 0.01 && r.step_rad >= 0.01, "{text}");
                prop_assert!(r.camera.model.range_m <= 20.0 && r.max_linear_m_s >= 0.01, "{text}");
            }
            Err(e) => {
                let shown = e.to_string();
                prop_assert!(shown.starts_with("w.yaml"), "{shown}");
                prop_assert!(!shown.chars().any(char::is_control), "{shown:?}");
                prop_assert!(shown.len() < 1000, "{shown}");
                if let WorldError::Invalid { line, field, .. } = &e {
                    // Every field the validation names is written in this file except the
                    // lists' lengths: it is located.
                    prop_assert!(line.is_some(), "{field} not located in\n{text}");
                }
            }
        }
    }
}
