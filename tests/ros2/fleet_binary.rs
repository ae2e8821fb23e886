//! `roomtour fleet` through the binary: three fake Nav2 robots (`tests/ros2/peers/
//! nav2_robot.py` in `/r1`, `/r2`, `/r3`), three `roomtour serve --ros-namespace /rN` and one
//! `roomtour fleet tests/ros2/fleets/three-robots.yaml`; and serve's refusal of a goal whose
//! rooms checksum is not its map's. These open DDS sockets, so they are ignored by plain
//! `cargo test`; `tests/ros2/run.sh` runs them with `--ignored` inside a private network
//! namespace with only loopback.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use support::{Peer, Running, env, json, repo, scratch};

/// No fleet run here takes this long.
const FLEET_LIMIT: Duration = Duration::from_secs(120);
/// How long each serve gets to match its robot before the next participant joins.
const SETTLE: Duration = Duration::from_millis(1500);
/// The fleet file of the three robots.
const FLEET: &str = "tests/ros2/fleets/three-robots.yaml";
/// The robots: namespace and start (as in the fleet file, which leaves r3's to its amcl_pose).
const ROBOTS: [(&str, [f64; 2]); 3] = [("r1", [0.5, 2.0]), ("r2", [3.5, 2.0]), ("r3", [6.5, 2.0])];

/// The fake Nav2 robot `name` on the three-room map at `start`, in namespace `/name`.
fn robot(dir: &Path, name: &str, start: [f64; 2], extra: &[&str]) -> Peer {
    let map = repo().join("tests/ros2/maps/three-rooms.yaml");
    let (x, y) = (start[0].to_string(), start[1].to_string());
    let mut args = vec![map.to_str().unwrap(), "--start", &x, &y, "0"];
    args.extend_from_slice(extra);
    Peer::start(
        dir,
        &format!("robot-{name}"),
        "nav2_robot.py",
        &args,
        &format!("/{name}"),
    )
}

/// `roomtour serve --nav ros2 --ros-namespace /name`, output in `dir/serve-name.log`.
fn serve(dir: &Path, name: &str) -> Running {
    let log = std::fs::File::create(dir.join(format!("serve-{name}.log"))).unwrap();
    Running(
        Command::new(env!("CARGO_BIN_EXE_roomtour"))
            .current_dir(repo())
            .args(["serve", "--nav", "ros2", "--missions", "missions"])
            .args(["--ros-namespace", &format!("/{name}"), "--ros-timeout", "6"])
            .args(["--ros-domain", &env("ROOMTOUR_ROS_DOMAIN")])
            .arg("--journal-dir")
            .arg(dir.join(format!("journals-{name}")))
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap(),
    )
}

/// `roomtour fleet FLEET --report dir/fleet.json`, output in `dir/fleet.log`.
fn fleet(dir: &Path) -> Child {
    let log = std::fs::File::create(dir.join("fleet.log")).unwrap();
    Command::new(env!("CARGO_BIN_EXE_roomtour"))
        .current_dir(repo())
        .args(["fleet", FLEET, "--ros-silence", "8"])
        .args(["--ros-domain", &env("ROOMTOUR_ROS_DOMAIN")])
        .arg("--report")
        .arg(dir.join("fleet.json"))
        .stdin(Stdio::null())
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .spawn()
        .unwrap()
}

/// The three robots and their serves, started one after the other: when many DDS
/// participants join at once, a Fast DDS peer now and then never matches one of them (see
/// in_namespace.sh).
fn robots_and_serves(dir: &Path, extra: &[&str]) -> (Vec<Peer>, Vec<Running>) {
    let mut robots = Vec::new();
    let mut serves = Vec::new();
    for &(name, start) in &ROBOTS {
        robots.push(robot(dir, name, start, extra));
        serves.push(serve(dir, name));
        let file = format!("serve-{name}.log");
        let begun = Instant::now();
        while !log(dir, &file).contains("roomtour serve: /") {
            assert!(begun.elapsed() < FLEET_LIMIT, "serve {name} did not start");
            std::thread::sleep(Duration::from_millis(100));
        }
        std::thread::sleep(SETTLE);
    }
    (robots, serves)
}

fn log(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_default()
}

/// Every log of the test, for assertion messages.
fn logs(dir: &Path) -> String {
    let mut all = log(dir, "fleet.log");
    for (name, _) in ROBOTS {
        all += &format!(
            "\n--- serve {name}\n{}",
            log(dir, &format!("serve-{name}.log"))
        );
    }
    all
}

