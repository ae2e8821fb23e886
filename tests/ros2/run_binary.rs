//! `roomtour run --nav ros2` through the binary, against a fake Nav2 robot in rclpy
//! (`tests/ros2/peers/nav2_robot.py`: map, AMCL pose, navigate_to_pose, dirt detections) and an
//! rclpy listener on `roomtour/status`. Each test starts its own peers in a namespace of its
//! own. These open DDS sockets, so they are ignored by plain `cargo test`; `tests/ros2/run.sh`
//! runs them with `--ignored` inside a private network namespace with only loopback.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn env(name: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| panic!("{name} is not set: run tests/ros2/run.sh"))
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roomtour-ros2run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An rclpy peer, killed when dropped.
struct Peer {
    child: Child,
    log: PathBuf,
}

impl Peer {
    /// Starts `script ARGS --ros-args -r __ns:=NS` and waits for its READY line.
    fn start(dir: &Path, name: &str, script: &str, args: &[&str], ns: &str) -> Peer {
        let log = dir.join(format!("{name}.log"));
        let out = std::fs::File::create(&log).unwrap();
        let child = Command::new(env("ROOMTOUR_ROS_PY"))
            .arg(Path::new(&env("ROOMTOUR_ROS_PEERS")).join(script))
            .args(args)
            .args(["--ros-args", "-r", &format!("__ns:={ns}")])
            .env("ROS_DOMAIN_ID", env("ROOMTOUR_ROS_DOMAIN"))
            .current_dir(repo())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap();
        let mut peer = Peer { child, log };
        let start = Instant::now();
        while !peer.text().lines().any(|l| l.starts_with("READY")) {
            assert!(
                peer.child.try_wait().unwrap().is_none(),
                "{name} died: {}",
                peer.text()
            );
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "{name} not ready"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        peer
    }

    fn text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A started roomtour, killed if the test fails before it ends.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `roomtour run MISSION --nav ros2` in namespace `ns` on the test's ROS domain.
fn roomtour_ros2(mission: &str, ns: &str) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_roomtour"));
    cmd.current_dir(repo())
        .args(["run", mission, "--nav", "ros2", "--ros-namespace", ns])
        .args(["--ros-domain", &env("ROOMTOUR_ROS_DOMAIN")])
        .stdin(Stdio::null());
    cmd
}

/// No run here takes a minute; a hung one fails the test instead of the whole CI run.
const RUN_LIMIT: Duration = Duration::from_secs(120);

/// Runs `roomtour_ros2(mission, ns)` plus `extra` to its end, killed after [`RUN_LIMIT`].
fn run(mission: &str, ns: &str, extra: &[&str]) -> (Output, Duration) {
    let started = Instant::now();
    let mut child = roomtour_ros2(mission, ns)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drained on threads so a full pipe cannot stall roomtour.
    let drain = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = r.read_to_end(&mut buf);
            buf
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let (status, hung) = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break (s, false);
        }
        if started.elapsed() > RUN_LIMIT {
            let _ = child.kill();
            break (child.wait().unwrap(), true);
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    };
    assert!(
        !hung,
        "roomtour still running after {RUN_LIMIT:?}: killed\n{}",
        text(&out)
    );
    (out, started.elapsed())
}

/// The rclpy Nav2 robot on the shipped three-room map in namespace `ns`, with `extra` options.
fn nav2_robot(dir: &Path, ns: &str, extra: &[&str]) -> Peer {
    let map = repo().join("tests/ros2/maps/three-rooms.yaml");
    let mut args = vec![map.to_str().unwrap()];
    args.extend_from_slice(extra);
    Peer::start(dir, "robot", "nav2_robot.py", &args, ns)
}

