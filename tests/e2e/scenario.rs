//! `roomtour test`, scenario files and `run --nav mock --scenario` through the binary: the
//! shipped test files pass with full transition coverage, a wrong expectation fails with a
//! diff, broken files exit 2 with a located error, JUnit XML is well formed, and the graph
//! draws what was never taken dashed.

use std::path::Path;
use std::process::Output;

use super::{assert_says, exits, quiet_run, roomtour, scratch, text};

/// The shipped test files, one per shipped mission.
fn shipped() -> Vec<String> {
    let dir = super::repo().join("missions/tests");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".test.yaml"))
        .map(|n| format!("missions/tests/{n}"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_shipped_tests_pass_with_full_transition_coverage() {
    let dir = scratch("shipped-tests");
    let coverage = dir.join("coverage.json");
    let files = shipped();
    assert!(files.len() >= 6, "{files:?}");
    let out = roomtour()
        .arg("test")
        .args(&files)
        .arg("--coverage")
        .arg("--coverage-out")
        .arg(&coverage)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(stdout.contains(" 0 failed"), "{}", text(&out));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&coverage).unwrap()).unwrap();
    let missions = json["missions"].as_array().unwrap();
    // Every shipped mission is under test, and every transition of each was taken.
    let mut names: Vec<&str> = missions
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "CLEAN_BUILDING",
            "CLEAN_FOUND_DIRT",
            "FETCH_TOOL",
            "FIRST_ROOM",
            "INSPECT_ROOMS",
            "TIMED_ROOMS"
        ]
    );
    for m in missions {
        for t in m["transitions"].as_array().unwrap() {
            assert!(
                t["taken"].as_u64().unwrap() > 0,
                "{}: never taken: {t}",
                m["name"]
            );
        }
        for s in m["states"].as_array().unwrap() {
            assert!(
                s["entered"].as_u64().unwrap() > 0,
                "{}: never entered: {s}",
                m["name"]
            );
        }
    }
    assert!(
        stdout.contains("coverage of missions/tests/../clean-building.yaml (CLEAN_BUILDING): states 12/12 (100 %), transitions 27/27 (100 %)"),
        "{stdout}"
    );
}

/// `roomtour test FILE` refuses the file (exit code 2) naming `at` on stderr: the run's output.
fn test_refused(file: &str, at: &str) -> Output {
    let out = exits(roomtour().args(["test", file]), 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(at), "expected `{at}`\n{}", text(&out));
    out
}

/// Writes a test file of `clean-building.yaml` with `cases` (YAML) into `dir`.
fn test_file(dir: &Path, name: &str, cases: &str) -> String {
    let repo = super::repo().canonicalize().unwrap();
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!(
            "version: 1\nmission: {}/missions/clean-building.yaml\nscenario: {}/missions/tests/scenarios/three-rooms.yaml\ncases:\n{cases}",
            repo.display(),
            repo.display()
        ),
    )
    .unwrap();
    path.display().to_string()
}

#[test]
fn a_wrong_expectation_fails_with_the_expected_and_the_actual() {
    let dir = scratch("wrong-expectation");
    let file = test_file(
        &dir,
        "wrong.test.yaml",
        "  - name: right\n    expect: {outcome: succeeded}\n  - name: wrong\n    expect:\n      outcome: failed\n      not_entered: [RETURN]\n      userdata: {tool: mop}\n      report: {rooms: {2: unreachable}}\n",
    );
    let junit = dir.join("junit.xml");
    let out = roomtour()
        .args(["test", &file, "--junit"])
        .arg(&junit)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        stdout.contains("ok    ") && stdout.contains(": right ("),
        "{stdout}"
    );
    for line in [
        "FAIL  ",
        "outcome: expected `failed`, got `succeeded`",
        "not_entered: `RETURN` was entered 1 time",
        "userdata.tool: expected \"mop\", got \"vacuum\"",
        "report.rooms.2: expected `unreachable`, got `inspected`",
        "path: ANALYZE_MAP=succeeded → INSPECT_ROOMS/NEXT_ROOM=succeeded",
        "1 passed, 1 failed",
    ] {
        assert!(stdout.contains(line), "missing `{line}`:\n{stdout}");
    }
    let xml = std::fs::read_to_string(&junit).unwrap();
    check_xml(&xml);
    assert_eq!(xml.matches("<testcase ").count(), 2, "{xml}");
    assert_eq!(xml.matches("<failure ").count(), 1, "{xml}");
    assert!(xml.contains("tests=\"2\" failures=\"1\""), "{xml}");
}

