//! `roomtour run --nav ros2` input checks that come before any DDS socket opens (so they run
//! in plain `cargo test`): simulator options and bad ROS options, for navigation and cleaning
//! missions alike. The runs against a robot (cleaning ones too) are in tests/ros2/run_binary.rs.

use crate::{roomtour, text};

fn run_ros2(args: &[&str]) -> std::process::Output {
    roomtour()
        .args(["run"])
        .args(args)
        .args(["--nav", "ros2", "--ros-timeout", "1"])
        .output()
        .unwrap()
}

#[test]
fn simulator_and_bad_ros_options_are_input_errors() {
    for (args, needle) in [
        (
            &["missions/inspect-rooms.yaml", "--dirt", "3"][..],
            "--dirt only apply to the simulator",
        ),
        (
            &["missions/clean-building.yaml", "--dirt", "3"][..],
            "--dirt only apply to the simulator",
        ),
        (
            &["missions/inspect-rooms.yaml", "--speed", "10"][..],
            "--speed only apply to the simulator",
        ),
        (
            &["missions/inspect-rooms.yaml", "--ros-detection", "dirt"][..],
            "expected LABEL=TOPIC",
        ),
        (
            &["missions/inspect-rooms.yaml", "--ros-domain", "999"][..],
            "--ros-domain 999",
        ),
    ] {
        let out = run_ros2(args);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out));
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(needle),
            "{needle:?}: {}",
            text(&out)
        );
    }
}