/// Sends roomtour a Ctrl-C (SIGINT) and waits up to 15 s for it to end: its exit status.
fn ctrl_c(child: &mut Child) -> ExitStatus {
    let signalled = Instant::now();
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(
            signalled.elapsed() < Duration::from_secs(15),
            "roomtour did not stop after Ctrl-C"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The status documents the listener recorded (one JSON document per line).
fn statuses(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The listener writes asynchronously: wait until the final status arrived.
fn final_status(path: &Path) -> Vec<Value> {
    let start = Instant::now();
    loop {
        let docs = statuses(path);
        let done = docs
            .last()
            .is_some_and(|d| d["phase"] == "finished" || d["phase"] == "failed");
        if done || start.elapsed() > Duration::from_secs(5) {
            return docs;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn inspect_rooms_runs_on_a_nav2_robot_and_publishes_its_status() {
    let dir = scratch("inspect");
    let robot = nav2_robot(&dir, "/tour", &[]);
    let status_file = dir.join("status.jsonl");
    let _listener = Peer::start(
        &dir,
        "status",
        "status_listener.py",
        &[status_file.to_str().unwrap()],
        "/tour",
    );
    let (report, trace, journal) = (
        dir.join("report.json"),
        dir.join("trace.jsonl"),
        dir.join("journal"),
    );
    let (out, took) = run(
        "missions/inspect-rooms.yaml",
        "/tour",
        &[
            "--report",
            report.to_str().unwrap(),
            "--trace",
            trace.to_str().unwrap(),
            "--journal",
            journal.to_str().unwrap(),
            "--picture",
            dir.join("tour.png").to_str().unwrap(),
            "--viewer",
            "127.0.0.1:0",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}\n{}",
        text(&out),
        robot.text()
    );
    eprintln!("mission took {took:?}");

    // The report: the three rooms inspected, goals reached, dirt seen; no simulator figures.
    let r = json(&report);
    assert_eq!(r["outcome"], "succeeded");
    let rooms = r["rooms"].as_array().unwrap();
    assert_eq!(rooms.len(), 3, "{r}");
    for room in rooms {
        assert_eq!(room["status"], "inspected", "{r}");
        assert!(room["poses_reached"].as_u64().unwrap() >= 1, "{r}");
    }
    assert!(r["sim"].is_null(), "{r}");
    let dirt = r["dirt"].as_array().unwrap();
    assert!(
        (1..=3).contains(&dirt.len()),
        "the robot sees three spots: {r}"
    );
    let goals = robot
        .text()
        .lines()
        .filter(|l| l.starts_with("GOAL"))
        .count();
    assert!(goals >= 6, "{goals} goals reached the fake Nav2");

    // Trace, journal and progress lines as with the simulator.
    let trace = std::fs::read_to_string(&trace).unwrap();
    assert!(trace.lines().count() > 20);
    assert!(trace.contains("\"goal\""), "trace without goals");
    assert!(std::fs::read_dir(&journal).unwrap().count() >= 1);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("rooms done: 3/3"), "{}", text(&out));
    assert!(
        stderr.contains("viewer: http://127.0.0.1:"),
        "{}",
        text(&out)
    );

    // The status topic: the mission's active state and progress while it ran, then the end.
    let docs = final_status(&status_file);
    assert!(docs.len() >= 3, "only {} status documents", docs.len());
    let inspecting = docs.iter().find(|d| {
        d["phase"] == "running"
            && d["active_state"]
                .as_str()
                .is_some_and(|s| s.starts_with("INSPECT_ROOMS/ROOMS/"))
    });
    assert!(inspecting.is_some(), "no running status inside ROOMS");
    assert!(
        docs.iter()
            .any(|d| d["progress"]["rooms_total"] == 3 && d["progress"]["rooms_done"] == 1),
        "no status with progress 1/3"
    );
    assert!(docs.iter().any(|d| d["robot"].is_object()), "no robot pose");
    let last = docs.last().unwrap();
    assert_eq!(last["phase"], "finished", "{last}");
    assert_eq!(last["outcome"], "succeeded", "{last}");
    assert_eq!(last["progress"]["rooms_done"], 3, "{last}");
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn aborted_goals_are_retried_and_an_unreachable_room_is_listed() {
    // Every third goal aborts (the behaviours try again), and every goal in the right-hand
    // room (x > 5.9 m) aborts: that room ends unreachable, the mission still succeeds.
    let dir = scratch("abort");
    let robot = nav2_robot(
        &dir,
        "/aborting",
        &["--abort-every", "3", "--abort-beyond-x", "5.9"],
    );
    let report = dir.join("report.json");
    let (out, _) = run(
        "missions/inspect-rooms.yaml",
        "/aborting",
        &["--report", report.to_str().unwrap(), "-q"],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}\n{}",
        text(&out),
        robot.text()
    );
    let log = robot.text();
    let aborted = log.lines().filter(|l| *l == "ABORT").count();
    assert!(
        aborted >= 6,
        "centre + 5 random locations of the far room: {log}"
    );
    let r = json(&report);
    assert_eq!(r["outcome"], "succeeded");
    let rooms = r["rooms"].as_array().unwrap();
    assert_eq!(rooms.len(), 3, "{r}");
    let unreachable: Vec<&Value> = rooms
        .iter()
        .filter(|x| x["status"] == "unreachable")
        .collect();
    assert_eq!(unreachable.len(), 1, "{r}");
    assert_eq!(unreachable[0]["poses_reached"], 0, "{r}");
    let inspected = rooms.iter().filter(|x| x["status"] == "inspected").count();
    assert_eq!(inspected, 2, "{r}");
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("unreachable: "),
        "{}",
        text(&out)
    );
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn a_nav2_server_that_dies_mid_mission_fails_it_in_bounded_time() {
    let dir = scratch("dies");
    let robot = nav2_robot(&dir, "/dying", &["--die-after", "3"]);
    let report = dir.join("report.json");
    let (out, took) = run(
        "missions/inspect-rooms.yaml",
        "/dying",
        &["--report", report.to_str().unwrap(), "--ros-timeout", "6"],
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}\n{}",
        text(&out),
        robot.text()
    );
    assert!(
        robot.text().contains("DIE"),
        "{}\n{}",
        text(&out),
        robot.text()
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("Nav2 (ROS domain") && stderr.contains("navigation server lost"),
        "{}",
        text(&out)
    );
    assert!(took < Duration::from_secs(30), "took {took:?}");
    assert_eq!(json(&report)["outcome"], "failed");
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn ctrl_c_cancels_the_running_nav2_goal_and_ends_the_mission() {
    let dir = scratch("ctrl-c");
    // Slow goals (3 s each), so the Ctrl-C lands while one runs.
    let robot = nav2_robot(&dir, "/stopping", &["--step-s", "1.0"]);
    let report = dir.join("report.json");
    let mut child = Running(
        roomtour_ros2("missions/inspect-rooms.yaml", "/stopping")
            .args(["--report", report.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.join("roomtour.err")).unwrap())
            .spawn()
            .unwrap(),
    );
    let child = &mut child.0;
    let start = Instant::now();
    while !robot.text().contains("GOAL 2 ") {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "{}",
            robot.text()
        );
        assert!(child.try_wait().unwrap().is_none(), "roomtour ended early");
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = ctrl_c(child);
    let err = std::fs::read_to_string(dir.join("roomtour.err")).unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("Ctrl-C: cancelling the active state"), "{err}");
    let log = robot.text();
    assert!(log.contains("CANCELED"), "the goal was not canceled: {log}");
    assert!(!log.contains("GOAL 3 "), "a goal after Ctrl-C: {log}");
    assert_eq!(json(&report)["outcome"], "preempted", "{err}");
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn no_robot_fails_with_a_clear_error_in_bounded_time() {
    // Only the Nav2 server and the pose are missing (the map comes from --map).
    let (out, took) = run(
        "missions/inspect-rooms.yaml",
        "/nobody",
        &[
            "--map",
            "tests/ros2/maps/three-rooms.yaml",
            "--ros-timeout",
            "2",
        ],
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    for needle in [
        "the robot is not ready",
        "no /nobody/navigate_to_pose action server after 2 s",
        "nothing on /nobody/amcl_pose after 2 s",
    ] {
        assert!(
            stderr.contains(needle),
            "{needle:?} missing: {}",
            text(&out)
        );
    }
    assert!(
        !stderr.contains("/nobody/map"),
        "--map replaces /map: {}",
        text(&out)
    );
    assert!(took < Duration::from_secs(10), "took {took:?}");
}

/// The dirt spots of nav2_robot.py (its `DIRT`).
const ROBOT_DIRT: [(f64, f64); 3] = [(1.0, 1.0), (4.0, 3.5), (7.0, 1.0)];

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn clean_building_cleans_every_spot_the_robot_reports() {
    let dir = scratch("clean");
    let robot = nav2_robot(&dir, "/cleaning", &["--tools"]);
    let report = dir.join("report.json");
    let (out, took) = run(
        "missions/clean-building.yaml",
        "/cleaning",
        &[
            "--report",
            report.to_str().unwrap(),
            "-q",
            "--ros-detection",
            "dirt=roomtour/detections/dirt",
            "--ros-detection",
            "marker/wagon=roomtour/detections/wagon",
        ],
    );
    let log = robot.text();
    assert_eq!(out.status.code(), Some(0), "{}\n{log}", text(&out));
    eprintln!("mission took {took:?}");
    let r = json(&report);
    assert_eq!(r["outcome"], "succeeded", "{r}");
    // Every spot the robot reported is in the report, cleaned (and verified: the robot
    // does not see it any more), at the robot's position for it.
    let dirt = r["dirt"].as_array().unwrap();
    assert!(!dirt.is_empty(), "no dirt found: {r}\n{log}");
    for d in dirt {
        assert_eq!(d["status"], "cleaned", "{r}\n{log}");
        let (x, y) = (d["x"].as_f64().unwrap(), d["y"].as_f64().unwrap());
        assert!(
            ROBOT_DIRT
                .iter()
                .any(|(tx, ty)| (tx - x).hypot(ty - y) < 0.05),
            "({x}, {y}) is none of the robot's spots: {r}"
        );
    }
    // The tool was changed at the wagon, and each spot was removed by one Clean goal.
    assert!(log.lines().any(|l| l.starts_with("TOOL vacuum ")), "{log}");
    let removed: usize = log
        .lines()
        .filter_map(|l| l.strip_prefix("CLEAN ")?.split(" removed ").nth(1))
        .map(|n| n.parse::<usize>().unwrap())
        .sum();
    assert_eq!(removed, dirt.len(), "{log}");
    assert!(!log.contains("refused"), "{log}");
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn clean_building_without_tool_servers_names_the_missing_actions() {
    let dir = scratch("no-tools");
    let robot = nav2_robot(&dir, "/notools", &[]);
    let (out, took) = run(
        "missions/clean-building.yaml",
        "/notools",
        &["--ros-timeout", "2"],
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    for needle in [
        "the robot is not ready",
        "tool changer: no /notools/change_tool action server (roomtour_interfaces/action/ChangeTool) after 2 s, needed by CLEAN_BUILDING/CHANGE_TOOL",
        "cleaner: no /notools/clean action server (roomtour_interfaces/action/Clean) after 2 s, needed by CLEAN_BUILDING/CLEAN_DIRT/CLEAN",
    ] {
        assert!(
            stderr.contains(needle),
            "{needle:?} missing: {}",
            text(&out)
        );
    }
    // Nav2, the map and the pose were there: only the tools are named.
    assert!(!stderr.contains("Nav2:"), "{}", text(&out));
    assert!(took < Duration::from_secs(10), "took {took:?}");
    assert!(
        !robot.text().contains("GOAL"),
        "the robot moved: {}",
        robot.text()
    );
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn ctrl_c_while_cleaning_cancels_the_clean_goal_on_the_robot() {
    let dir = scratch("clean-ctrl-c");
    // Cleaning takes 5 s, so the Ctrl-C lands while the first Clean goal runs.
    let robot = nav2_robot(&dir, "/stopclean", &["--tools", "--clean-s", "5"]);
    let report = dir.join("report.json");
    let mut child = Running(
        roomtour_ros2("missions/clean-building.yaml", "/stopclean")
            .args(["--report", report.to_str().unwrap()])
            .args(["--ros-detection", "dirt=roomtour/detections/dirt"])
            .args(["--ros-detection", "marker/wagon=roomtour/detections/wagon"])
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.join("roomtour.err")).unwrap())
            .spawn()
            .unwrap(),
    );
    let child = &mut child.0;
    let start = Instant::now();
    while !robot.text().lines().any(|l| l.starts_with("CLEAN ")) {
        assert!(
            start.elapsed() < RUN_LIMIT,
            "no Clean goal: {}",
            robot.text()
        );
        assert!(child.try_wait().unwrap().is_none(), "roomtour ended early");
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = ctrl_c(child);
    let err = std::fs::read_to_string(dir.join("roomtour.err")).unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    let log = robot.text();
    let after_clean = &log[log.find("CLEAN ").unwrap()..];
    assert!(
        after_clean.contains("CANCELED"),
        "the Clean goal was not canceled: {log}"
    );
    assert!(
        !after_clean.lines().any(|l| l == "SUCCEED" || l == "ABORT"),
        "a goal ran after Ctrl-C: {log}"
    );
    assert_eq!(json(&report)["outcome"], "preempted", "{err}");
}
