//! Fuzzing of the mission loader and the journal reader with structured inputs (proptest):
//! mission files built from the format's own pieces with hostile values mixed in (control
//! characters, huge and non-finite numbers, escaping includes, wrong kinds), and journals of
//! valid, corrupt, torn and oversized lines.
//!
//! `cargo test` runs proptest's default number of cases; `PROPTEST_CASES=20000 cargo test -p
//! roomtour-missions --test fuzz` runs more. A failing case is kept by proptest in
//! `missions/tests/fuzz.proptest-regressions` and replayed first on every later run.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::path::PathBuf;

use proptest::prelude::*;
use roomtour_missions::mission::catalog;
use roomtour_missions::mission::load::load;
use roomtour_missions::output::journal::{self, Header, Journal, JournalError};

/// A YAML scalar as text: good values, wrong kinds, hostile numbers and strings.
fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u32..5).prop_map(|n| n.to_string()),
        prop::sample::select(vec![
            "0.5",
            "-1",
            "1e300",
            "-1e300",
            "1e-300",
            ".nan",
            ".inf",
            "-.inf",
            "0",
            "true",
            "~",
            "[]",
            "{}",
            "[1, 2]",
            "[1e300, .nan]",
            "\"\\e[2J\"",
            "\"a\\0b\"",
            "\"line\\nbreak\"",
            "AnalyzeMap",
            "vacuum",
            "marker/wagon",
        ])
        .prop_map(str::to_string),
        "[a-zA-Z_]{1,12}",
    ]
}

/// A state name: mostly valid, sometimes hostile.
fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => "[A-Z][A-Z_]{0,8}",
        1 => prop::sample::select(vec!["\"A\\nB\"", "\"\\e[31m\"", "\"a\\0\"", "\"\"", "[x]"])
            .prop_map(str::to_string),
    ]
}

const BEHAVIOURS: &[&str] = &[
    "AnalyzeMap",
    "GoToNextUnprocessedRoom",
    "InspectRoom",
    "DetectionOn",
    "DetectionOff",
    "ChangeTool",
    "GoToNextUnprocessedDirt",
    "Clean",
    "GoToInspectLocation",
    "GoToStart",
    "NoSuchBehaviour",
];

const PARAMS: &[&str] = &[
    "step_m",
    "clearance_m",
    "retries",
    "max_poses",
    "random_attempts",
    "method",
    "start",
    "exact_limit",
    "tool",
    "wagon",
    "wagon_marker",
    "approach_radius_m",
    "candidates",
    "attempts",
    "dirt_merge_m",
    "marker_merge_m",
    "look_distance_m",
    "match_m",
    "pose",
    "tolerance_m",
    "bogus",
];

/// One state's body (a behaviour with parameters, a timeout, or an include).
fn state_body() -> impl Strategy<Value = String> {
    let params = prop::collection::vec((prop::sample::select(PARAMS), scalar()), 0..4);
    prop_oneof![
        6 => (prop::sample::select(BEHAVIOURS), params).prop_map(|(b, ps)| {
            let ps: Vec<String> = ps.iter().map(|(k, v)| format!("{k}: {v}")).collect();
            format!("behavior: {b}\n    params: {{{}}}", ps.join(", "))
        }),
        1 => scalar().prop_map(|s| format!("timeout: {{seconds: {s}, body: {{behavior: Clean}}}}")),
        1 => prop::sample::select(vec![
            "/etc/passwd", "../../../../etc/hostname", "missing.yaml", "\"\\e\"", "."
        ])
        .prop_map(|p| format!("include: {p}")),
    ]
}

