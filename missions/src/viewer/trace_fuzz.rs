//! Hostile traces against the trace reader and the status fold (proptest).
//!
//! Traces are built from structured lines — events of every kind the fold reads, headers,
//! lines cut anywhere, fields of the wrong type, giant and tiny numbers, long strings, deep
//! nesting, binary junk — and must be read without a panic: refused with a located error, or
//! replayed, and then every seek (forward, back, by time) gives JSON, the same as a fresh
//! replay gives. `cargo test` runs 64 cases; `PROPTEST_CASES=5000 cargo test -p
//! roomtour-missions --lib trace_fuzz` runs longer. Failures are kept in
//! `proptest-regressions/` and replayed first on every run.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use proptest::prelude::*;
use serde_json::{Value, json};

use super::replay::{MAX_LINE_BYTES, Replay, TraceError};

fn config() -> ProptestConfig {
    let mut config = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        config.cases = 64;
    }
    config
}

/// Numbers a hostile trace puts where the fold expects ordinary ones.
fn number() -> impl Strategy<Value = Value> {
    prop_oneof![
        (-50.0f64..50.0).prop_map(Value::from),
        Just(json!(1e308)),
        Just(json!(-1e308)),
        Just(json!(5e-324)),
        Just(json!(u64::MAX)),
        Just(json!(i64::MIN)),
        Just(json!(0)),
        any::<i32>().prop_map(Value::from),
    ]
}

/// A value of any JSON type, for fields that should hold something else.
fn junk() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        number(),
        "[a-z<>&\"'\\\\ \u{0}\u{1b}\n]{0,12}".prop_map(Value::from),
    ];
    leaf.prop_recursive(3, 16, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::from),
            prop::collection::btree_map("[a-z_]{1,6}", inner, 0..4)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

fn pose() -> impl Strategy<Value = Value> {
    prop_oneof![
        (number(), number(), number()).prop_map(|(x, y, yaw)| json!({"x": x, "y": y, "yaw": yaw})),
        junk(),
    ]
}

/// The `data` of a domain event: every kind the fold reads, with plausible or hostile fields.
fn domain_data() -> impl Strategy<Value = Value> {
    let room = prop_oneof![0u32..20, Just(u32::MAX)].prop_map(Value::from);
    prop_oneof![
        pose().prop_map(|p| json!({"kind": "robot_pose", "pose": p})),
        (pose(), "[a-z_<>]{0,10}").prop_map(|(p, w)| json!({"kind": "goal", "pose": p, "purpose": w})),
        (pose(), any::<bool>()).prop_map(|(p, r)| json!({"kind": "goal_ended", "pose": p, "reached": r})),
        (prop::collection::vec(0u32..30, 0..20), prop::collection::vec(0u32..30, 0..5), number())
            .prop_map(|(o, u, l)| json!({"kind": "rooms_planned", "order": o, "unreachable": u, "tour_length_m": l})),
        (room.clone(), pose()).prop_map(|(r, p)| json!({"kind": "room_entered", "room": r, "pose": p})),
        (room.clone(), number()).prop_map(|(r, a)| json!({"kind": "room_unreachable", "room": r, "attempts": a})),
        (room.clone(), prop::collection::vec(pose(), 0..6))
            .prop_map(|(r, p)| json!({"kind": "inspection_planned", "room": r, "poses": p})),
        (room.clone(), prop_oneof![0usize..8, Just(usize::MAX)], "[a-z_<>\"]{0,12}")
            .prop_map(|(r, i, s)| json!({"kind": "inspection_pose", "room": r, "index": i, "status": s})),
        (room, number(), number())
            .prop_map(|(r, a, b)| json!({"kind": "room_inspected", "room": r, "poses_planned": a, "poses_reached": b})),
        (number(), number()).prop_map(|(x, y)| json!({"kind": "dirt_found", "x": x, "y": y})),
        (0u32..10, any::<bool>()).prop_map(|(id, v)| json!({"kind": "dirt_cleaned", "id": id, "verified": v})),
        "[a-z/<>]{0,10}".prop_map(|t| json!({"kind": "tool_changed", "tool": t})),
        Just(json!({"kind": "detection_started"})),
        junk().prop_map(|j| json!({"kind": "robot_pose", "pose": j})),
        junk(),
    ]
}

