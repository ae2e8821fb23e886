//! Tutorial 2: typed userdata. States declare the keys they read and write; the machine is
//! checked before it runs (a key read before anything writes it is a build error).
//!
//! `cargo run -p roomtour-core --example t02_userdata`

#![cfg_attr(test, allow(clippy::unwrap_used))]

use roomtour_core::{BuildError, Executor, FnState, Key, Outcome, StateMachine, Userdata};

const ROOMS_LEFT: Key<u32> = Key::new("rooms_left");
const CLEANED: Key<Vec<u32>> = Key::new("cleaned");

fn machine() -> Result<StateMachine, BuildError> {
    let clean_one = FnState::new(["more", "all_done"], |ctx| {
        let left = ctx.get(&ROOMS_LEFT)?;
        if left == 0 {
            return Ok(Outcome::from("all_done"));
        }
        let mut cleaned = ctx.get(&CLEANED).unwrap_or_default();
        cleaned.push(left);
        ctx.set(&CLEANED, cleaned)?;
        ctx.set(&ROOMS_LEFT, left - 1)?;
        Ok(Outcome::from("more"))
    })
    .output(&ROOMS_LEFT)
    .output(&CLEANED);
    StateMachine::builder("CLEAN")
        .outcomes(["finished"])
        .add(
            "CLEAN_ONE",
            clean_one,
            [("more", "CLEAN_ONE"), ("all_done", "finished")],
        )
        .build()
}

async fn run() -> Result<Vec<u32>, Box<dyn std::error::Error>> {
    // `rooms_left` is read before it is written, so it is an input: the executor checks it.
    let missing = Executor::new(machine()?).run().await;
    println!(
        "without rooms_left: {}",
        missing.err().map(|e| e.to_string()).unwrap_or_default()
    );
    let userdata = Userdata::new()
        .with(&ROOMS_LEFT, 3)
        .with(&CLEANED, Vec::new());
    let finished = Executor::new(machine()?)
        .with_userdata(userdata)
        .run()
        .await?;
    Ok(finished.userdata.get(&CLEANED)?)
}

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cleaned rooms {:?}", run().await?);
    Ok(())
}

#[tokio::test]
async fn the_rooms_are_cleaned_in_turn() {
    assert_eq!(run().await.unwrap(), [3, 2, 1]);
}
