//! The reproductions of issue 12 that the hostile corpus does not already run: a journal
//! survives invalid input, `--resume` refuses a journal of another map or world, a torn last
//! journal line is reported, and `graph` never prints a control character.

use std::path::Path;
use std::process::Output;

use super::{exits, quiet_run, roomtour, scratch, text};

/// `roomtour run MISSION --nav mock --quiet ARGS --journal JOURNAL`.
fn mock_run(mission: &str, journal: &Path, args: &[&str]) -> Output {
    roomtour()
        .args(["run", mission, "--nav", "mock", "--quiet"])
        .args(args)
        .arg("--journal")
        .arg(journal)
        .output()
        .unwrap()
}

/// A finished mock run on the default building journaled in `dir`; returns the journal bytes.
fn journaled_run(dir: &Path) -> Vec<u8> {
    let out = mock_run("missions/inspect-rooms.yaml", dir, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let bytes = std::fs::read(dir.join("journal.jsonl")).unwrap();
    assert!(bytes.starts_with(b"{\"roomtour_journal\":1,"), "no header");
    bytes
}

#[test]
fn invalid_input_never_wipes_the_journal() {
    let dir = scratch("keep-journal");
    let journal = dir.join("j");
    let before = journaled_run(&journal);
    let nan_world = dir.join("nan.yaml");
    std::fs::write(&nan_world, "start: {x: .nan, y: 1.0}\n").unwrap();
    let cases: [&[&str]; 4] = [
        &["tests/data/broken/02-unknown-behaviour.yaml"],
        &[
            "missions/inspect-rooms.yaml",
            "--world",
            nan_world.to_str().unwrap(),
        ],
        &["missions/inspect-rooms.yaml", "--nav-failure-rate", "2"],
        &["missions/inspect-rooms.yaml", "--viewer", "1.2.3.4:1"],
    ];
    for args in cases {
        let out = roomtour()
            .arg("run")
            .args(args)
            .arg("--journal")
            .arg(&journal)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out));
        assert_eq!(
            std::fs::read(journal.join("journal.jsonl")).unwrap(),
            before,
            "{args:?} changed the journal"
        );
    }
}

#[test]
fn resume_refuses_a_journal_of_another_map_or_world() {
    let dir = scratch("other-map");
    let journal = dir.join("j");
    let out = mock_run(
        "missions/inspect-rooms.yaml",
        &journal,
        &["--map", "behaviors/tests/data/two_rooms.yaml"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let before = std::fs::read(journal.join("journal.jsonl")).unwrap();
    // The default building instead of the two rooms: refused, nothing reported as done.
    let out = exits(
        quiet_run("missions/inspect-rooms.yaml")
            .args(["--resume"])
            .arg("--journal")
            .arg(&journal),
        2,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("was written for another map"), "{err}");
    assert!(!err.contains("another mission"), "{err}");
    // The same map with other dirt is another world.
    let out = mock_run(
        "missions/inspect-rooms.yaml",
        &journal,
        &[
            "--resume",
            "--map",
            "behaviors/tests/data/two_rooms.yaml",
            "--dirt",
            "3",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("another world") && !err.contains("another map"),
        "{err}"
    );
    // Another mission on the same map and world (one without tool changes: a mission that
    // changes tools gets a tool wagon on this map, which makes it another world too).
    let out = mock_run(
        "missions/examples/first-room.yaml",
        &journal,
        &["--resume", "--map", "behaviors/tests/data/two_rooms.yaml"],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("another mission"), "{err}");
    assert_eq!(
        std::fs::read(journal.join("journal.jsonl")).unwrap(),
        before
    );
    // The same inputs resume.
    let out = mock_run(
        "missions/inspect-rooms.yaml",
        &journal,
        &["--resume", "--map", "behaviors/tests/data/two_rooms.yaml"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
}

#[test]
fn a_torn_last_journal_line_is_reported_and_dropped() {
    let dir = scratch("torn");
    let journal = dir.join("j");
    let mut bytes = journaled_run(&journal);
    bytes.extend_from_slice(b"{\"seq\":99,\"key\":\"rooms\",\"val");
    std::fs::write(journal.join("journal.jsonl"), &bytes).unwrap();
    let out = mock_run("missions/inspect-rooms.yaml", &journal, &["--resume"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("last line was cut off"), "{}", text(&out));
    let after = std::fs::read(journal.join("journal.jsonl")).unwrap();
    assert!(after.ends_with(b"\n"), "the torn line is still there");
}

#[test]
fn graph_output_never_holds_control_characters() {
    for format in ["dot", "mermaid"] {
        let out = exits(
            roomtour().args(["graph", "missions/clean-building.yaml", "--format", format]),
            0,
        );
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(
            !s.chars().any(|c| c.is_control() && c != '\n'),
            "{format}: {s}"
        );
        for bad in [
            "tests/data/hostile/missions/name-escape.yaml",
            "tests/data/hostile/missions/state-newline.yaml",
        ] {
            let out = exits(roomtour().args(["graph", bad, "--format", format]), 2);
            assert!(out.stdout.is_empty());
            assert!(!out.stderr.contains(&0x1b), "raw ESC on the terminal");
        }
    }
}