/// A userdata value the fold reads as a plan or a ledger, or anything else.
fn written_value() -> impl Strategy<Value = Value> {
    let status = prop_oneof![
        Just("inspected".to_string()),
        Just("unprocessed".to_string()),
        "<img src=x onerror=alert(1)>|[a-z_]{0,8}".prop_map(String::from),
    ];
    prop_oneof![
        (
            prop::collection::vec((0u32..20, number(), number()), 0..6),
            any::<bool>()
        )
            .prop_map(|(rooms, with_labels)| {
                let rooms: Vec<Value> = rooms
                    .into_iter()
                    .map(|(id, x, y)| json!({"id": id, "centre": [x, y], "area_m2": 3.0}))
                    .collect();
                let labels = if with_labels {
                    json!({"width": 2, "height": 1, "transform": null, "rows": [[[1, 1], [2, 1]]]})
                } else {
                    Value::Null
                };
                json!({"rooms": rooms, "unreachable": [], "labels": labels})
            }),
        prop::collection::vec((0u32..20, status.clone()), 0..6).prop_map(|rooms| {
            let rooms: Vec<Value> = rooms
                .into_iter()
                .map(|(id, s)| json!({"id": id, "status": s, "poses": []}))
                .collect();
            json!({"rooms": rooms})
        }),
        prop::collection::vec((0u32..20, number(), status), 0..6).prop_map(|spots| {
            let spots: Vec<Value> = spots
                .into_iter()
                .map(|(id, x, s)| json!({"id": id, "x": x, "y": 1.0, "status": s}))
                .collect();
            json!({"spots": spots})
        }),
        // A width × height far beyond what the viewer accepts.
        Just(
            json!({"rooms": [], "labels": {"width": u64::MAX, "height": 3, "transform": null, "rows": []}})
        ),
        junk(),
    ]
}

/// One event line's JSON.
fn event() -> impl Strategy<Value = Value> {
    let kind = prop_oneof![
        Just(json!({"event": "started"})),
        Just(json!({"event": "enter"})),
        Just(json!({"event": "exit", "dropped": false})),
        junk().prop_map(|o| json!({"event": "outcome", "outcome": o})),
        ("[a-z_]{1,8}", written_value())
            .prop_map(|(k, v)| json!({"event": "write", "key": k, "type_name": "T", "value": v})),
        Just(json!({"event": "preempt_requested"})),
        Just(json!({"event": "paused"})),
        junk().prop_map(|m| json!({"event": "error", "message": m})),
        junk().prop_map(|o| json!({"event": "finished", "outcome": o})),
        domain_data().prop_map(|d| json!({"event": "domain", "name": "x", "data": d})),
        "[a-z_]{1,10}".prop_map(|e| json!({"event": e})),
    ];
    let path = prop_oneof![
        Just("M".to_string()),
        Just("M/A".to_string()),
        Just("M/A/B".to_string()),
        "[A-Z/\u{0}\n<]{0,8}".prop_map(String::from),
    ];
    (
        kind,
        path,
        prop_oneof![number(), junk()],
        prop_oneof![number(), junk()],
        prop::option::of(number()),
    )
        .prop_map(|(mut e, path, seq, t, sim)| {
            let obj = e.as_object_mut().unwrap();
            obj.insert("path".into(), path.into());
            obj.insert("seq".into(), seq);
            obj.insert("t".into(), t);
            if let Some(sim) = sim {
                obj.insert("sim_time".into(), sim);
            }
            e
        })
}

