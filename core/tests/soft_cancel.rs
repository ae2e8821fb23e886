#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Soft cancel (`cancel_state`: the active leaf ends `preempted` and its machine follows the
//! leaf's `preempted` transition) against the hard stop (`preempt`: everything ends).

use std::sync::Arc;
use std::time::Duration;

use roomtour_core::{
    Concurrence, Context, Event, EventKind, EventReceiver, ExecutionHandle, Executor, FnState,
    Outcome, Rule, State, StateError, StateMachine, async_trait,
};

/// Works until preempted (obedient) or for `for_s` seconds regardless (stubborn), then `done`.
struct Work {
    stubborn_s: Option<u64>,
}

#[async_trait]
impl State for Work {
    fn outcomes(&self) -> Vec<Outcome> {
        vec!["done".into()]
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        match self.stubborn_s {
            Some(s) => {
                tokio::time::sleep(Duration::from_secs(s)).await;
                Ok("done".into())
            }
            None => {
                ctx.preempted().await;
                Ok(Outcome::PREEMPTED)
            }
        }
    }
}

fn work() -> Work {
    Work { stubborn_s: None }
}

fn instant() -> impl State {
    FnState::new(["done"], |_| Ok(Outcome::from("done")))
}

/// Waits until a state whose path ends with `suffix` has entered.
async fn entered(rx: &mut EventReceiver, suffix: &str, seen: &mut Vec<Arc<Event>>) {
    while let Some(e) = rx.recv().await {
        seen.push(e.clone());
        if matches!(e.kind, EventKind::Enter) && e.path.ends_with(suffix) {
            return;
        }
    }
    panic!("{suffix} never entered");
}

/// Spawns the run of `exec` and waits until a state whose path ends with `suffix` has
/// entered: its handle, its events and the events seen so far.
async fn started(
    exec: Executor<StateMachine>,
    suffix: &str,
) -> (
    ExecutionHandle<StateMachine>,
    EventReceiver,
    Vec<Arc<Event>>,
) {
    let mut rx = exec.events();
    let handle = exec.spawn().unwrap();
    let mut seen = Vec::new();
    entered(&mut rx, suffix, &mut seen).await;
    (handle, rx, seen)
}

async fn rest(mut rx: EventReceiver, mut seen: Vec<Arc<Event>>) -> Vec<String> {
    while let Some(e) = rx.recv().await {
        seen.push(e);
    }
    seen.iter()
        .filter(|e| matches!(e.kind, EventKind::Enter))
        .map(|e| e.path.clone())
        .collect()
}

/// OUTER: INNER (LEAF, preempted → INNER_CLEANUP), then NEXT; INNER's own `preempted`
/// leads to OUTER_CLEANUP.
fn nested(leaf: Work, inner_route: bool) -> StateMachine {
    let mut inner = StateMachine::builder("INNER")
        .outcomes(["done"])
        .add("LEAF", leaf, [("done", "done")])
        .add("INNER_CLEANUP", instant(), [("done", "done")]);
    if inner_route {
        inner = inner.transition("LEAF", "preempted", "INNER_CLEANUP");
    } else {
        // Keep INNER_CLEANUP reachable without routing the cancel to it.
        inner = inner
            .initial("LEAF")
            .transition("LEAF", "done", "INNER_CLEANUP");
    }
    StateMachine::builder("OUTER")
        .outcomes(["done", "cancelled"])
        .add(
            "INNER",
            inner.build().unwrap(),
            [("done", "NEXT"), ("preempted", "OUTER_CLEANUP")],
        )
        .add("NEXT", instant(), [("done", "done")])
        .add("OUTER_CLEANUP", instant(), [("done", "cancelled")])
        .build()
        .unwrap()
}

/// Runs [`nested`] (its leaf obedient) until the leaf has entered, then stops it with `stop`:
/// the run's outcome and the path of every state that entered.
async fn stop_nested(
    inner_route: bool,
    stop: impl FnOnce(&ExecutionHandle<StateMachine>),
) -> (Outcome, Vec<String>) {
    let exec = Executor::new(nested(work(), inner_route));
    let (handle, rx, seen) = started(exec, "INNER/LEAF").await;
    stop(&handle);
    let finished = handle.await.unwrap();
    (finished.outcome.unwrap(), rest(rx, seen).await)
}

#[tokio::test(start_paused = true)]
async fn a_soft_cancel_follows_the_innermost_states_preempted_transition() {
    let (outcome, enters) = stop_nested(true, |h| h.cancel_state()).await;
    assert_eq!(outcome, "done");
    assert!(enters.contains(&"OUTER/INNER/INNER_CLEANUP".to_string()));
    assert!(enters.contains(&"OUTER/NEXT".to_string()));
    assert!(!enters.contains(&"OUTER/OUTER_CLEANUP".to_string()));
}

