//! Tutorial 3: async states, the soft cancel and the hard stop. A leaf that waits returns
//! `preempted` when asked to stop; `cancel_state` lets its machine follow the leaf's
//! `preempted` transition (here: to a clean-up), `preempt` stops everything.
//!
//! `cargo run -p roomtour-core --example t03_cancel`

#![cfg_attr(test, allow(clippy::unwrap_used))]

use std::time::Duration;

use roomtour_core::{
    BuildError, Context, Executor, FnState, Outcome, State, StateError, StateMachine, async_trait,
};

/// Drives until it arrives (10 s) or is asked to stop.
struct Drive;

#[async_trait]
impl State for Drive {
    fn outcomes(&self) -> Vec<Outcome> {
        vec!["arrived".into()]
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_secs(10)) => Ok("arrived".into()),
            _ = ctx.preempted() => Ok(Outcome::PREEMPTED),
        }
    }
}

fn machine() -> Result<StateMachine, BuildError> {
    let dock = FnState::new(["done"], |_| Ok(Outcome::from("done")));
    StateMachine::builder("DELIVER")
        .outcomes(["delivered", "docked"])
        .add(
            "DRIVE",
            Drive,
            [("arrived", "delivered"), ("preempted", "DOCK")],
        )
        .add("DOCK", dock, [("done", "docked")])
        .build()
}

/// Runs the machine and stops it after a second, softly or hard.
async fn run(soft: bool) -> Result<Outcome, Box<dyn std::error::Error>> {
    let handle = Executor::new(machine()?).spawn()?;
    tokio::time::sleep(Duration::from_secs(1)).await;
    if soft {
        handle.cancel_state();
    } else {
        handle.preempt();
    }
    Ok(handle.await?.outcome?)
}

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("soft cancel: {}", run(true).await?);
    println!("hard stop:   {}", run(false).await?);
    Ok(())
}

#[tokio::test(start_paused = true)]
async fn a_soft_cancel_docks_and_a_hard_stop_does_not() {
    assert_eq!(run(true).await.unwrap(), "docked");
    assert_eq!(run(false).await.unwrap(), Outcome::PREEMPTED);
}