#[test]
fn the_junit_file_has_one_well_formed_testcase_per_case() {
    let dir = scratch("junit");
    let junit = dir.join("junit.xml");
    let files = shipped();
    exits(
        roomtour()
            .arg("test")
            .args(&files)
            .args(["--quiet", "--junit"])
            .arg(&junit),
        0,
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    check_xml(&xml);
    let cases: usize = files
        .iter()
        .map(|f| {
            let t = std::fs::read_to_string(super::repo().join(f)).unwrap();
            t.lines().filter(|l| l.starts_with("  - name: ")).count()
        })
        .sum();
    assert_eq!(xml.matches("<testcase ").count(), cases, "{xml}");
    assert_eq!(xml.matches("<testsuite ").count(), files.len(), "{xml}");
}

/// A small well-formedness check: one root, tags balanced and properly nested, attribute
/// values quoted, no raw `<` or `&` in text or values outside entities.
fn check_xml(xml: &str) {
    let body = xml
        .strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n")
        .expect("XML declaration");
    let mut stack: Vec<String> = Vec::new();
    let mut roots = 0;
    let mut rest = body;
    while let Some(open) = rest.find('<') {
        check_text(&rest[..open]);
        let close = rest[open..].find('>').expect("unclosed tag") + open;
        let tag = &rest[open + 1..close];
        rest = &rest[close + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
            continue;
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let name: String = tag.chars().take_while(|c| !c.is_whitespace()).collect();
        assert!(
            !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric()),
            "bad tag <{tag}>"
        );
        check_attributes(&tag[name.len()..]);
        if stack.is_empty() {
            roots += 1;
        }
        if !self_closing {
            stack.push(name);
        }
    }
    check_text(rest);
    assert!(stack.is_empty(), "unclosed {stack:?}");
    assert_eq!(roots, 1, "one root element");
}

fn check_text(t: &str) {
    let mut s = t;
    while let Some(i) = s.find('&') {
        let entity = &s[i..];
        assert!(
            ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                .iter()
                .any(|e| entity.starts_with(e)),
            "raw & in {t:?}"
        );
        s = &s[i + 1..];
    }
    assert!(!t.contains('<') && !t.contains('>'), "raw < or > in {t:?}");
}

fn check_attributes(attrs: &str) {
    let mut s = attrs.trim();
    while !s.is_empty() {
        let eq = s
            .find("=\"")
            .unwrap_or_else(|| panic!("attribute without a quoted value: {s}"));
        let name = &s[..eq];
        assert!(
            name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
            "{name}"
        );
        let value_end = s[eq + 2..].find('"').expect("unterminated value") + eq + 2;
        check_text(&s[eq + 2..value_end]);
        s = s[value_end + 1..].trim_start();
    }
}

#[test]
fn broken_scenario_and_test_files_exit_2_with_a_located_field() {
    let dir = scratch("broken-tests");
    let repo = super::repo().canonicalize().unwrap();
    // A typo in a scenario field: the line and column of the key, and the field named.
    let scenario = dir.join("bad.yaml");
    std::fs::write(
        &scenario,
        "version: 1\nmap: {file: x.yaml}\nnavigate:\n  - {purpose: inspection, repyl: fail}\n",
    )
    .unwrap();
    let file = test_file(
        &dir,
        "uses-bad.test.yaml",
        &format!("  - name: a\n    scenario: {}\n", scenario.display()),
    );
    let at = format!(
        "{}:4:27: error: scenario: unknown field `repyl`",
        scenario.display()
    );
    let out = test_refused(&file, &at);
    assert!(
        !String::from_utf8_lossy(&out.stdout).contains("passed"),
        "{}",
        text(&out)
    );

    // A field that does not go with the action, inline in a test file.
    let file = test_file(
        &dir,
        "inline.test.yaml",
        "  - name: a\n    scenario:\n      change_tool: [{purpose: inspection, reply: fail}]\n",
    );
    let at = format!("{file}:7:31: error: `purpose` does not apply to `change_tool` rules");
    test_refused(&file, &at);

    // A test file: an unknown expectation and a state the mission does not have.
    let file = test_file(
        &dir,
        "expect.test.yaml",
        "  - name: a\n    expect: {outcome: failed, entered: [CHANGE_TOLO]}\n  - name: b\n    expect: {outcom: failed}\n",
    );
    let at = format!("{file}:8:14: error: test file: unknown field `outcom`");
    test_refused(&file, &at);
    let file2 = test_file(
        &dir,
        "state.test.yaml",
        "  - name: a\n    expect: {outcome: failed, entered: [CHANGE_TOLO]}\n",
    );
    let out = roomtour().args(["test", &file2]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let at =
        format!("{file2}:6:41: error: `expect.entered`: the mission has no state `CHANGE_TOLO`");
    assert!(
        err.contains(&at) && err.contains("did you mean `CHANGE_TOOL`?"),
        "expected `{at}`\n{}",
        text(&out)
    );

    // `run --scenario` refuses the same broken scenario before anything runs.
    let out = exits(
        quiet_run("missions/inspect-rooms.yaml")
            .args(["--nav", "mock", "--scenario"])
            .arg(&scenario),
        2,
    );
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains(":4:27: error: scenario: unknown field `repyl`"),
        "{}",
        text(&out)
    );
    let _ = repo;
}

#[test]
fn run_with_a_scenario_ends_as_the_scenario_makes_it() {
    let dir = scratch("run-scenario");
    let report = dir.join("report.json");
    // Without a scenario the mock has no wagon, so the tool cannot be fetched; the shipped
    // scenario gives one, and a failing return is scripted.
    let scenario = dir.join("return-fails.yaml");
    let repo = super::repo().canonicalize().unwrap();
    std::fs::write(
        &scenario,
        format!(
            "version: 1\nextends: {}/missions/tests/scenarios/three-rooms.yaml\nnavigate: [{{purpose: return, reply: fail, reason: door closed}}]\n",
            repo.display()
        ),
    )
    .unwrap();
    let out = exits(
        quiet_run("missions/clean-building.yaml")
            .args(["--nav", "mock", "--scenario"])
            .arg(&scenario)
            .arg("--report")
            .arg(&report),
        1,
    );
    assert_says(&out, "return to the start: FAILED");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["outcome"], "failed");
    let cleaned = r["dirt"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["status"] == "cleaned")
        .count();
    assert_eq!(cleaned, 2, "{r}");

    // The scenario's own map is used, and --scenario needs --nav mock.
    exits(
        quiet_run("missions/clean-building.yaml")
            .args(["--scenario"])
            .arg(&scenario),
        2,
    );
}

