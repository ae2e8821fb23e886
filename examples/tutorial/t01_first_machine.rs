//! Tutorial 1: the first machine. Two states and their transitions; the executor runs it.
//!
//! `cargo run -p roomtour-core --example t01_first_machine`

#![cfg_attr(test, allow(clippy::unwrap_used))]

use roomtour_core::{Executor, FnState, Outcome, StateMachine};

async fn run() -> Result<Outcome, Box<dyn std::error::Error>> {
    // A state declares its outcomes; every outcome needs a transition (checked at build).
    let greet = FnState::new(["done"], |_ctx| {
        println!("hello from GREET");
        Ok(Outcome::from("done"))
    });
    let wave = FnState::new(["done"], |_ctx| {
        println!("and from WAVE");
        Ok(Outcome::from("done"))
    });
    let machine = StateMachine::builder("HELLO")
        .outcomes(["finished"])
        .add("GREET", greet, [("done", "WAVE")])
        .add("WAVE", wave, [("done", "finished")])
        .build()?;
    let finished = Executor::new(machine).run().await?;
    Ok(finished.outcome?)
}

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("outcome: {}", run().await?);
    Ok(())
}

#[tokio::test]
async fn the_machine_finishes() {
    assert_eq!(run().await.unwrap(), "finished");
}