/// One line of a hostile trace, without its newline.
fn line() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        8 => event().prop_map(|e| e.to_string().into_bytes()),
        // An event cut anywhere.
        2 => (event(), any::<prop::sample::Index>()).prop_map(|(e, at)| {
            let text = e.to_string().into_bytes();
            let cut = at.index(text.len().max(1));
            text[..cut].to_vec()
        }),
        1 => Just(
            br#"{"roomtour_trace":1,"mission":"M","structure":{"name":"M"},"grid":{"width":2,"height":1,"transform":null,"rows":[[[0,1],[1,1]]]}}"#
                .to_vec()
        ),
        1 => junk().prop_map(|j| json!({"roomtour_trace": j, "grid": j}).to_string().into_bytes()),
        1 => junk().prop_map(|j| json!({"structure": j}).to_string().into_bytes()),
        1 => junk().prop_map(|j| j.to_string().into_bytes()),
        // Numbers JSON allows but no float holds, and nesting deeper than the parser goes.
        1 => Just(br#"{"event":"enter","seq":1e400,"t":-1e999}"#.to_vec()),
        1 => (1usize..600).prop_map(|d| format!("{}{}", "[".repeat(d), "]".repeat(d)).into_bytes()),
        // A long string field.
        1 => (1usize..200_000).prop_map(|n| json!({"event": "error", "message": "x".repeat(n)}).to_string().into_bytes()),
        1 => prop::collection::vec(any::<u8>(), 0..64),
        1 => Just(Vec::new()),
    ]
}

/// A whole trace: lines joined by newlines, the last one with or without its newline.
fn trace() -> impl Strategy<Value = Vec<u8>> {
    (prop::collection::vec(line(), 0..40), any::<bool>()).prop_map(|(lines, newline_at_end)| {
        let mut out = Vec::new();
        for (i, l) in lines.iter().enumerate() {
            out.extend_from_slice(l);
            if i + 1 < lines.len() || newline_at_end {
                out.push(b'\n');
            }
        }
        out
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn hostile_traces_are_refused_or_replayed_never_a_panic(
        bytes in trace(),
        seeks in prop::collection::vec((any::<prop::sample::Index>(), 0usize..50), 1..8),
        times in prop::collection::vec(-1e6f64..1e6, 0..4),
    ) {
        match Replay::read(&bytes[..], Path::new("hostile.jsonl")) {
            Err(TraceError::BadLine { line, message, .. }) => {
                let lines = bytes.split(|&b| b == b'\n').count();
                prop_assert!(line >= 1 && line <= lines, "line {line} of {lines}: {message}");
                prop_assert!(!message.is_empty());
            }
            Err(TraceError::Empty { .. }) => {}
            Err(other) => prop_assert!(false, "unexpected error {other}"),
            Ok(replay) => {
                prop_assert!(!replay.is_empty());
                let _: Value = serde_json::from_str(&replay.map_json()).unwrap();
                for t in times {
                    prop_assert!(replay.index_at(t) < replay.len());
                }
                for (at, path_from) in seeks {
                    let i = at.index(replay.len() + 2);
                    let frame = replay.frame_json(i, path_from);
                    let parsed: Value = serde_json::from_str(&frame).unwrap();
                    prop_assert!(parsed["index"].as_u64().unwrap() < replay.len() as u64);
                    // Seeking back and forth gives what a fresh fold gives.
                    let fresh = Replay::read(&bytes[..], Path::new("hostile.jsonl")).unwrap();
                    prop_assert_eq!(frame, fresh.frame_json(i, path_from));
                }
            }
        }
    }
}

#[test]
fn a_line_over_the_limit_is_refused_with_its_number() {
    let mut bytes = br#"{"event":"started","seq":0,"t":0,"path":"M"}"#.to_vec();
    bytes.push(b'\n');
    bytes.extend_from_slice(br#"{"event":"error","message":""#);
    bytes.resize(bytes.len() + MAX_LINE_BYTES, b'x');
    bytes.extend_from_slice(b"\"}\n");
    let err = Replay::read(&bytes[..], Path::new("big.jsonl"))
        .err()
        .expect("refused");
    assert!(
        err.to_string().starts_with("big.jsonl:2: line longer than"),
        "{err}"
    );
}
