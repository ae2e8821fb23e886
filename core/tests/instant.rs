#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Instant activations (`State::execute_now`): they replace `execute` exactly when they return
//! `Some`, and machines made only of them still yield, pause, preempt and fail as any other.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use roomtour_core::{
    Context, EventKind, Executor, FnState, Outcome, State, StateError, StateMachine, async_trait,
};

/// Finishes instantly on even activations and needs `execute` on odd ones; counts both.
struct Alternating {
    activation: u64,
    limit: u64,
    now_calls: Arc<AtomicU64>,
    execute_calls: Arc<AtomicU64>,
}

impl Alternating {
    fn next(&mut self) -> Outcome {
        self.activation += 1;
        Outcome::from(if self.activation < self.limit {
            "again"
        } else {
            "done"
        })
    }
}

#[async_trait]
impl State for Alternating {
    fn outcomes(&self) -> Vec<Outcome> {
        vec!["again".into(), "done".into()]
    }
    fn execute_now(&mut self, _ctx: &mut Context<'_>) -> Option<Result<Outcome, StateError>> {
        self.now_calls.fetch_add(1, Ordering::SeqCst);
        if self.activation % 2 == 1 {
            return None;
        }
        Some(Ok(self.next()))
    }
    async fn execute(&mut self, _ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        self.execute_calls.fetch_add(1, Ordering::SeqCst);
        tokio::task::yield_now().await;
        Ok(self.next())
    }
}

#[tokio::test]
async fn execute_runs_exactly_when_execute_now_declines() {
    let now_calls = Arc::new(AtomicU64::new(0));
    let execute_calls = Arc::new(AtomicU64::new(0));
    let m = StateMachine::builder("M")
        .outcomes(["finished"])
        .add(
            "ALT",
            Alternating {
                activation: 0,
                limit: 9,
                now_calls: now_calls.clone(),
                execute_calls: execute_calls.clone(),
            },
            [("again", "ALT"), ("done", "finished")],
        )
        .build()
        .unwrap();
    let exec = Executor::new(m);
    let rx = exec.events();
    let fin = exec.spawn().unwrap().await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "finished");
    // Nine activations: execute_now is asked every time, execute on activations 2, 4, 6, 8.
    assert_eq!(now_calls.load(Ordering::SeqCst), 9);
    assert_eq!(execute_calls.load(Ordering::SeqCst), 4);
    // Instant or not, every activation has one enter, one outcome and one exit, in order.
    let events = rx.collect().await;
    let alt: Vec<&str> = events
        .iter()
        .filter(|e| e.path == "M/ALT")
        .map(|e| match &e.kind {
            EventKind::Enter => "enter",
            EventKind::Outcome { .. } => "outcome",
            EventKind::Exit { dropped: false } => "exit",
            _ => "other",
        })
        .collect();
    assert_eq!(alt, ["enter", "outcome", "exit"].repeat(9));
}

/// An endless instant ping-pong that counts its activations.
fn endless(count: &Arc<AtomicU64>) -> StateMachine {
    let (a, b) = (count.clone(), count.clone());
    StateMachine::builder("LOOP")
        .outcomes(["never"])
        .add(
            "PING",
            FnState::new(["pong"], move |_| {
                a.fetch_add(1, Ordering::SeqCst);
                Ok(Outcome::from("pong"))
            }),
            [("pong", "PONG")],
        )
        .add(
            "PONG",
            FnState::new(["ping", "never"], move |_| {
                b.fetch_add(1, Ordering::SeqCst);
                Ok(Outcome::from("ping"))
            }),
            [("ping", "PING"), ("never", "never")],
        )
        .build()
        .unwrap()
}

/// Waits (really) until `count` passes `above`.
async fn advances(count: &AtomicU64, above: u64) {
    tokio::time::timeout(Duration::from_secs(10), async {
        while count.load(Ordering::SeqCst) <= above {
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
    })
    .await
    .expect("the machine stopped advancing");
}

async fn pause_resume_preempt_rerun() {
    let count = Arc::new(AtomicU64::new(0));
    let mut machine = endless(&count);
    for _ in 0..2 {
        let before = count.load(Ordering::SeqCst);
        let h = Executor::new(machine).spawn().unwrap();
        // On a current-thread runtime this only progresses if the machine yields.
        advances(&count, before + 1000).await;

        h.pause();
        tokio::time::sleep(Duration::from_millis(20)).await;
        let paused_at = count.load(Ordering::SeqCst);
        tokio::time::sleep(Duration::from_millis(20)).await;
        assert_eq!(count.load(Ordering::SeqCst), paused_at, "ran while paused");

        h.resume();
        advances(&count, paused_at + 1000).await;

        h.preempt();
        let fin = h.await.unwrap();
        assert_eq!(fin.outcome.unwrap(), Outcome::PREEMPTED);
        let stopped_at = count.load(Ordering::SeqCst);
        tokio::time::sleep(Duration::from_millis(5)).await;
        assert_eq!(
            count.load(Ordering::SeqCst),
            stopped_at,
            "ran after the end"
        );
        machine = fin.root;
    }
}

#[tokio::test]
async fn an_endless_instant_loop_yields_pauses_and_preempts_current_thread() {
    pause_resume_preempt_rerun().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_endless_instant_loop_yields_pauses_and_preempts_multi_thread() {
    pause_resume_preempt_rerun().await;
}

#[tokio::test]
async fn instant_errors_and_undeclared_outcomes_name_the_state() {
    let err = error_of(
        "BAD",
        FnState::new(["ok"], |_| Err(StateError::failed("boom"))),
    )
    .await;
    assert_eq!(err.path(), Some("M/BAD"));
    assert_eq!(err.to_string(), "state M/BAD: boom");

    let err = error_of(
        "ODD",
        FnState::new(["ok"], |_| Ok(Outcome::from("surprise"))),
    )
    .await;
    assert_eq!(err.path(), Some("M/ODD"));
    assert!(
        matches!(err.root_cause(), StateError::UndeclaredOutcome(e) if e.outcome == "surprise" && e.declared == "ok")
    );
}

/// The error of a machine `M` whose only state, `name` (outcome `ok`), is `state`.
async fn error_of(name: &str, state: impl State + 'static) -> StateError {
    let m = StateMachine::builder("M")
        .outcomes(["done"])
        .add(name, state, [("ok", "done")])
        .build()
        .unwrap();
    Executor::new(m).run().await.unwrap().outcome.unwrap_err()
}

#[tokio::test]
async fn an_instant_state_may_end_preempted_without_declaring_it() {
    // `preempted` without a transition ends the machine with `preempted`.
    let m = StateMachine::builder("M")
        .outcomes(["done"])
        .add(
            "QUIT",
            FnState::new(["ok"], |_| Ok(Outcome::PREEMPTED)),
            [("ok", "done")],
        )
        .build()
        .unwrap();
    let fin = Executor::new(m).run().await.unwrap();
    assert_eq!(fin.outcome.unwrap(), Outcome::PREEMPTED);
}
