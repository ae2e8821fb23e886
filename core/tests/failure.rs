#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Why a run ended: `Context::explain`, the `outcome` event's reason and `Finished::failure`.

use std::sync::Arc;

use roomtour_core::{
    Event, EventKind, Executor, Failure, FnState, Outcome, State, StateError, StateMachine,
};

/// A state that ends `outcome`, explaining it with `reason` when given.
fn ends(outcome: &'static str, reason: Option<&'static str>) -> Box<dyn State> {
    Box::new(FnState::new([outcome], move |ctx| {
        if let Some(r) = reason {
            ctx.explain(r);
        }
        Ok(Outcome::from(outcome))
    }))
}

async fn run(m: StateMachine) -> (roomtour_core::Finished<StateMachine>, Vec<Arc<Event>>) {
    let exec = Executor::new(m);
    let events = exec.events();
    let fin = exec.spawn().unwrap().await.unwrap();
    (fin, events.collect().await)
}

#[tokio::test]
async fn an_explained_abort_is_the_runs_failure_and_rides_on_its_outcome_event() {
    let inner = StateMachine::builder("TOOLS")
        .outcomes(["failed"])
        .add_boxed(
            "CHANGE_TOOL",
            ends("aborted", Some("no tool wagon")),
            [("aborted", "failed")],
        )
        .build()
        .unwrap();
    let m = StateMachine::builder("M")
        .outcomes(["succeeded", "failed"])
        .add("TOOLS", inner, [("failed", "failed")])
        .build()
        .unwrap();
    let (fin, events) = run(m).await;
    assert_eq!(fin.outcome.unwrap(), "failed");
    // The container that failed because of its child keeps the child's record.
    assert_eq!(
        fin.failure,
        Some(Failure {
            path: "M/TOOLS/CHANGE_TOOL".into(),
            outcome: "aborted".into(),
            reason: Some("no tool wagon".into()),
        })
    );
    assert_eq!(
        fin.failure.unwrap().to_string(),
        "CHANGE_TOOL: no tool wagon"
    );
    let explained: Vec<_> = events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Outcome {
                reason: Some(r), ..
            } => Some((e.path.as_str(), r.as_str())),
            _ => None,
        })
        .collect();
    assert_eq!(explained, vec![("M/TOOLS/CHANGE_TOOL", "no tool wagon")]);
}

#[tokio::test]
async fn an_unexplained_abort_names_the_state_and_a_later_one_wins() {
    let m = StateMachine::builder("M")
        .outcomes(["succeeded", "failed"])
        .add_boxed(
            "FIRST",
            ends("aborted", Some("recovered from")),
            [("aborted", "SECOND")],
        )
        .add_boxed("SECOND", ends("aborted", None), [("aborted", "failed")])
        .build()
        .unwrap();
    let (fin, _) = run(m).await;
    let failure = fin.failure.unwrap();
    assert_eq!(failure.path, "M/SECOND");
    assert_eq!(failure.reason, None);
    assert_eq!(failure.to_string(), "SECOND ended `aborted`");
}

#[tokio::test]
async fn a_state_error_is_recorded_with_its_message() {
    let broken = FnState::new(["ok"], |_| Err(StateError::failed("the map is gone")));
    let m = StateMachine::builder("M")
        .outcomes(["done"])
        .add("BROKEN", broken, [("ok", "done")])
        .build()
        .unwrap();
    let (fin, _) = run(m).await;
    assert!(fin.outcome.is_err());
    let failure = fin.failure.unwrap();
    assert_eq!(failure.path, "M/BROKEN");
    assert_eq!(failure.outcome, "error");
    assert!(failure.reason.unwrap().contains("the map is gone"));
}

#[tokio::test]
async fn a_run_that_only_succeeds_has_no_failure() {
    let m = StateMachine::builder("M")
        .outcomes(["succeeded"])
        .add_boxed("OK", ends("succeeded", None), [("succeeded", "succeeded")])
        .build()
        .unwrap();
    let (fin, events) = run(m).await;
    assert_eq!(fin.outcome.unwrap(), "succeeded");
    assert_eq!(fin.failure, None);
    assert!(events.iter().all(|e| !matches!(
        e.kind,
        EventKind::Outcome {
            reason: Some(_),
            ..
        }
    )));
}