/// A mission file: header fields (some hostile) and 1–5 states with transitions.
fn mission() -> impl Strategy<Value = String> {
    (
        prop::option::of(scalar()),
        prop::collection::vec((name(), state_body(), name(), name()), 1..5),
        prop::bool::ANY,
    )
        .prop_map(|(title, states, version)| {
            let mut s = String::new();
            if version {
                s.push_str("version: 1\n");
            }
            if let Some(t) = title {
                s.push_str(&format!("name: {t}\n"));
            }
            s.push_str("outcomes: [succeeded, failed]\n");
            s.push_str(&format!("initial: {}\nstates:\n", states[0].0));
            for (n, body, on_ok, on_bad) in &states {
                s.push_str(&format!(
                    "  {n}:\n    {body}\n    transitions: {{succeeded: {on_ok}, aborted: {on_bad}, failed: failed}}\n"
                ));
            }
            s
        })
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roomtour-fuzz-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

proptest! {
    /// Any mission text loads or is refused with located diagnostics that quote only short,
    /// escaped excerpts: never a panic, never a control character on the terminal.
    #[test]
    fn the_mission_loader_never_panics_or_prints_control_characters(text in mission()) {
        let dir = scratch("mission");
        let path = dir.join("m.yaml");
        std::fs::write(&path, &text).unwrap();
        let registry = catalog::standard();
        let env = catalog::offline_env();
        if let Err(diags) = load(&path, &registry, &env, None) {
            prop_assert!(!diags.is_empty());
            for d in diags.iter() {
                let shown = d.to_string();
                prop_assert!(shown.starts_with(&path.display().to_string()), "{shown}");
                prop_assert!(
                    !shown.chars().any(|c| c.is_control() && c != '\n'),
                    "{shown:?}"
                );
                prop_assert!(shown.len() < 2500, "{} bytes", shown.len());
                prop_assert!(!shown.contains("root:x:0:0"), "quoted /etc/passwd: {shown}");
            }
        }
    }
}

/// One journal line: valid entries and headers, corruption, blank lines, big lines.
fn journal_line() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        4 => (0u64..100, "[a-z]{1,6}", -5i64..5).prop_map(|(seq, k, v)| {
            format!("{{\"seq\":{seq},\"key\":\"{k}\",\"value\":{v}}}").into_bytes()
        }),
        1 => Just(b"{\"roomtour_journal\":1,\"mission\":\"a\",\"map\":\"b\",\"world\":\"c\"}".to_vec()),
        1 => Just(b"{\"roomtour_journal\":7,\"mission\":\"a\",\"map\":\"b\",\"world\":\"c\"}".to_vec()),
        1 => Just(Vec::new()),
        1 => prop::collection::vec(any::<u8>(), 0..64),
        1 => (1usize..200_000).prop_map(|n| {
            let mut l = b"{\"seq\":0,\"key\":\"".to_vec();
            l.resize(l.len() + n, b'z');
            l
        }),
    ]
}

proptest! {
    /// Any journal reads or is refused with a short message; a torn line is only ever the
    /// last one and only without its newline; what reads is what the valid lines said.
    #[test]
    fn the_journal_reader_never_panics_and_reports_briefly(
        lines in prop::collection::vec(journal_line(), 0..12),
        torn in prop::bool::ANY,
    ) {
        let dir = scratch("journal");
        let path = Journal::path_in(&dir);
        let mut f = std::fs::File::create(&path).unwrap();
        for (i, l) in lines.iter().enumerate() {
            f.write_all(l).unwrap();
            if !(torn && i + 1 == lines.len()) {
                f.write_all(b"\n").unwrap();
            }
        }
        drop(f);
        match journal::read(&path) {
            Ok(r) => {
                let size = std::fs::metadata(&path).unwrap().len();
                prop_assert!(r.valid_len <= size);
                if r.dropped_torn_line {
                    prop_assert!(torn);
                }
                prop_assert!(r.entries as usize <= lines.len());
            }
            Err(e) => {
                let shown = e.to_string();
                prop_assert!(shown.len() < 600, "{} bytes: {}", shown.len(), &shown[..600]);
                prop_assert!(!shown.chars().any(char::is_control), "{shown:?}");
                let is_corrupt = matches!(e, JournalError::Corrupt { .. });
                prop_assert!(is_corrupt, "{shown}");
            }
        }
        // Resuming with another run's header never succeeds, and never changes the file.
        let before = std::fs::read(&path).unwrap();
        let header = Header::new("x".into(), "y".into(), "z".into());
        prop_assert!(Journal::resume(&dir, &header).is_err());
        prop_assert_eq!(std::fs::read(&path).unwrap(), before);
    }
}
