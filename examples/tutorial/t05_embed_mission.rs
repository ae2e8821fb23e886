//! Tutorial 5: embedding. Your program loads a mission file, gives the behaviours your
//! robot (here the scripted mock on a small map; a real program passes its own `Robot`, e.g.
//! `Ros2Robot::into_robot`) and runs the machine with the executor, as `roomtour run` does.
//!
//! `cargo run -p roomtour-missions --example t05_embed_mission`

#![cfg_attr(test, allow(clippy::unwrap_used))]

use std::path::Path;

use roomtour_adapters::mock::MockRobot;
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::states::MissionSettings;
use roomtour_core::Executor;
use roomtour_missions::mission::{catalog, load};
use roomtour_robot::Pose2D;

async fn run() -> Result<String, Box<dyn std::error::Error>> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let map = load_map(
        &repo.join("missions/tests/maps/three-rooms.yaml"),
        &LoadOptions::default(),
    )?;
    // Every goal of the mock succeeds at once; its detector sees nothing.
    let robot = MockRobot::at(map, Pose2D::new(0.5, 1.0, 0.0)).robot();
    let env = catalog::env_for(robot, MissionSettings::default());
    let file = repo.join("missions/inspect-rooms.yaml");
    // Every problem of the file at once, as FILE:LINE:COLUMN, before anything runs.
    let (_, mission) = load::load(&file, &catalog::standard(), &env, None)?;
    let finished = Executor::new(mission.root)
        .with_name(mission.name)
        .with_userdata(mission.userdata)
        .run()
        .await?;
    Ok(finished.outcome?.to_string())
}

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("inspect-rooms on the mock: {}", run().await?);
    Ok(())
}

#[tokio::test]
async fn the_mission_file_runs_on_the_mock() {
    assert_eq!(run().await.unwrap(), "succeeded");
}
