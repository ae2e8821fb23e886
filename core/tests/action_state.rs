#![allow(clippy::unwrap_used, clippy::expect_used)]
//! ActionState: outcomes, userdata mapping, preempt and timeout, goal lifecycle events.

mod common;
use common::finish;

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_core::{
    ActionState, CancellationToken, EventKind, Executor, Key, StateMachine, Userdata, async_trait,
};

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("blocked at {0}")]
struct Blocked(u32);

/// Counts up to the goal, one step per 10 ms; aborts on 13; honours cancellation only when
/// `obedient`.
struct Counter {
    obedient: bool,
    running: Arc<AtomicU32>,
}

#[async_trait]
impl Action for Counter {
    type Goal = u32;
    type Feedback = u32;
    type Output = String;
    type Error = Blocked;

    async fn run(
        &self,
        goal: u32,
        feedback: FeedbackSender<u32>,
        cancel: CancellationToken,
    ) -> ActionEnd<String, Blocked> {
        self.running.fetch_add(1, Ordering::SeqCst);
        let _guard = Decrement(self.running.clone());
        if goal == 13 {
            return ActionEnd::Aborted(Blocked(13));
        }
        for i in 1..=goal {
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_millis(10)) => feedback.send(i),
                _ = cancel.cancelled(), if self.obedient => return ActionEnd::Canceled,
            }
        }
        ActionEnd::Succeeded(format!("counted to {goal}"))
    }
}

struct Decrement(Arc<AtomicU32>);
impl Drop for Decrement {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

const GOAL: Key<u32> = Key::new("goal");
const PROGRESS: Key<u32> = Key::new("progress");
const RESULT: Key<String> = Key::new("result");
const ERROR: Key<String> = Key::new("error");

fn machine(obedient: bool, running: Arc<AtomicU32>, timeout: Option<Duration>) -> StateMachine {
    let mut state = ActionState::with_goal_key(Arc::new(Counter { obedient, running }), GOAL)
        .feedback_to(PROGRESS)
        .result_to(RESULT)
        .error_to(ERROR);
    if let Some(t) = timeout {
        state = state.timeout(t);
    }
    StateMachine::builder("M")
        .outcomes(["ok", "failed", "late"])
        .add(
            "COUNT",
            state,
            [
                ("succeeded", "ok"),
                ("aborted", "failed"),
                ("timed_out", "late"),
            ],
        )
        .build()
        .unwrap()
}

#[tokio::test(start_paused = true)]
async fn success_writes_feedback_and_result() {
    let running = Arc::new(AtomicU32::new(0));
    let exec = Executor::new(machine(true, running.clone(), None))
        .with_userdata(Userdata::new().with(&GOAL, 3));
    let rx = exec.events();
    let fin = exec.spawn().unwrap().await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "ok");
    assert_eq!(fin.userdata.get(&RESULT).unwrap(), "counted to 3");
    assert_eq!(fin.userdata.get(&PROGRESS).unwrap(), 3);
    let statuses: Vec<String> = rx
        .collect()
        .await
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::GoalStatus { status } => Some(status.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(statuses, ["accepted", "executing", "succeeded"]);
    assert_eq!(running.load(Ordering::SeqCst), 0);
}

#[tokio::test(start_paused = true)]
async fn abort_writes_error() {
    let running = Arc::new(AtomicU32::new(0));
    let fin = finish(
        machine(true, running, None),
        Userdata::new().with(&GOAL, 13),
    )
    .await;
    assert_eq!(fin.outcome.unwrap(), "failed");
    assert_eq!(fin.userdata.get(&ERROR).unwrap(), "blocked at 13");
}

#[tokio::test(start_paused = true)]
async fn preempt_cancels_the_action_and_runs_again() {
    let running = Arc::new(AtomicU32::new(0));
    let h = Executor::new(machine(true, running.clone(), None))
        .with_userdata(Userdata::new().with(&GOAL, 100))
        .spawn()
        .unwrap();
    tokio::time::sleep(Duration::from_millis(55)).await;
    assert_eq!(running.load(Ordering::SeqCst), 1);
    h.preempt();
    let fin = h.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "preempted");
    assert_eq!(running.load(Ordering::SeqCst), 0);
    assert_eq!(fin.userdata.get(&PROGRESS).unwrap(), 5);
    // The same machine runs again, as new.
    let again = finish(fin.root, Userdata::new().with(&GOAL, 2)).await;
    assert_eq!(again.outcome.unwrap(), "ok");
}

#[tokio::test(start_paused = true)]
async fn disobedient_action_is_dropped_at_the_deadline() {
    let running = Arc::new(AtomicU32::new(0));
    let h = Executor::new(machine(false, running.clone(), None))
        .with_userdata(Userdata::new().with(&GOAL, 1000))
        .with_preempt_deadline(Duration::from_millis(100))
        .spawn()
        .unwrap();
    tokio::time::sleep(Duration::from_millis(30)).await;
    let start = tokio::time::Instant::now();
    h.preempt();
    let fin = h.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "preempted");
    assert_eq!(start.elapsed(), Duration::from_millis(100));
    assert_eq!(running.load(Ordering::SeqCst), 0);
}

#[tokio::test(start_paused = true)]
async fn timeout_cancels_and_reports_timed_out() {
    let running = Arc::new(AtomicU32::new(0));
    // The goal takes 100 steps of 10 ms; the timeout is 35 ms.
    let late = |obedient| {
        let limit = Some(Duration::from_millis(35));
        Executor::new(machine(obedient, running.clone(), limit))
            .with_userdata(Userdata::new().with(&GOAL, 100))
    };
    let start = tokio::time::Instant::now();
    let fin = late(true).spawn().unwrap().await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "late");
    assert_eq!(start.elapsed(), Duration::from_millis(35));
    assert_eq!(fin.userdata.get(&PROGRESS).unwrap(), 3);
    // Disobedient: dropped one preempt deadline after the timeout.
    let start = tokio::time::Instant::now();
    let fin = late(false)
        .with_preempt_deadline(Duration::from_millis(50))
        .spawn()
        .unwrap()
        .await
        .unwrap();
    assert_eq!(fin.outcome.unwrap(), "late");
    assert_eq!(start.elapsed(), Duration::from_millis(85));
    assert_eq!(running.load(Ordering::SeqCst), 0);
}