#[tokio::test(start_paused = true)]
async fn without_a_transition_the_nested_machine_ends_preempted_and_its_parent_routes_it() {
    let (outcome, enters) = stop_nested(false, |h| h.cancel_state()).await;
    assert_eq!(outcome, "cancelled");
    assert!(enters.contains(&"OUTER/OUTER_CLEANUP".to_string()));
    assert!(!enters.contains(&"OUTER/INNER/INNER_CLEANUP".to_string()));
}

#[tokio::test(start_paused = true)]
async fn a_hard_stop_ends_everything_without_clean_up() {
    let (outcome, enters) = stop_nested(true, |h| h.preempt()).await;
    assert_eq!(outcome, Outcome::PREEMPTED);
    assert!(
        !enters
            .iter()
            .any(|p| p.ends_with("CLEANUP") || p.ends_with("NEXT"))
    );
}

#[tokio::test(start_paused = true)]
async fn a_stubborn_leaf_is_dropped_at_the_deadline_and_the_cancel_is_still_routed() {
    let exec = Executor::new(nested(
        Work {
            stubborn_s: Some(3600),
        },
        true,
    ))
    .with_preempt_deadline(Duration::from_secs(2));
    let (handle, mut rx, mut seen) = started(exec, "INNER/LEAF").await;
    let asked = tokio::time::Instant::now();
    handle.cancel_state();
    let finished = handle.await.unwrap();
    // Simulated time: exactly the deadline, not the leaf's hour.
    assert_eq!(asked.elapsed(), Duration::from_secs(2));
    assert_eq!(finished.outcome.unwrap(), "done");
    let mut dropped = false;
    while let Some(e) = rx.recv().await {
        dropped |= matches!(e.kind, EventKind::PreemptDone { dropped: true })
            && e.path == "OUTER/INNER/LEAF";
        seen.push(e);
    }
    assert!(dropped, "the leaf was dropped at the deadline");
    assert!(seen.iter().any(|e| e.path == "OUTER/INNER/INNER_CLEANUP"));
}

#[tokio::test(start_paused = true)]
async fn a_soft_cancel_reaches_every_branch_of_a_concurrence() {
    let both = Concurrence::builder("BOTH")
        .outcomes(["done"])
        .default_outcome("done")
        .add("LEFT", work())
        .add("RIGHT", work())
        .outcome_map("done", Rule::all([("LEFT", "done"), ("RIGHT", "done")]))
        .build()
        .unwrap();
    let machine = StateMachine::builder("M")
        .outcomes(["done", "cancelled"])
        .add("BOTH", both, [("done", "done"), ("preempted", "CLEANUP")])
        .add("CLEANUP", instant(), [("done", "cancelled")])
        .build()
        .unwrap();
    let exec = Executor::new(machine);
    let (handle, mut rx, _) = started(exec, "BOTH/RIGHT").await;
    // Both branches are awaiting once the right one entered (the left one started first).
    tokio::task::yield_now().await;
    handle.cancel_state();
    let finished = handle.await.unwrap();
    assert_eq!(finished.outcome.unwrap(), "cancelled");
    let mut asked = Vec::new();
    while let Some(e) = rx.recv().await {
        if matches!(e.kind, EventKind::PreemptRequested) {
            asked.push(e.path.clone());
        }
    }
    asked.sort();
    // Both leaves, and not the concurrence or the machine.
    assert_eq!(asked, ["M/BOTH/LEFT", "M/BOTH/RIGHT"]);
}

#[tokio::test(start_paused = true)]
async fn a_cancel_between_states_cancels_the_next_state_to_start() {
    let machine = StateMachine::builder("M")
        .outcomes(["done", "cancelled"])
        .add(
            "FIRST",
            Work {
                stubborn_s: Some(10),
            },
            [("done", "SECOND")],
        )
        .add(
            "SECOND",
            work(),
            [("done", "done"), ("preempted", "CLEANUP")],
        )
        .add("CLEANUP", instant(), [("done", "cancelled")])
        .build()
        .unwrap();
    let exec = Executor::new(machine);
    let (handle, rx, seen) = started(exec, "M/FIRST").await;
    // Paused, the machine stops at the boundary after FIRST, where no leaf runs.
    handle.pause();
    tokio::time::sleep(Duration::from_secs(20)).await;
    handle.cancel_state();
    handle.resume();
    let finished = handle.await.unwrap();
    assert_eq!(finished.outcome.unwrap(), "cancelled");
    let enters = rest(rx, seen).await;
    assert!(!enters.contains(&"M/SECOND".to_string()), "{enters:?}");
}
