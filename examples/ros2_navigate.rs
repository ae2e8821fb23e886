//! Sends one goal to Nav2's `navigate_to_pose` and prints the feedback and the end.
//!
//! ```sh
//! cargo run -p roomtour-adapters --example ros2_navigate -- 2.0 1.0 0.5 [--domain 0] [--action navigate_to_pose]
//! ```
//! (x, y in metres and yaw in radians, in the map frame.)

use std::process::ExitCode;

use roomtour_adapters::ros2::{Ros2Config, Ros2Robot};
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::Pose2D;
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

fn parse_args() -> Result<(Pose2D, Ros2Config), String> {
    let usage = "usage: ros2_navigate X Y YAW [--domain N] [--action NAME]";
    let mut config = Ros2Config {
        node_name: "roomtour_navigate".into(),
        ..Ros2Config::default()
    };
    let mut numbers = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--domain" => {
                let v = args.next().ok_or(usage)?;
                config.domain_id = v
                    .parse()
                    .map_err(|_| format!("--domain {v:?}: not 0..=232"))?;
            }
            "--action" => config.topics.navigate_to_pose = args.next().ok_or(usage)?,
            n => numbers.push(
                n.parse::<f64>()
                    .map_err(|_| format!("{n:?} is not a number; {usage}"))?,
            ),
        }
    }
    match numbers[..] {
        [x, y, yaw] => Ok((Pose2D::new(x, y, yaw), config)),
        _ => Err(usage.into()),
    }
}

#[tokio::main]
async fn main() -> ExitCode {
    let (goal, config) = match parse_args() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let robot = match Ros2Robot::connect(&config) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (tx, mut rx) = mpsc::channel(64);
    let printer = tokio::spawn(async move {
        while let Some(f) = rx.recv().await {
            let f: roomtour_robot::NavFeedback = f;
            println!(
                "feedback: at ({:.2}, {:.2}, yaw {:.2}), {:.2} m to go, eta {:.1} s",
                f.pose.x, f.pose.y, f.pose.yaw, f.distance_remaining, f.eta_s
            );
        }
    });
    // Ctrl-C cancels the goal on the server.
    let cancel = CancellationToken::new();
    let on_ctrl_c = cancel.clone();
    tokio::spawn(async move {
        if tokio::signal::ctrl_c().await.is_ok() {
            on_ctrl_c.cancel();
        }
    });
    println!(
        "goal ({:.2}, {:.2}, yaw {:.2}) -> {} on domain {}",
        goal.x, goal.y, goal.yaw, config.topics.navigate_to_pose, config.domain_id
    );
    let end = robot
        .navigator
        .run(goal, FeedbackSender::new(tx), cancel)
        .await;
    let _ = printer.await;
    match end {
        ActionEnd::Succeeded(p) => {
            println!("succeeded at ({:.2}, {:.2}, yaw {:.2})", p.x, p.y, p.yaw);
            ExitCode::SUCCESS
        }
        ActionEnd::Aborted(e) => {
            println!("aborted: {e}");
            ExitCode::FAILURE
        }
        ActionEnd::Canceled => {
            println!("canceled");
            ExitCode::FAILURE
        }
    }
}