#[test]
fn the_graph_draws_never_taken_transitions_dashed() {
    let dir = scratch("graph-coverage");
    let coverage = dir.join("coverage.json");
    let file = test_file(
        &dir,
        "one.test.yaml",
        "  - name: ok\n    expect: {outcome: succeeded}\n",
    );
    exits(
        roomtour()
            .args(["test", &file, "--quiet", "--coverage-out"])
            .arg(&coverage),
        0,
    );
    let out = exits(
        roomtour()
            .args(["graph", "missions/clean-building.yaml", "--coverage"])
            .arg(&coverage),
        0,
    );
    let dot = String::from_utf8_lossy(&out.stdout);
    let edge = |from: &str, label: &str| {
        dot.lines()
            .find(|l| {
                l.contains(&format!("\"CLEAN_BUILDING/{from}\" ->"))
                    && l.contains(&format!("label=\"{label}\""))
            })
            .unwrap_or_else(|| panic!("no edge {from} {label}:\n{dot}"))
            .to_owned()
    };
    assert!(
        edge("CHANGE_TOOL", "aborted").contains("style=dashed"),
        "{dot}"
    );
    assert!(
        !edge("CHANGE_TOOL", "succeeded").contains("dashed"),
        "{dot}"
    );
    let out = roomtour()
        .args([
            "graph",
            "missions/clean-building.yaml",
            "--format",
            "mermaid",
            "--coverage",
        ])
        .arg(&coverage)
        .output()
        .unwrap();
    let mermaid = String::from_utf8_lossy(&out.stdout);
    assert!(mermaid.contains(": aborted (never taken)"), "{mermaid}");
    assert!(!mermaid.contains(": succeeded (never taken)"), "{mermaid}");
    // A coverage file of another mission is refused.
    exits(
        roomtour()
            .args(["graph", "missions/examples/fetch-tool.yaml", "--coverage"])
            .arg(&coverage),
        2,
    );
}

