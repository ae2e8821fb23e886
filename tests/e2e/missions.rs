//! Whole missions through the binary: the default building in the simulator, navigation
//! failures, kill and resume, and the mock backend.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use roomtour_behaviors::mission::{DirtLedger, RoomLedger};
use roomtour_missions::output::journal;
use roomtour_missions::output::report::{DirtStatus, FOUND_RADIUS_M, Report, RoomStatus};

use super::{assert_says, exits, quiet_run, roomtour, scratch, text};

fn read_report(path: &std::path::Path) -> Report {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("invalid report: {e}\n{text}"))
}

#[test]
fn the_default_building_is_inspected_and_cleaned() {
    let dir = scratch("default");
    let report = dir.join("report.json");
    let picture = dir.join("picture.png");
    let out = exits(
        quiet_run("missions/clean-building.yaml")
            .args(["--report"])
            .arg(&report)
            .arg("--picture")
            .arg(&picture),
        0,
    );
    assert_says(&out, "mission outcome: succeeded");
    let r = read_report(&report);
    assert_eq!(r.outcome, "succeeded");
    assert!(r.rooms.len() >= 12, "{} rooms", r.rooms.len());
    // Every room is reachable in the default building, so every room is inspected.
    for room in &r.rooms {
        assert_eq!(room.status, RoomStatus::Inspected, "room {}", room.id);
        assert!(room.poses_reached <= room.poses_planned);
        // The coverage planner looks until the camera has seen (nearly) all of the room.
        let coverage = room.coverage.expect("detection ran in every room");
        assert!(coverage >= 0.95, "room {} coverage {coverage}", room.id);
    }
    let sim = r.sim.as_ref().unwrap();
    let need = (f64::from(sim.dirt_total) * 0.95).ceil() as u32;
    assert!(
        sim.dirt_found >= need,
        "found {} of {}",
        sim.dirt_found,
        sim.dirt_total
    );
    assert!(
        sim.dirt_cleaned >= need,
        "cleaned {} of {}",
        sim.dirt_cleaned,
        sim.dirt_total
    );
    assert!(
        sim.coverage >= 0.97 && sim.coverage <= 1.0,
        "coverage {}",
        sim.coverage
    );
    assert!(sim.path_length_m > 0.0 && sim.sim_time_s > 0.0);
    let cleaned = r
        .dirt
        .iter()
        .filter(|d| d.status == DirtStatus::Cleaned)
        .count();
    assert!(cleaned as u32 >= need);
    let png = std::fs::read(&picture).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn navigation_failures_do_not_stop_the_mission() {
    let dir = scratch("failures");
    let report = dir.join("report.json");
    let trace = dir.join("trace.jsonl");
    let out = quiet_run("missions/inspect-rooms.yaml")
        .args(["--nav-failure-rate", "0.2", "--seed", "3", "--report"])
        .arg(&report)
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    // The mission ends (either way) and says what became of every room.
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
    let r = read_report(&report);
    assert!(
        r.outcome == "succeeded" || r.outcome == "failed",
        "{}",
        r.outcome
    );
    assert!(r.rooms.len() >= 12);
    // The failures did happen: some goals were given up on the way.
    let failed_goals = domain_events(&trace, "goal_ended")
        .iter()
        .filter(|g| g["reached"] == false)
        .count();
    assert!(failed_goals >= 5, "only {failed_goals} goals failed");
    let listed: usize = r
        .rooms
        .iter()
        .filter(|x| matches!(x.status, RoomStatus::Inspected | RoomStatus::Unreachable))
        .count();
    assert_eq!(listed, r.rooms.len());
    let unreachable: Vec<u32> = r
        .rooms
        .iter()
        .filter(|x| x.status == RoomStatus::Unreachable)
        .map(|x| x.id)
        .collect();
    let stdout = String::from_utf8_lossy(&out.stdout);
    for id in &unreachable {
        assert!(
            stdout.contains("unreachable:"),
            "room {id} not listed: {}",
            text(&out)
        );
    }
}

/// The room ledger and dirt ledger the journal in `dir` holds (empty when there is none yet).
fn journaled(dir: &std::path::Path) -> (RoomLedger, DirtLedger) {
    let Ok(r) = journal::read(&journal::Journal::path_in(dir)) else {
        return Default::default();
    };
    let get = |key: &str| r.values.get(key).cloned().unwrap_or_default();
    (
        serde_json::from_value(get("rooms")).unwrap_or_default(),
        serde_json::from_value(get("dirt")).unwrap_or_default(),
    )
}

fn done_rooms(l: &RoomLedger) -> BTreeSet<u32> {
    l.rooms
        .iter()
        .filter(|x| x.status.is_done())
        .map(|x| x.id)
        .collect()
}

fn cleaned_spots(d: &DirtLedger) -> BTreeSet<u32> {
    d.spots
        .iter()
        .filter(|s| s.status == roomtour_behaviors::mission::DirtStatus::Cleaned)
        .map(|s| s.id)
        .collect()
}

/// The `data` of the domain events called `name` in a trace.
fn domain_events(trace: &std::path::Path, name: &str) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(trace).unwrap_or_default();
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|e| e["event"] == "domain" && e["name"] == name)
        .map(|e| e["data"].clone())
        .collect()
}

