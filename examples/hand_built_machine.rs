//! A cleaning mission built by hand with the executor: for each room, drive there (an action
//! with feedback and a timeout), then clean it (retried once if it fails), while a battery
//! monitor runs alongside and ends the mission early when the battery runs low.
//!
//! Run: `cargo run -p roomtour-robot --example hand_built_machine`. It prints the machine as
//! Mermaid, then the run's events as JSON lines, then the outcome and the final userdata.

use std::sync::Arc;
use std::time::Duration;

use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_core::{
    ActionState, CancellationToken, Concurrence, Context, Executor, FnState, ForEach,
    JsonLinesWriter, Key, Outcome, Retry, Rule, Sequence, State, StateError, StateMachine,
    Userdata, async_trait, to_mermaid,
};
use roomtour_robot::Pose2D;

const ROOMS: Key<Vec<Pose2D>> = Key::new("rooms");
const ROOM: Key<Pose2D> = Key::new("room");
const ROBOT_AT: Key<Pose2D> = Key::new("robot_at");
const CLEANED: Key<u32> = Key::new("cleaned");

/// Drives in a straight line at 1 m/s, reporting its position every 20 ms (5x faster than life).
struct Drive;

#[derive(Debug, Clone, thiserror::Error)]
#[error("drive failed")]
struct DriveError;

#[async_trait]
impl Action for Drive {
    type Goal = Pose2D;
    type Feedback = Pose2D;
    type Output = Pose2D;
    type Error = DriveError;

    async fn run(
        &self,
        goal: Pose2D,
        feedback: FeedbackSender<Pose2D>,
        cancel: CancellationToken,
    ) -> ActionEnd<Pose2D, DriveError> {
        let steps = (goal.distance(&Pose2D::default()) * 10.0).ceil().max(1.0) as u32;
        for i in 1..=steps {
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_millis(20)) => {}
                _ = cancel.cancelled() => return ActionEnd::Canceled,
            }
            let f = f64::from(i) / f64::from(steps);
            feedback.send(Pose2D::new(goal.x * f, goal.y * f, goal.yaw));
        }
        ActionEnd::Succeeded(goal)
    }
}

/// Cleans the room; the first try in a room beyond x = 2 m fails (a stuck brush).
struct Clean {
    brush_stuck_once: bool,
}

#[async_trait]
impl State for Clean {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }
    fn input_keys(&self) -> Vec<roomtour_core::KeySpec> {
        vec![ROOM.spec()]
    }
    fn output_keys(&self) -> Vec<roomtour_core::KeySpec> {
        vec![CLEANED.spec()]
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let room = ctx.get(&ROOM)?;
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_millis(300)) => {}
            _ = ctx.preempted() => return Ok(Outcome::PREEMPTED),
        }
        if room.x > 2.0 && !self.brush_stuck_once {
            self.brush_stuck_once = true;
            return Ok(Outcome::ABORTED);
        }
        let done = if ctx.contains(CLEANED.name())? {
            ctx.get(&CLEANED)?
        } else {
            0
        };
        ctx.set(&CLEANED, done + 1)?;
        Ok(Outcome::SUCCEEDED)
    }
}

/// Ends with `low` after `seconds` of (simulated) battery life.
struct Battery {
    seconds: u64,
}

#[async_trait]
impl State for Battery {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::from("low")]
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_secs(self.seconds)) => Ok(Outcome::from("low")),
            _ = ctx.preempted() => Ok(Outcome::PREEMPTED),
        }
    }
}

fn mission() -> Result<StateMachine, roomtour_core::BuildError> {
    let drive = ActionState::with_goal_key(Arc::new(Drive), ROOM)
        .feedback_to(ROBOT_AT)
        .timeout(Duration::from_secs(30));
    let clean = Clean {
        brush_stuck_once: false,
    };
    let clean = Retry::builder("CLEAN", clean, 2).build()?;
    let visit = Sequence::builder("VISIT")
        .then("GO_TO_ROOM", drive)
        .then("CLEAN_ROOM", clean)
        .build()?;
    let rooms = ForEach::builder("ROOMS", ROOMS, ROOM, "VISIT", visit)
        .exhausted("all_clean")
        .build()?;
    let work = Concurrence::builder("WORK")
        .outcomes(["done", "battery_low", "failed"])
        .default_outcome("failed")
        .add("ROOMS", rooms)
        .add("BATTERY", Battery { seconds: 60 })
        .outcome_map("done", Rule::any([("ROOMS", "all_clean")]))
        .outcome_map("battery_low", Rule::any([("BATTERY", "low")]))
        .build()?;
    StateMachine::builder("CLEAN_BUILDING")
        .outcomes(["finished", "aborted"])
        .add(
            "CHECK_ROOMS",
            FnState::new(["some", "none"], |ctx| {
                let rooms = ctx.get(&ROOMS)?;
                Ok(Outcome::from(if rooms.is_empty() {
                    "none"
                } else {
                    "some"
                }))
            })
            .input(&ROOMS),
            [("some", "WORK"), ("none", "finished")],
        )
        .add(
            "WORK",
            work,
            [
                ("done", "finished"),
                ("battery_low", "aborted"),
                ("failed", "aborted"),
            ],
        )
        .build()
}

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rooms = vec![
        Pose2D::new(1.0, 0.5, 0.0),
        Pose2D::new(3.0, 1.0, 0.0),
        Pose2D::new(1.5, 2.5, 1.57),
    ];
    let exec = Executor::new(mission()?).with_userdata(Userdata::new().with(&ROOMS, rooms));
    println!("{}", to_mermaid(&exec.structure()));
    let mut events = exec.events();
    let journal = tokio::spawn(async move {
        let mut out = JsonLinesWriter::new(std::io::stdout());
        out.write_all(&mut events).await
    });
    let finished = exec.spawn()?.await?;
    journal.await??;
    println!("outcome: {}", finished.outcome?);
    println!(
        "userdata: {}",
        serde_json::Value::Object(finished.userdata.to_json())
    );
    Ok(())
}
