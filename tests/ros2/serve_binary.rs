//! `roomtour serve --nav ros2` through the binary: RunMission goals sent by an rclpy client
//! (`tests/ros2/peers/mission_client.py`) to serve, which drives the fake Nav2 robot
//! (`tests/ros2/peers/nav2_robot.py`). Each test starts its own serve and peers in a namespace
//! of its own. These open DDS sockets, so they are ignored by plain `cargo test`;
//! `tests/ros2/run.sh` runs them with `--ignored` inside a private network namespace with only
//! loopback.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use support::{Peer, Running, env, nav2_robot, repo, scratch};

/// No goal here takes a minute.
const GOAL_LIMIT: Duration = Duration::from_secs(90);
/// action_msgs/GoalStatus codes.
const SUCCEEDED: u64 = 4;
const CANCELED: u64 = 5;
const ABORTED: u64 = 6;

/// `roomtour serve --nav ros2` in namespace `ns`, missions from the repository's `missions/`,
/// journals in `dir/journals`, its output in `dir/serve.log`.
fn serve(dir: &Path, ns: &str, extra: &[&str]) -> Running {
    let log = std::fs::File::create(dir.join("serve.log")).unwrap();
    Running(
        Command::new(env!("CARGO_BIN_EXE_roomtour"))
            .current_dir(repo())
            .args(["serve", "--nav", "ros2", "--missions", "missions"])
            .args([
                "--ros-namespace",
                ns,
                "--ros-domain",
                &env("ROOMTOUR_ROS_DOMAIN"),
            ])
            .arg("--journal-dir")
            .arg(dir.join("journals"))
            .args(extra)
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap(),
    )
}

fn serve_log(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("serve.log")).unwrap_or_default()
}

/// Sends one goal for `mission` (`@FILE` sends the file's text) with `extra` client options;
/// the client is ready once it found the server.
fn client(dir: &Path, name: &str, mission: &str, extra: &[&str], ns: &str) -> Peer {
    let mut args = vec![mission];
    args.extend_from_slice(extra);
    Peer::start(dir, name, "mission_client.py", &args, ns)
}

/// What the client printed of its goal.
struct Goal {
    accepted: bool,
    /// Feedback: (monotonic seconds, status document).
    feedback: Vec<(f64, Value)>,
    /// The result line's fields.
    result: Value,
}

/// Waits for the client's result (or rejection) and reads what it printed.
fn outcome(client: &mut Peer) -> Goal {
    let line = client.wait_for(&["RESULT", "REJECTED"], GOAL_LIMIT);
    let text = client.text();
    let feedback = feedback(&text);
    let result = match line.strip_prefix("RESULT ") {
        Some(j) => serde_json::from_str(j).unwrap(),
        None => Value::Null,
    };
    Goal {
        accepted: text.lines().any(|l| l == "ACCEPTED"),
        feedback,
        result,
    }
}

/// The feedback lines of a client's output: (monotonic seconds, status document).
fn feedback(text: &str) -> Vec<(f64, Value)> {
    text.lines()
        .filter_map(|l| l.strip_prefix("FEEDBACK "))
        .map(|j| {
            let v: Value = serde_json::from_str(j).unwrap();
            let doc = serde_json::from_str(v["status"].as_str().unwrap()).unwrap();
            (v["t"].as_f64().unwrap(), doc)
        })
        .collect()
}