fn ids(events: &[serde_json::Value], field: &str) -> Vec<u32> {
    events
        .iter()
        .filter_map(|d| d[field].as_u64())
        .map(|i| i as u32)
        .collect()
}

/// Runs the cleaning mission on `journal_dir` (resuming when asked) and SIGKILLs it as soon
/// as the journal satisfies `until`; returns the journal as it was left.
fn run_until_killed(
    journal_dir: &std::path::Path,
    resume: bool,
    until: impl Fn(&RoomLedger, &DirtLedger) -> bool,
) -> (RoomLedger, DirtLedger) {
    use std::os::unix::process::ExitStatusExt;
    let mut cmd = quiet_run("missions/clean-building.yaml");
    cmd.args(["--speed", "500"]);
    if resume {
        cmd.arg("--resume");
    }
    let mut child = cmd
        .arg("--journal")
        .arg(journal_dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(180);
    loop {
        let (rooms, dirt) = journaled(journal_dir);
        if until(&rooms, &dirt) {
            break;
        }
        assert!(Instant::now() < deadline, "the mission got nowhere in time");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the mission ended before it was killed"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap(); // SIGKILL on Unix: no chance to flush or clean up
    let status = child.wait().unwrap();
    assert_eq!(
        status.signal(),
        Some(9),
        "not killed by SIGKILL: {status:?}"
    );
    // Whatever was synced before the kill is in the journal (maybe more than we saw).
    journaled(journal_dir)
}

/// Every spot of `before` is in `after` under the same id at the same place.
fn assert_no_detection_lost(before: &DirtLedger, after: &DirtLedger, when: &str) {
    for s in &before.spots {
        let kept = after
            .get(s.id)
            .unwrap_or_else(|| panic!("{when}: spot {} lost", s.id));
        assert!(
            (kept.x - s.x).hypot(kept.y - s.y) <= FOUND_RADIUS_M,
            "{when}: spot {} moved",
            s.id
        );
    }
    assert!(
        after.spots.len() >= before.spots.len(),
        "{when}: spots lost"
    );
}

#[test]
fn a_killed_mission_resumes_without_redoing_or_losing_anything() {
    let dir = scratch("resume");
    let journal_dir = dir.join("journal");
    // Killed while inspecting rooms …
    let (rooms_a, dirt_a) = run_until_killed(&journal_dir, false, |rooms, _| {
        let done = done_rooms(rooms).len();
        done >= 3 && done < rooms.rooms.len()
    });
    let done_a = done_rooms(&rooms_a);
    assert!(done_a.len() < rooms_a.rooms.len(), "killed too late");
    // … resumed, and killed again while cleaning …
    let (rooms_b, dirt_b) =
        run_until_killed(&journal_dir, true, |_, dirt| cleaned_spots(dirt).len() >= 3);
    let cleaned_b = cleaned_spots(&dirt_b);
    assert!(cleaned_b.len() < dirt_b.spots.len(), "killed too late");
    // … resumed to the end.
    let trace = dir.join("trace.jsonl");
    let report = dir.join("report.json");
    exits(
        quiet_run("missions/clean-building.yaml")
            .args(["--resume", "--journal"])
            .arg(&journal_dir)
            .arg("--trace")
            .arg(&trace)
            .arg("--report")
            .arg(&report),
        0,
    );
    let (rooms_c, dirt_c) = journaled(&journal_dir);
    let r = read_report(&report);
    assert_eq!(r.outcome, "succeeded");

    // No room inspected twice: the records of rooms finished before a kill never change
    // again (a second inspection would count entry attempts and poses anew), and the last run
    // enters no room finished before it, and none twice.
    for rec in rooms_a.rooms.iter().filter(|x| done_a.contains(&x.id)) {
        assert_eq!(rooms_b.get(rec.id), Some(rec), "room {} redone", rec.id);
        assert_eq!(rooms_c.get(rec.id), Some(rec), "room {} redone", rec.id);
    }
    let done_b = done_rooms(&rooms_b);
    assert_eq!(
        done_b.len(),
        rooms_b.rooms.len(),
        "rooms left while cleaning"
    );
    let entered = ids(&domain_events(&trace, "room_entered"), "room");
    assert!(
        entered.is_empty(),
        "rooms entered after the rooms were done: {entered:?}"
    );

    // Every spot cleaned once: spots cleaned before the second kill are not approached,
    // cleaned or changed again; together with those cleaned afterwards they are all spots.
    let targeted = ids(&domain_events(&trace, "dirt_targeted"), "id");
    let cleaned_c = ids(&domain_events(&trace, "dirt_cleaned"), "id");
    assert!(!targeted.is_empty(), "the last run cleaned nothing");
    for id in targeted.iter().chain(&cleaned_c) {
        assert!(
            !cleaned_b.contains(id),
            "spot {id} cleaned again after resume"
        );
    }
    let unique: BTreeSet<u32> = cleaned_c.iter().copied().collect();
    assert_eq!(
        unique.len(),
        cleaned_c.len(),
        "a spot cleaned twice: {cleaned_c:?}"
    );
    for id in &cleaned_b {
        assert_eq!(
            dirt_c.get(*id),
            dirt_b.get(*id),
            "spot {id} changed after resume"
        );
    }
    let cleaned_all: BTreeSet<u32> = cleaned_b.union(&unique).copied().collect();
    assert_eq!(cleaned_all, cleaned_spots(&dirt_c));

    // No detection lost: every spot found before a kill is still known after it.
    assert_no_detection_lost(&dirt_a, &dirt_b, "first kill");
    assert_no_detection_lost(&dirt_b, &dirt_c, "second kill");
    assert_eq!(r.dirt.len(), dirt_c.spots.len());

    // The mission finished: every room inspected, (almost) every spot cleaned.
    assert!(r.rooms.iter().all(|x| x.status == RoomStatus::Inspected));
    let cleaned = r
        .dirt
        .iter()
        .filter(|d| d.status == DirtStatus::Cleaned)
        .count();
    assert_eq!(cleaned, cleaned_all.len());
    // The built-in world has 25 spots; the resumed world no longer holds the cleaned ones.
    let sim = r.sim.unwrap();
    assert_eq!(sim.dirt_total as usize + cleaned_b.len(), 25);
    assert!(
        cleaned >= 24,
        "only {cleaned} of 25 spots cleaned: {sim:?}\n{:?}",
        dirt_c.spots
    );
}

/// A `timeout:` counts the robot's clock: 60 simulated seconds, whatever the speed.
#[test]
fn a_timeout_counts_simulated_seconds_at_any_speed() {
    let dir = scratch("timeout");
    for speed in ["max", "50"] {
        let report = dir.join(format!("report-{speed}.json"));
        let out = exits(
            quiet_run("tests/data/missions/rooms-for-a-minute.yaml")
                .args(["--speed", speed, "--report"])
                .arg(&report),
            1,
        );
        let r = read_report(&report);
        assert_eq!(r.outcome, "late", "speed {speed}");
        let sim = r.sim.unwrap().sim_time_s;
        // Fired at 60 s, give or take the last simulation step.
        assert!(
            (60.0..61.5).contains(&sim),
            "speed {speed}: {sim} s simulated"
        );
        // The rooms the mission never got to are said to be so, not `unreachable`.
        assert!(r.rooms.iter().all(|x| x.status != RoomStatus::Unreachable));
        assert!(r.rooms.iter().any(|x| x.status == RoomStatus::NotAttempted));
        assert_says(&out, "not attempted: ");
    }
}

#[test]
fn the_mock_backend_runs_a_mission() {
    let dir = scratch("mock");
    let report = dir.join("report.json");
    let out = quiet_run("missions/clean-building.yaml")
        .args(["--nav", "mock", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
    let r = read_report(&report);
    assert!(r.sim.is_none());
    assert!(!r.rooms.is_empty());
}

/// `--camera` gives a robot without a simulator its camera: inspection plans with it (a camera
/// that sees 1 m needs more viewpoints than the default 2.5 m one), and a bad value is refused
/// naming the field.
#[test]
fn the_mock_plans_with_the_camera_given_on_the_command_line() {
    let dir = scratch("camera");
    let planned = |camera: Option<&str>| {
        let report = dir.join("report.json");
        let mut c = quiet_run("missions/inspect-rooms.yaml");
        c.args(["--nav", "mock"]).arg("--report").arg(&report);
        if let Some(spec) = camera {
            c.args(["--camera", spec]);
        }
        let out = c.output().unwrap();
        assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
        let r = read_report(&report);
        r.rooms.iter().map(|room| room.poses_planned).sum::<u32>()
    };
    let default = planned(None);
    let short = planned(Some("range_m=1.0,fov_deg=60"));
    assert!(
        default > 0 && short > default,
        "{short} poses with 1 m, {default} with 2.5 m"
    );
    for (spec, field) in [
        ("range_m=50", "range_m"),
        ("fov_deg=wide", "fov_deg"),
        ("zoom=2", "zoom"),
    ] {
        let out = roomtour()
            .args([
                "run",
                "missions/inspect-rooms.yaml",
                "--nav",
                "mock",
                "--camera",
                spec,
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{spec}: {}", text(&out));
        assert!(text(&out).contains(field), "{spec}: {}", text(&out));
    }
    // The simulator's camera is its world's.
    let out = exits(
        roomtour().args([
            "run",
            "missions/inspect-rooms.yaml",
            "--camera",
            "range_m=3",
        ]),
        2,
    );
    assert!(text(&out).contains("robot.camera"), "{}", text(&out));
}

/// Off a terminal, progress is plain log lines on stderr; `--quiet` leaves only the summary.
#[test]
fn progress_is_plain_lines_off_a_terminal_and_quiet_silences_it() {
    let run = |quiet: bool| {
        let mut c = roomtour();
        c.args(["run", "missions/inspect-rooms.yaml", "--nav", "mock"]);
        if quiet {
            c.arg("--quiet");
        }
        c.output().unwrap()
    };
    let out = run(false);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("rooms done: "))
        .collect();
    assert!(lines.len() >= 12, "{}", text(&out));
    assert!(!err.contains('\r'), "a progress bar off a terminal");
    assert_says(&out, "mission outcome: succeeded");
    assert_says(&out, "return to the start: done");

    let out = run(true);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert_eq!(String::from_utf8_lossy(&out.stderr), "", "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("mission outcome: succeeded"));
}

/// A robot that cannot get back to the start says so and the mission fails (exit status 1).
#[test]
fn a_failed_return_to_the_start_fails_the_mission() {
    let dir = scratch("return");
    let report = dir.join("report.json");
    let trace = dir.join("trace.jsonl");
    let out = exits(
        quiet_run("missions/inspect-rooms.yaml")
            .args([
                "--world",
                "tests/data/missions/start-blocked-world.yaml",
                "--report",
            ])
            .arg(&report)
            .arg("--trace")
            .arg(&trace),
        1,
    );
    assert_says(&out, "return to the start: FAILED");
    let r = read_report(&report);
    assert_eq!(r.outcome, "failed");
    // Every room was done before the return was tried: the failure is the return's.
    assert!(r.rooms.iter().all(|x| x.status == RoomStatus::Inspected));
    let failed = domain_events(&trace, "return_failed");
    assert_eq!(failed.len(), 1);
    assert_eq!(
        failed[0]["attempts"], 4,
        "the start and three poses next to it"
    );
}

/// A small furnished building shipped with the tests (4 offices off one corridor), with no
/// world file: `--dirt` scatters the dirt and the mission's tool wagon is placed by default.
const SMALL_FURNISHED_MAP: &str = "tests/data/maps/small-office.yaml";

#[test]
fn the_cleaning_mission_runs_on_a_map_without_a_world_file() {
    let dir = scratch("no-world");
    let report = dir.join("report.json");
    let out = exits(
        quiet_run("missions/clean-building.yaml")
            .args([
                "--map",
                SMALL_FURNISHED_MAP,
                "--dirt",
                "10",
                "--seed",
                "5",
                "--report",
            ])
            .arg(&report),
        0,
    );
    let r = read_report(&report);
    assert_eq!(r.outcome, "succeeded");
    assert_eq!(r.outcome_reason, None);
    let sim = r.sim.as_ref().unwrap();
    assert!(sim.coverage >= 0.97, "coverage {}", sim.coverage);
    assert_eq!(sim.dirt_total, 10);
    assert_eq!(sim.dirt_found, 10, "{}", text(&out));
    assert_eq!(sim.dirt_cleaned, 10, "{}", text(&out));
}

#[test]
fn a_mission_that_fails_names_the_state_and_the_cause() {
    let dir = scratch("no-wagon");
    let world = dir.join("world.yaml");
    std::fs::write(&world, "dirt: []\n").unwrap();
    let report = dir.join("report.json");
    let out = exits(
        roomtour()
            .args([
                "run",
                "missions/clean-building.yaml",
                "--map",
                SMALL_FURNISHED_MAP,
                "--world",
            ])
            .arg(&world)
            .args(["--quiet", "--report"])
            .arg(&report),
        1,
    );
    let r = read_report(&report);
    assert_eq!(r.outcome, "failed");
    let reason = r.outcome_reason.unwrap();
    assert!(
        reason.starts_with("CHANGE_TOOL: no tool wagon: its marker `marker/wagon` was never seen"),
        "{reason}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("mission outcome: failed ({reason})")),
        "{}",
        text(&out)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains(&reason));
}
