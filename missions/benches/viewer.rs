//! Viewer throughput: how fast the hub folds a mission's events, and what a browser frame and
//! the replay of a long trace cost. Prints one JSON line.
//!
//! `cargo bench -p roomtour-missions --bench viewer`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use roomtour_missions::viewer::hub::{Cursor, Hub};
use roomtour_missions::viewer::replay::Replay;
use serde_json::{Value, json};

/// A synthetic mission's events: 14 rooms, 12 inspection poses each, robot poses every 5 cm
/// of a zig-zag path, room ledger writes after each pose.
fn events() -> Vec<Value> {
    let mut out = Vec::new();
    let mut seq = 0u64;
    let mut push = |path: &str, event: &str, extra: Value| {
        let mut v =
            json!({"seq": seq, "t": seq as f64 * 0.01, "wall_ms": 0, "path": path, "event": event});
        v.as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        out.push(v);
        seq += 1;
    };
    push("M", "started", json!({}));
    let rooms: Vec<Value> = (1..=14)
        .map(|id| json!({"id": id, "centre": [id as f64 * 3.0, 5.0], "area_m2": 20.0}))
        .collect();
    push(
        "M/ANALYZE",
        "write",
        json!({"key": "room_plan", "type_name": "RoomPlan", "value": {"rooms": rooms, "unreachable": [], "labels": null}}),
    );
    let mut ledger: Vec<Value> = (1..=14)
        .map(|id| json!({"id": id, "status": "pending", "poses": []}))
        .collect();
    let (mut x, mut y) = (0.0f64, 0.0f64);
    for room in 0..14usize {
        push("M/ROOMS/GO", "enter", json!({}));
        push(
            "M/ROOMS/GO",
            "domain",
            json!({"name": "room_entered", "data": {"kind": "room_entered", "room": room + 1, "pose": {"x": x, "y": y, "yaw": 0.0}}}),
        );
        push("M/ROOMS/GO", "exit", json!({"dropped": false}));
        push("M/ROOMS/INSPECT", "enter", json!({}));
        let poses: Vec<Value> = (0..12)
            .map(|i| json!({"x": f64::from(i), "y": 1.0, "yaw": 0.0}))
            .collect();
        push(
            "M/ROOMS/INSPECT",
            "domain",
            json!({"name": "inspection_planned", "data": {"kind": "inspection_planned", "room": room + 1, "poses": poses}}),
        );
        for pose in 0..12 {
            for _ in 0..60 {
                x += 0.05;
                y = (x * 0.3).sin() * 4.0;
                push(
                    "M/ROOMS/INSPECT",
                    "domain",
                    json!({"name": "robot_pose", "data": {"kind": "robot_pose", "pose": {"x": x, "y": y, "yaw": 0.3}}}),
                );
            }
            push(
                "M/ROOMS/INSPECT",
                "domain",
                json!({"name": "inspection_pose", "data": {"kind": "inspection_pose", "room": room + 1, "index": pose, "status": "reached"}}),
            );
            ledger[room]["status"] = json!("visiting");
            ledger[room]["poses"] = json!((0..=pose).map(|i| json!({"pose": {"x": f64::from(i), "y": 1.0, "yaw": 0.0}, "status": "reached"})).collect::<Vec<_>>());
            push(
                "M/ROOMS/INSPECT",
                "write",
                json!({"key": "rooms", "type_name": "RoomLedger", "value": {"rooms": ledger.clone()}}),
            );
        }
        push("M/ROOMS/INSPECT", "exit", json!({"dropped": false}));
    }
    push("M", "finished", json!({"outcome": "succeeded"}));
    out
}

fn main() {
    let events = events();
    let n = events.len();

    let hub = Hub::new(None);
    let start = Instant::now();
    for e in &events {
        hub.apply(e);
    }
    let fold_s = start.elapsed().as_secs_f64();

    // A browser that connects at the end: first frame (status + log tail + path).
    let start = Instant::now();
    let mut cursor = Cursor::default();
    let first = hub.frame(&mut cursor);
    let first_frame_ms = start.elapsed().as_secs_f64() * 1e3;
    // A steady-state frame after one more event.
    hub.apply(&json!({"seq": n, "t": 0.0, "path": "M", "event": "paused"}));
    let start = Instant::now();
    let next = hub.frame(&mut cursor);
    let next_frame_ms = start.elapsed().as_secs_f64() * 1e3;

    // Replay: load a trace of these events, seek to the end, back to the middle.
    let text: String = events.iter().map(|e| format!("{e}\n")).collect();
    let start = Instant::now();
    let replay = Replay::read(text.as_bytes(), std::path::Path::new("bench.jsonl")).unwrap();
    let load_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let _ = replay.frame_json(n, 0);
    let seek_end_ms = start.elapsed().as_secs_f64() * 1e3;
    let start = Instant::now();
    let _ = replay.frame_json(n / 2, usize::MAX);
    let seek_back_ms = start.elapsed().as_secs_f64() * 1e3;

    println!(
        "{}",
        json!({
            "events": n,
            "trace_bytes": text.len(),
            "fold_events_per_sec": (n as f64 / fold_s).round(),
            "path_points": hub.status().path_len,
            "first_frame_bytes": first.len(),
            "first_frame_ms": first_frame_ms,
            "next_frame_bytes": next.len(),
            "next_frame_ms": next_frame_ms,
            "replay_load_s": load_s,
            "replay_seek_end_ms": seek_end_ms,
            "replay_seek_back_ms": seek_back_ms,
        })
    );
}
