//! Every file in tests/data/broken/ is refused with exit status 2 and a located error; its
//! first line says where (`# expect: LINE:COLUMN words`).

use super::{exits, roomtour, text};

#[test]
fn every_broken_mission_is_refused_with_a_located_error() {
    let dir = super::repo().join("tests/data/broken");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "only {} broken files", files.len());
    for file in files {
        let first = std::fs::read_to_string(&file).unwrap();
        let expect = first
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{} has no `# expect:` line", file.display()));
        let (at, words) = expect.split_once(' ').unwrap();
        let rel = format!(
            "tests/data/broken/{}",
            file.file_name().unwrap().to_string_lossy()
        );
        for command in ["check", "run"] {
            let mut cmd = roomtour();
            cmd.arg(command).arg(&rel);
            if command == "run" {
                cmd.args(["--nav", "mock", "--quiet"]);
            }
            let out = cmd.output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(
                out.status.code(),
                Some(2),
                "{rel} ({command}): {}",
                text(&out)
            );
            assert!(!err.contains("panicked"), "{rel}: {}", text(&out));
            let located = format!("{rel}:{at}");
            assert!(
                err.lines()
                    .any(|l| l.starts_with(&located) && l.contains(words)),
                "{rel} ({command}): expected `{located}: … {words}`\n{}",
                text(&out)
            );
        }
    }
}

#[test]
fn a_huge_file_is_refused_without_reading_it_all() {
    let dir = super::scratch("huge");
    let path = dir.join("huge.yaml");
    let line = "# padding padding padding padding padding padding padding padding\n";
    std::fs::write(&path, line.repeat(40_000)).unwrap();
    let out = roomtour().arg("check").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(":1:1: error: file is") && err.contains("at most"),
        "{}",
        text(&out)
    );
}

#[test]
fn bad_arguments_are_invalid_input() {
    exits(
        roomtour().args(["run", "missions/clean-building.yaml", "--speed", "fast"]),
        2,
    );
    exits(roomtour().args(["check", "no/such/mission.yaml"]), 2);
}

#[test]
fn every_shipped_mission_checks_clean() {
    let mut files = vec![
        "missions/clean-building.yaml".to_string(),
        "missions/inspect-rooms.yaml".to_string(),
        "missions/include/inspect-each-room.yaml".to_string(),
    ];
    for e in std::fs::read_dir(super::repo().join("missions/examples")).unwrap() {
        let p = e.unwrap().path();
        // `include` is a link to the shared includes, not a mission.
        if p.extension().is_none_or(|x| x != "yaml") {
            continue;
        }
        files.push(format!(
            "missions/examples/{}",
            p.file_name().unwrap().to_string_lossy()
        ));
    }
    for f in files {
        let out = roomtour().args(["check", &f]).output().unwrap();
        // The shared room loop needs the plan from an including file.
        if f.contains("include/") {
            assert_eq!(out.status.code(), Some(2), "{f}: {}", text(&out));
            assert!(String::from_utf8_lossy(&out.stderr).contains("room_plan"));
        } else {
            assert_eq!(out.status.code(), Some(0), "{f}: {}", text(&out));
        }
    }
    let out = roomtour().arg("schema").output().unwrap();
    let schema: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(schema["$defs"]["behaviors"]["InspectRoom"]["properties"]["step_m"].is_object());
}
