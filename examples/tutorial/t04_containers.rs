//! Tutorial 4: containers nest inside machines. A fallback tries the front door, then the
//! back door; a retry tries the whole visit twice; the structure prints as Mermaid.
//!
//! `cargo run -p roomtour-core --example t04_containers`

#![cfg_attr(test, allow(clippy::unwrap_used))]

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

use roomtour_core::{
    Executor, Fallback, FnState, Outcome, Retry, Sequence, State, StateMachine, to_mermaid,
};

/// A door that opens from its `opens_on`-th try on.
fn door(opens_on: u32) -> Box<dyn State> {
    let tries = Arc::new(AtomicU32::new(0));
    Box::new(FnState::new(["succeeded", "aborted"], move |_| {
        let n = tries.fetch_add(1, Ordering::SeqCst) + 1;
        Ok(Outcome::from(if n >= opens_on {
            "succeeded"
        } else {
            "aborted"
        }))
    }))
}

async fn run() -> Result<Outcome, Box<dyn std::error::Error>> {
    let enter = Fallback::builder("ENTER")
        .or("FRONT_DOOR", door(u32::MAX))
        .or("BACK_DOOR", door(2))
        .build()?;
    let look = FnState::new(["succeeded"], |_| Ok(Outcome::from("succeeded")));
    let visit = Sequence::builder("VISIT")
        .then("ENTER", enter)
        .then("LOOK", look)
        .build()?;
    // Retry's child is called VISIT; the retry itself TWICE.
    let twice = Retry::builder("VISIT", visit, 2).named("TWICE").build()?;
    let machine = StateMachine::builder("HOUSE")
        .outcomes(["inside", "outside"])
        .add(
            "VISIT",
            twice,
            [("succeeded", "inside"), ("aborted", "outside")],
        )
        .build()?;
    let executor = Executor::new(machine);
    println!("{}", to_mermaid(&executor.structure()));
    Ok(executor.run().await?.outcome?)
}

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("outcome: {}", run().await?);
    Ok(())
}

#[tokio::test]
async fn the_back_door_opens_on_the_second_visit() {
    assert_eq!(run().await.unwrap(), "inside");
}
