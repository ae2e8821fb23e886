//! Soak test: short cleaning missions with random faults (navigation failures, tool-change and
//! cleaning failures, blocked areas), SIGKILLed at random times and resumed until they end,
//! with the journal's invariants checked after every kill and the report's at the end.
//!
//! `cargo test` runs [`DEFAULT_RUNS`] missions (well under a minute); `scripts/soak.sh N`
//! runs N (`SOAK_RUNS`, with `SOAK_SEED` choosing the faults).

use std::collections::BTreeSet;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use roomtour_behaviors::mission::{DirtLedger, DirtStatus, RoomLedger, RoomStatus};
use roomtour_missions::output::journal;
use roomtour_missions::output::report::{Report, RoomStatus as ReportStatus};

use super::{quiet_run, repo, scratch, text};

/// Missions per `cargo test`.
const DEFAULT_RUNS: u64 = 2;
/// Most kills per mission before it is let run to its end.
const MAX_KILLS: u32 = 3;

/// The journal as it stands: the room and dirt ledgers (empty before the first entry).
fn journaled(dir: &Path) -> Result<(RoomLedger, DirtLedger), String> {
    let path = journal::Journal::path_in(dir);
    if !path.exists() {
        return Ok(Default::default());
    }
    let r = journal::read(&path).map_err(|e| e.to_string())?;
    let get = |key: &str| r.values.get(key).cloned().unwrap_or_default();
    Ok((
        serde_json::from_value(get("rooms")).unwrap_or_default(),
        serde_json::from_value(get("dirt")).unwrap_or_default(),
    ))
}

/// Invariants of one journal state, and between a journal state and a later one.
fn check(before: &(RoomLedger, DirtLedger), after: &(RoomLedger, DirtLedger), when: &str) {
    let (rooms_a, dirt_a) = before;
    let (rooms_b, dirt_b) = after;
    for r in &rooms_b.rooms {
        assert!(
            !(r.status == RoomStatus::Inspected && r.entered_at.is_none()),
            "{when}: room {} inspected but never entered",
            r.id
        );
    }
    // A room finished before a kill is never done again: its record does not change.
    for r in rooms_a.rooms.iter().filter(|r| r.status.is_done()) {
        assert_eq!(rooms_b.get(r.id), Some(r), "{when}: room {} redone", r.id);
    }
    // A spot cleaned before a kill is never cleaned (or changed) again.
    for s in dirt_a
        .spots
        .iter()
        .filter(|s| s.status == DirtStatus::Cleaned)
    {
        assert_eq!(dirt_b.get(s.id), Some(s), "{when}: spot {} changed", s.id);
    }
    let ids: BTreeSet<u32> = dirt_b.spots.iter().map(|s| s.id).collect();
    assert_eq!(ids.len(), dirt_b.spots.len(), "{when}: a spot id twice");
}

/// The default building's world with random faults added.
fn faulty_world(rng: &mut StdRng) -> String {
    let mut w =
        std::fs::read_to_string(repo().join("missions/worlds/default-building.yaml")).unwrap();
    w.push_str(&format!(
        "failures: {{tool_change: {:.2}, cleaning: {:.2}}}\nblocked:\n",
        rng.gen_range(0.0..0.3),
        rng.gen_range(0.0..0.3)
    ));
    for _ in 0..rng.gen_range(0..4) {
        let (x, y, size) = (
            rng.gen_range(1.0..39.0),
            rng.gen_range(1.0..22.0),
            rng.gen_range(0.5..1.5),
        );
        let at: f64 = rng.gen_range(0.0..1500.0);
        w.push_str(&format!(
            "  - {{at_s: {at:.0}, until_s: {:.0}, min: [{x:.2}, {y:.2}], max: [{:.2}, {:.2}]}}\n",
            at + rng.gen_range(50.0..500.0),
            x + size,
            y + size
        ));
    }
    w
}

/// One mission: run, kill at random times, resume to the end; checks every invariant.
fn soak_one(run: u64, rng: &mut StdRng) {
    let dir = scratch(&format!("soak-{run}"));
    let world = dir.join("world.yaml");
    std::fs::write(&world, faulty_world(rng)).unwrap();
    let journal_dir = dir.join("journal");
    let report = dir.join("report.json");
    let seed = rng.gen_range(0..1000u64).to_string();
    let rate = format!("{:.2}", rng.gen_range(0.0..0.3));
    let args = |resume: bool| {
        let mut cmd = quiet_run("missions/clean-building.yaml");
        cmd.arg("--world")
            .arg(&world)
            .args(["--seed", &seed, "--nav-failure-rate", &rate, "--journal"])
            .arg(&journal_dir);
        if resume {
            cmd.arg("--resume");
        }
        cmd
    };
    let what = format!("run {run} (seed {seed}, nav failures {rate})");
    let mut last = journaled(&journal_dir).unwrap();
    let mut started = false;
    for kill in 0..MAX_KILLS {
        let mut child = args(started)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        started = true;
        let wait = Duration::from_millis(rng.gen_range(100..1500));
        let t = Instant::now();
        while t.elapsed() < wait && child.try_wait().unwrap().is_none() {
            std::thread::sleep(Duration::from_millis(5));
        }
        if child.try_wait().unwrap().is_some() {
            break; // it finished before the kill: the final run below only reports
        }
        child.kill().unwrap();
        let status = child.wait().unwrap();
        if status.signal() != Some(9) {
            break; // ended on its own in the meantime
        }
        let now = journaled(&journal_dir)
            .unwrap_or_else(|e| panic!("{what}: journal unreadable after kill {kill}: {e}"));
        check(&last, &now, &format!("{what}, kill {kill}"));
        last = now;
    }
    let out = args(started).arg("--report").arg(&report).output().unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{what}: {}",
        text(&out)
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    let end = journaled(&journal_dir).unwrap();
    check(&last, &end, &format!("{what}, last run"));
    let r: Report = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    // Every journaled room is in the report, with what the journal says of it.
    for rec in &end.0.rooms {
        let rep = r
            .rooms
            .iter()
            .find(|x| x.id == rec.id)
            .unwrap_or_else(|| panic!("{what}: room {} missing from the report", rec.id));
        match rec.status {
            RoomStatus::Inspected => assert_eq!(rep.status, ReportStatus::Inspected, "{what}"),
            RoomStatus::Unreachable => {
                assert_eq!(rep.status, ReportStatus::Unreachable, "{what}")
            }
            _ => {}
        }
    }
    let sim = r.sim.unwrap();
    assert!(sim.dirt_cleaned <= sim.dirt_total, "{what}: {sim:?}");
}

#[test]
fn missions_with_random_faults_and_kills_keep_the_journal_invariants() {
    let runs = std::env::var("SOAK_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_RUNS);
    let seed = std::env::var("SOAK_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(12);
    let mut rng = StdRng::seed_from_u64(seed);
    for run in 0..runs {
        soak_one(run, &mut rng);
    }
}