/// Waits for the fleet to exit; its exit code.
fn finish(fleet: &mut Child, dir: &Path) -> i32 {
    let start = Instant::now();
    loop {
        if let Some(status) = fleet.try_wait().unwrap() {
            return status.code().unwrap_or(-1);
        }
        if start.elapsed() > FLEET_LIMIT {
            let _ = fleet.kill();
            panic!(
                "the fleet did not finish within {FLEET_LIMIT:?}:\n{}",
                logs(dir)
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn statuses(report: &Value) -> Vec<(u64, String)> {
    report["rooms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["id"].as_u64().unwrap(),
                r["status"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn all_inspected() -> Vec<(u64, String)> {
    (1..=3).map(|id| (id, "inspected".to_string())).collect()
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn three_robots_share_the_rooms() {
    let dir = scratch("fleet-ok");
    let (_robots, _serves) = robots_and_serves(&dir, &[]);
    let mut f = fleet(&dir);
    let code = finish(&mut f, &dir);
    assert_eq!(code, 0, "{}", logs(&dir));
    let report = json(&dir.join("fleet.json"));
    assert_eq!(report["outcome"], "succeeded", "{report}");
    assert_eq!(statuses(&report), all_inspected(), "{report}");
    let robots = report["fleet"]["robots"].as_array().unwrap();
    // One room each, from where each starts: its own.
    for (r, id) in robots.iter().zip(1..) {
        assert_eq!(r["outcome"], "succeeded", "{report}");
        assert_eq!(r["rooms"], serde_json::json!([id]), "{report}");
        assert!(r["lost_at_s"].is_null(), "{report}");
    }
    assert_eq!(report["fleet"]["reallocations"], serde_json::json!([]));
    assert!(report["fleet"]["makespan_s"].as_f64().unwrap() > 0.0);
    // Each robot's own mission report came back with only its room.
    let missions = report["missions"].as_array().unwrap();
    assert_eq!(missions.len(), 3, "{report}");
    for m in missions {
        assert_eq!(m["report"]["rooms"].as_array().unwrap().len(), 1, "{m}");
    }
    assert!(
        log(&dir, "fleet.log").contains("room 2 inspected"),
        "no progress lines: {}",
        logs(&dir)
    );
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn a_killed_serve_s_rooms_go_to_the_others() {
    let dir = scratch("fleet-lost");
    // Slow robots, so r2 is killed while its room is in progress.
    let (robots, mut serves) = robots_and_serves(&dir, &["--step-s", "0.4"]);
    let mut f = fleet(&dir);
    let start = Instant::now();
    while !robots[1].text().contains("GOAL 2 ") {
        assert!(
            start.elapsed() < FLEET_LIMIT,
            "r2 never moved: {}",
            logs(&dir)
        );
        assert!(
            f.try_wait().unwrap().is_none(),
            "the fleet ended early: {}",
            logs(&dir)
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // SIGKILL: serve cannot say goodbye; the fleet notices its silence or its absence.
    serves[1].0.kill().unwrap();
    serves[1].0.wait().unwrap();
    let code = finish(&mut f, &dir);
    assert_eq!(code, 0, "{}", logs(&dir));
    let report = json(&dir.join("fleet.json"));
    assert_eq!(report["outcome"], "succeeded", "{report}");
    assert_eq!(statuses(&report), all_inspected(), "{report}");
    let robots = report["fleet"]["robots"].as_array().unwrap();
    assert_eq!(robots[1]["outcome"], "lost", "{report}");
    assert!(robots[1]["lost_at_s"].as_f64().unwrap() > 0.0, "{report}");
    let moved = report["fleet"]["reallocations"].as_array().unwrap();
    assert_eq!(moved.len(), 1, "{report}");
    assert_eq!(moved[0]["room"], 2, "{report}");
    assert_eq!(moved[0]["from"], "r2", "{report}");
    assert!(moved[0]["to"] == "r1" || moved[0]["to"] == "r3", "{report}");
    let to = if moved[0]["to"] == "r1" { 0 } else { 2 };
    let rooms = robots[to]["rooms"].as_array().unwrap();
    assert!(rooms.contains(&serde_json::json!(2)), "{report}");
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn serve_refuses_rooms_chosen_on_another_map() {
    let dir = scratch("fleet-checksum");
    let robot = robot(&dir, "sum", [0.5, 2.0], &[]);
    let _serve = serve(&dir, "sum");
    let mut c = Peer::start(
        &dir,
        "client",
        "mission_client.py",
        &[
            "inspect-rooms.yaml",
            "--parameters",
            "{\"rooms\": [1], \"map_checksum\": \"0123456789abcdef\"}",
        ],
        "/sum",
    );
    c.wait_for(&["RESULT", "REJECTED"], FLEET_LIMIT);
    let line = c.text();
    let result: Value = serde_json::from_str(
        line.lines()
            .find_map(|l| l.strip_prefix("RESULT "))
            .unwrap(),
    )
    .unwrap();
    assert_eq!(result["outcome"], "failed", "{line}");
    let reason = result["outcome_reason"].as_str().unwrap();
    assert!(
        reason.contains("differs from 0123456789abcdef") && reason.contains("4439d418135f4df8"),
        "{reason}"
    );
    assert!(
        !robot.text().lines().any(|l| l.starts_with("GOAL")),
        "the robot moved: {}",
        robot.text()
    );
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn ctrl_c_cancels_every_goal() {
    let dir = scratch("fleet-ctrl-c");
    let (robots, _serves) = robots_and_serves(&dir, &["--step-s", "0.4"]);
    let mut f = fleet(&dir);
    let start = Instant::now();
    while !robots
        .iter()
        .all(|r| r.text().lines().any(|l| l.starts_with("GOAL")))
    {
        assert!(
            start.elapsed() < FLEET_LIMIT,
            "not every robot moved: {}",
            logs(&dir)
        );
        assert!(
            f.try_wait().unwrap().is_none(),
            "the fleet ended early: {}",
            logs(&dir)
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let pid = f.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let code = finish(&mut f, &dir);
    assert_eq!(code, 1, "{}", logs(&dir));
    let report = json(&dir.join("fleet.json"));
    assert_eq!(report["outcome"], "preempted", "{report}");
    assert_eq!(
        report["fleet"]["reallocations"],
        serde_json::json!([]),
        "{report}"
    );
    for (name, _) in ROBOTS {
        let serve = log(&dir, &format!("serve-{name}.log"));
        assert!(
            serve.contains("goal canceled by its client"),
            "{name} was not canceled: {}",
            logs(&dir)
        );
    }
    for r in report["fleet"]["robots"].as_array().unwrap() {
        assert_eq!(r["outcome"], "preempted", "{report}");
    }
}