fn goals_on(robot: &Peer) -> usize {
    robot
        .text()
        .lines()
        .filter(|l| l.starts_with("GOAL"))
        .count()
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn a_broken_mission_is_rejected_before_motion_and_a_good_one_runs_with_feedback() {
    let dir = scratch("serve-ok");
    let robot = nav2_robot(&dir, "/serving", &[]);
    let _serve = serve(&dir, "/serving", &[]);

    // A broken mission (an unknown behaviour) sent as text: rejected with its diagnostics.
    let broken = dir.join("broken.yaml");
    std::fs::write(
        &broken,
        "version: 1\nname: BROKEN\noutcomes: [done]\ninitial: GO\nstates:\n  GO:\n    behavior: Teleport\n    transitions: {succeeded: done}\n",
    )
    .unwrap();
    let at = format!("@{}", broken.display());
    let mut c = client(&dir, "broken", &at, &[], "/serving");
    let g = outcome(&mut c);
    assert!(g.accepted, "{}", c.text());
    assert_eq!(g.result["outcome"], "rejected", "{}", c.text());
    assert_eq!(g.result["status"], ABORTED, "{}", c.text());
    let reason = g.result["outcome_reason"].as_str().unwrap();
    assert!(
        reason.contains("goal-mission.yaml:7") && reason.contains("Teleport"),
        "diagnostics without file:line: {reason}"
    );
    assert_eq!(g.result["report"], "");
    assert_eq!(goals_on(&robot), 0, "the robot moved: {}", robot.text());

    // Bad parameters name their field.
    let mut c = client(
        &dir,
        "params",
        "inspect-rooms.yaml",
        &["--parameters", "{\"speed\": 3}"],
        "/serving",
    );
    let g = outcome(&mut c);
    assert_eq!(g.result["outcome"], "rejected", "{}", c.text());
    let reason = g.result["outcome_reason"].as_str().unwrap();
    assert!(reason.contains("parameters.speed"), "{reason}");
    // A path out of the missions folder is refused.
    let mut c = client(&dir, "escape", "../Cargo.toml", &[], "/serving");
    let g = outcome(&mut c);
    assert_eq!(g.result["outcome"], "rejected", "{}", c.text());
    assert!(
        g.result["outcome_reason"]
            .as_str()
            .unwrap()
            .contains("leaves the missions folder"),
        "{}",
        c.text()
    );
    assert_eq!(goals_on(&robot), 0, "the robot moved: {}", robot.text());

    // A good goal: succeeded, with the report, and feedback at least once a second.
    let mut c = client(
        &dir,
        "good",
        "inspect-rooms.yaml",
        &["--parameters", "seed: 3"],
        "/serving",
    );
    let g = outcome(&mut c);
    assert_eq!(
        g.result["status"],
        SUCCEEDED,
        "{}\n{}",
        c.text(),
        serve_log(&dir)
    );
    assert_eq!(g.result["outcome"], "succeeded");
    let report: Value = serde_json::from_str(g.result["report"].as_str().unwrap()).unwrap();
    assert_eq!(report["outcome"], "succeeded");
    assert_eq!(report["rooms"].as_array().unwrap().len(), 3, "{report}");
    assert!(goals_on(&robot) >= 6, "{}", robot.text());
    assert!(g.feedback.len() >= 3, "{} feedback", g.feedback.len());
    let gaps = g.feedback.windows(2).map(|w| w[1].0 - w[0].0);
    let widest = gaps.fold(0.0, f64::max);
    assert!(widest <= 1.0, "feedback {widest:.2} s apart");
    assert!(
        g.feedback.iter().any(|(_, d)| d["phase"] == "running"),
        "no running status in the feedback"
    );
    let (_, last) = g.feedback.last().unwrap();
    assert_eq!(last["outcome"], "succeeded", "{last}");
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn a_second_goal_is_rejected_and_a_cancel_preempts_the_robot() {
    let dir = scratch("serve-cancel");
    // Slow goals (3 s each), so the second goal and the cancel land while one runs.
    let robot = nav2_robot(&dir, "/busy", &["--step-s", "1.0"]);
    let _serve = serve(&dir, "/busy", &[]);
    let mut first = client(&dir, "first", "inspect-rooms.yaml", &[], "/busy");
    first.wait_for(&["ACCEPTED"], GOAL_LIMIT);
    wait_until(|| robot.text().contains("GOAL 1 "), &robot);

    let mut second = client(&dir, "second", "inspect-rooms.yaml", &[], "/busy");
    let g = outcome(&mut second);
    assert!(!g.accepted, "{}", second.text());
    assert!(second.text().lines().any(|l| l == "REJECTED"));
    assert!(
        serve_log(&dir).contains("rejected: a mission is running"),
        "{}",
        serve_log(&dir)
    );

    wait_until(|| robot.text().contains("GOAL 2 "), &robot);
    first.send("cancel");
    let g = outcome(&mut first);
    assert!(first.text().contains("CANCEL accepted"), "{}", first.text());
    assert_eq!(
        g.result["status"],
        CANCELED,
        "{}\n{}",
        first.text(),
        serve_log(&dir)
    );
    assert_eq!(g.result["outcome"], "preempted");
    let report: Value = serde_json::from_str(g.result["report"].as_str().unwrap()).unwrap();
    assert_eq!(report["outcome"], "preempted");
    let log = robot.text();
    assert!(
        log.contains("CANCELED"),
        "the Nav2 goal was not canceled: {log}"
    );
    assert!(!log.contains("GOAL 3 "), "a goal after the cancel: {log}");
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn a_missing_robot_fails_the_goal_and_serve_takes_the_next() {
    let dir = scratch("serve-none");
    let _serve = serve(&dir, "/noone", &["--ros-timeout", "2"]);
    for name in ["one", "two"] {
        let mut c = client(&dir, name, "inspect-rooms.yaml", &[], "/noone");
        let g = outcome(&mut c);
        assert!(g.accepted, "{}", c.text());
        assert_eq!(g.result["outcome"], "failed", "{}", c.text());
        assert_eq!(g.result["status"], ABORTED);
        let reason = g.result["outcome_reason"].as_str().unwrap();
        assert!(
            reason.contains("no /noone/navigate_to_pose action server after 2 s"),
            "{reason}"
        );
    }
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn a_goal_resumes_the_run_a_killed_serve_left() {
    let dir = scratch("serve-resume");
    let robot = nav2_robot(&dir, "/resume", &["--step-s", "0.3"]);
    // Nothing ran yet: nothing to resume.
    let mut serving = serve(&dir, "/resume", &[]);
    let mut c = client(
        &dir,
        "nothing",
        "inspect-rooms.yaml",
        &["--resume"],
        "/resume",
    );
    let g = outcome(&mut c);
    assert_eq!(g.result["outcome"], "rejected", "{}", c.text());
    assert!(
        g.result["outcome_reason"]
            .as_str()
            .unwrap()
            .contains("nothing to resume"),
        "{}",
        c.text()
    );

    // A run killed (SIGKILL) after its first room.
    let mut first = client(&dir, "first", "inspect-rooms.yaml", &[], "/resume");
    first.wait_for(&["ACCEPTED"], GOAL_LIMIT);
    let start = Instant::now();
    while !feedback(&first.text())
        .iter()
        .any(|(_, d)| d["progress"]["rooms_done"] == 1)
    {
        assert!(
            start.elapsed() < GOAL_LIMIT,
            "no room done: {}",
            first.text()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    serving.0.kill().unwrap();
    serving.0.wait().unwrap();
    let goals_before = goals_on(&robot);

    let _serve = serve(&dir, "/resume", &[]);
    let mut again = client(
        &dir,
        "again",
        "inspect-rooms.yaml",
        &["--resume"],
        "/resume",
    );
    let g = outcome(&mut again);
    assert_eq!(
        g.result["status"],
        SUCCEEDED,
        "{}\n{}",
        again.text(),
        serve_log(&dir)
    );
    let report: Value = serde_json::from_str(g.result["report"].as_str().unwrap()).unwrap();
    let rooms = report["rooms"].as_array().unwrap();
    assert_eq!(rooms.len(), 3, "{report}");
    assert!(rooms.iter().all(|r| r["status"] == "inspected"), "{report}");
    // The resumed run starts from the journal: the room the killed run finished is done from
    // the first status that lists the rooms.
    assert!(
        serve_log(&dir).contains("resuming from "),
        "{}",
        serve_log(&dir)
    );
    let listed = g
        .feedback
        .iter()
        .map(|(_, d)| &d["progress"])
        .find(|p| p["rooms_total"] == 3)
        .unwrap();
    assert!(listed["rooms_done"].as_u64().unwrap() >= 1, "{listed}");
    assert!(goals_on(&robot) > goals_before, "{}", robot.text());

    // The run ended: a second resume has nothing to go on from.
    let mut c = client(&dir, "done", "inspect-rooms.yaml", &["--resume"], "/resume");
    let g = outcome(&mut c);
    assert_eq!(g.result["outcome"], "rejected", "{}", c.text());
    assert!(
        g.result["outcome_reason"]
            .as_str()
            .unwrap()
            .contains("ended (outcome succeeded)"),
        "{}",
        c.text()
    );
}

fn wait_until(mut done: impl FnMut() -> bool, robot: &Peer) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < GOAL_LIMIT, "{}", robot.text());
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn clean_building_runs_as_a_goal_with_the_tool_and_clean_feedback() {
    let dir = scratch("serve-clean");
    // Cleaning takes 1 s per spot, with progress feedback every 0.1 s.
    let robot = nav2_robot(&dir, "/servclean", &["--tools", "--clean-s", "1"]);
    let _serve = serve(
        &dir,
        "/servclean",
        &[
            "--ros-detection",
            "dirt=roomtour/detections/dirt",
            "--ros-detection",
            "marker/wagon=roomtour/detections/wagon",
        ],
    );
    let mut c = client(&dir, "clean", "clean-building.yaml", &[], "/servclean");
    let g = outcome(&mut c);
    assert_eq!(
        g.result["status"],
        SUCCEEDED,
        "{}\n{}\n{}",
        c.text(),
        serve_log(&dir),
        robot.text()
    );
    let report: Value = serde_json::from_str(g.result["report"].as_str().unwrap()).unwrap();
    let dirt = report["dirt"].as_array().unwrap();
    assert!(!dirt.is_empty(), "{report}");
    assert!(dirt.iter().all(|d| d["status"] == "cleaned"), "{report}");
    // The robot's tool and clean feedback is in the status documents.
    let actions: Vec<&Value> = g
        .feedback
        .iter()
        .map(|(_, d)| &d["robot_action"])
        .filter(|a| !a.is_null())
        .collect();
    assert!(
        actions
            .iter()
            .any(|a| a["action"] == "change_tool" && a["phase"].is_string()),
        "no tool change feedback: {actions:?}"
    );
    assert!(
        actions
            .iter()
            .any(|a| a["action"] == "clean" && a["progress"].as_f64().is_some_and(|p| p > 0.0)),
        "no cleaning progress: {actions:?}"
    );
}

#[test]
#[ignore = "needs the rclpy peers: run tests/ros2/run.sh"]
fn ctrl_c_stops_the_running_mission_answers_the_goal_and_exits() {
    let dir = scratch("serve-ctrl-c");
    let robot = nav2_robot(&dir, "/serve_int", &["--step-s", "1.0"]);
    let mut serving = serve(&dir, "/serve_int", &[]);
    let mut c = client(&dir, "goal", "inspect-rooms.yaml", &[], "/serve_int");
    c.wait_for(&["ACCEPTED"], GOAL_LIMIT);
    wait_until(|| robot.text().contains("GOAL 1 "), &robot);
    let kill = Command::new("kill")
        .args(["-INT", &serving.0.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let g = outcome(&mut c);
    assert_eq!(
        g.result["status"],
        ABORTED,
        "{}\n{}",
        c.text(),
        serve_log(&dir)
    );
    assert_eq!(g.result["outcome"], "preempted", "{}", c.text());
    let signalled = Instant::now();
    let status = loop {
        if let Some(s) = serving.0.try_wait().unwrap() {
            break s;
        }
        assert!(
            signalled.elapsed() < Duration::from_secs(20),
            "serve did not exit after Ctrl-C: {}",
            serve_log(&dir)
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(status.code(), Some(0), "{}", serve_log(&dir));
    assert!(robot.text().contains("CANCELED"), "{}", robot.text());
}