#[test]
fn the_schemas_describe_scenario_and_test_files() {
    for (flag, field) in [("--scenario", "navigate"), ("--test", "cases")] {
        let out = roomtour().args(["schema", flag]).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", text(&out));
        let schema: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert!(schema["properties"][field].is_object(), "{flag}: {schema}");
    }
}

#[test]
fn a_preempt_during_cleaning_leaves_the_journal_right() {
    let dir = scratch("preempt-journal");
    let repo = super::repo().canonicalize().unwrap();
    let base = format!(
        "{}/missions/tests/scenarios/three-rooms.yaml",
        repo.display()
    );
    let preempt = dir.join("preempt.yaml");
    std::fs::write(
        &preempt,
        format!("version: 1\nextends: {base}\ninterventions: [{{do: preempt, on_enter: CLEAN_DIRT/CLEAN, after_s: 2}}]\n"),
    )
    .unwrap();
    let journal = dir.join("journal");
    let out = exits(
        quiet_run("missions/clean-building.yaml")
            .args(["--nav", "mock", "--scenario"])
            .arg(&preempt)
            .arg("--journal")
            .arg(&journal),
        1,
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("mission outcome: preempted"),
        "{}",
        text(&out)
    );
    // The last entry of each key: every room done, both spots found, none cleaned.
    let lines = std::fs::read_to_string(journal.join("journal.jsonl")).unwrap();
    let last = |key: &str| -> serde_json::Value {
        lines
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .rfind(|e| e["key"] == key)
            .unwrap_or_else(|| panic!("no `{key}` in the journal:\n{lines}"))["value"]
            .clone()
    };
    let rooms = last("rooms");
    assert!(
        rooms["rooms"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r["status"] == "inspected"),
        "{rooms}"
    );
    let dirt = last("dirt");
    let spots = dirt["spots"].as_array().unwrap();
    assert_eq!(spots.len(), 2, "{dirt}");
    assert!(spots.iter().all(|s| s["status"] != "cleaned"), "{dirt}");
    // Resumed without the preempt, it visits no room again and cleans both spots.
    let trace = dir.join("trace.jsonl");
    let out = exits(
        quiet_run("missions/clean-building.yaml")
            .args(["--nav", "mock", "--resume", "--scenario", &base])
            .arg("--journal")
            .arg(&journal)
            .arg("--trace")
            .arg(&trace),
        0,
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("dirt: 2 spots found, 2 cleaned"),
        "{}",
        text(&out)
    );
    let trace = std::fs::read_to_string(&trace).unwrap();
    assert!(
        !trace.contains("\"room_entered\""),
        "a room was entered again"
    );
}
