#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Preemption at every await point of a deeply nested machine, pause/resume, and both
//! runtime flavours.

mod common;

use std::collections::HashMap;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::{LiveGuard, Tally, in_turn};
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_core::{
    ActionState, CancellationToken, Concurrence, Context, EventKind, Executor, Outcome, Rule,
    State, StateError, StateMachine, Timeout, async_trait,
};
use tokio::sync::oneshot;

/// Counts await points; at the target one it tells the test, which then preempts.
struct Probe {
    hits: AtomicU32,
    target: u32,
    reached: Mutex<Option<oneshot::Sender<()>>>,
}

impl Probe {
    fn new(target: u32) -> (Arc<Self>, oneshot::Receiver<()>) {
        let (tx, rx) = oneshot::channel();
        let probe = Probe {
            hits: AtomicU32::new(0),
            target,
            reached: Mutex::new(Some(tx)),
        };
        (Arc::new(probe), rx)
    }

    /// One await point: counts, signals at the target, and yields so the test can act.
    async fn hit(&self) {
        let n = self.hits.fetch_add(1, Ordering::SeqCst) + 1;
        if n == self.target
            && let Some(tx) = self.reached.lock().unwrap().take()
        {
            let _ = tx.send(());
        }
        tokio::task::yield_now().await;
    }
}

/// A leaf with `steps` sleeps, each an await point; obedient ones stop when preempted.
struct Worker {
    steps: u32,
    step: Duration,
    obedient: bool,
    probe: Arc<Probe>,
    tally: Arc<Tally>,
}

#[async_trait]
impl State for Worker {
    fn outcomes(&self) -> Vec<Outcome> {
        vec!["done".into()]
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let _live = LiveGuard::enter(&self.tally);
        for _ in 0..self.steps {
            self.probe.hit().await;
            if self.obedient {
                tokio::select! {
                    _ = tokio::time::sleep(self.step) => {}
                    _ = ctx.preempted() => return Ok(Outcome::PREEMPTED),
                }
            } else {
                tokio::time::sleep(self.step).await;
            }
        }
        // The boundary after the leaf: a preempt here is seen by the container.
        self.probe.hit().await;
        Ok("done".into())
    }
}

struct Steps {
    probe: Arc<Probe>,
    tally: Arc<Tally>,
}

#[async_trait]
impl Action for Steps {
    type Goal = u32;
    type Feedback = u32;
    type Output = u32;
    type Error = std::fmt::Error;
    async fn run(
        &self,
        goal: u32,
        feedback: FeedbackSender<u32>,
        cancel: CancellationToken,
    ) -> ActionEnd<u32, std::fmt::Error> {
        let _live = LiveGuard::enter(&self.tally);
        for i in 0..goal {
            self.probe.hit().await;
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_millis(5)) => feedback.send(i),
                _ = cancel.cancelled() => return ActionEnd::Canceled,
            }
        }
        ActionEnd::Succeeded(goal)
    }
}

fn worker(
    probe: &Arc<Probe>,
    tally: &Arc<Tally>,
    steps: u32,
    step_ms: u64,
    obedient: bool,
) -> Worker {
    Worker {
        steps,
        step: Duration::from_millis(step_ms),
        obedient,
        probe: probe.clone(),
        tally: tally.clone(),
    }
}

fn sm(name: &str, states: Vec<(&str, Box<dyn State>)>) -> StateMachine {
    let mut b = StateMachine::builder(name).outcomes(["done"]);
    let n = states.len();
    let names: Vec<String> = states.iter().map(|(s, _)| s.to_string()).collect();
    for (i, (state_name, state)) in states.into_iter().enumerate() {
        let target = if i + 1 < n {
            names[i + 1].clone()
        } else {
            "done".into()
        };
        // Every outcome goes on: the test is about preemption, not branching.
        let transitions: Vec<(String, String)> = state
            .outcomes()
            .iter()
            .filter(|o| !o.is_preempted())
            .map(|o| (o.to_string(), target.clone()))
            .collect();
        b = b.add_boxed(state_name, state, transitions);
    }
    b.build().unwrap()
}

/// L1 > L2 > L3 > TIMEOUT > L4 > L5 > PAR > leaves: machines 5 deep, with an action state,
/// a timeout, a concurrence and a stubborn leaf that must be dropped.
fn deep(probe: &Arc<Probe>, tally: &Arc<Tally>) -> StateMachine {
    let par = Concurrence::builder("PAR")
        .outcomes(["done"])
        .default_outcome("done")
        .add("X", worker(probe, tally, 2, 10, true))
        .add("Y", worker(probe, tally, 2, 40, false))
        .outcome_map("done", Rule::all([("X", "done"), ("Y", "done")]))
        .build()
        .unwrap();
    let l5 = sm(
        "L5",
        vec![
            ("A5", Box::new(worker(probe, tally, 1, 10, true))),
            ("PAR", Box::new(par)),
        ],
    );
    let l4 = sm(
        "L4",
        vec![
            ("A4", Box::new(worker(probe, tally, 2, 10, true))),
            ("L5", Box::new(l5)),
        ],
    );
    let timeout = Timeout::new("L4", l4, Duration::from_secs(3600)).unwrap();
    let l3 = sm(
        "L3",
        vec![
            ("T", Box::new(timeout)),
            ("S3", Box::new(worker(probe, tally, 1, 10, false))),
        ],
    );
    let action = ActionState::with_goal(
        Arc::new(Steps {
            probe: probe.clone(),
            tally: tally.clone(),
        }),
        3,
    );
    let l2 = sm("L2", vec![("ACT", Box::new(action)), ("L3", Box::new(l3))]);
    sm(
        "L1",
        vec![
            ("A1", Box::new(worker(probe, tally, 2, 10, true))),
            ("L2", Box::new(l2)),
            ("Z1", Box::new(worker(probe, tally, 1, 10, true))),
        ],
    )
}

/// Every enter has its exit, per path.
fn balanced(events: &[Arc<roomtour_core::Event>]) -> Result<(), String> {
    let mut open: HashMap<&str, i32> = HashMap::new();
    for e in events {
        match e.kind {
            EventKind::Enter => *open.entry(&e.path).or_default() += 1,
            EventKind::Exit { .. } => *open.entry(&e.path).or_default() -= 1,
            _ => {}
        }
    }
    match open.iter().find(|(_, n)| **n != 0) {
        Some((p, n)) => Err(format!("{p}: {n} enter(s) without exit")),
        None => Ok(()),
    }
}

const DEADLINE: Duration = Duration::from_millis(25);

#[tokio::test(start_paused = true)]
async fn preempt_at_every_await_point_of_a_deep_machine() {
    // A full run counts the await points.
    let tally = Tally::new();
    let (probe, _rx) = Probe::new(u32::MAX);
    let machine = deep(&probe, &tally);
    let fin = Executor::new(machine).spawn().unwrap().await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "done");
    let points = probe.hits.load(Ordering::SeqCst);
    assert!(points >= 15, "only {points} await points");
    assert_eq!(tally.live(), 0);

    let mut dropped_somewhere = 0;
    for target in 1..=points {
        let tally = Tally::new();
        let (probe, reached) = Probe::new(target);
        let exec = Executor::new(deep(&probe, &tally)).with_preempt_deadline(DEADLINE);
        let events = exec.events();
        let handle = exec.spawn().unwrap();
        reached.await.unwrap();
        handle.preempt();
        let fin = handle.await.unwrap();
        assert_eq!(fin.outcome.unwrap(), "preempted", "point {target}");
        assert_eq!(tally.live(), 0, "point {target}: states still running");
        let events = events.collect().await;
        balanced(&events).unwrap_or_else(|e| panic!("point {target}: {e}"));
        assert!(
            events
                .iter()
                .any(|e| matches!(e.kind, EventKind::PreemptRequested)),
            "point {target}"
        );

        if events
            .iter()
            .any(|e| e.path.ends_with("PAR/Y") && e.kind == EventKind::Exit { dropped: true })
        {
            dropped_somewhere += 1;
        }

        // The same machine runs again, as new, to success.
        let runs_before = tally.runs();
        let hits_before = probe.hits.load(Ordering::SeqCst);
        let again = Executor::new(fin.root).spawn().unwrap().await.unwrap();
        assert_eq!(again.outcome.unwrap(), "done", "rerun after point {target}");
        assert_eq!(tally.live(), 0);
        // The rerun passes every await point once more.
        assert_eq!(probe.hits.load(Ordering::SeqCst) - hits_before, points);
        assert!(tally.runs() > runs_before);
    }
    // The stubborn leaf overran the deadline and was dropped for some of the points.
    assert!(dropped_somewhere > 0);
}

/// Runs `machine` (preempt deadline `deadline`), preempts it after `wait_ms` and checks that
/// it ended preempted with no state left running: the machine, to run again.
async fn preempt_after(
    machine: StateMachine,
    deadline: Duration,
    wait_ms: u64,
    tally: &Tally,
) -> StateMachine {
    let handle = Executor::new(machine)
        .with_preempt_deadline(deadline)
        .spawn()
        .unwrap();
    tokio::time::sleep(Duration::from_millis(wait_ms)).await;
    handle.preempt();
    let fin = handle.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "preempted", "after {wait_ms} ms");
    assert_eq!(tally.live(), 0);
    fin.root
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn preempt_and_rerun_on_multi_thread_runtime() {
    let tally = Tally::new();
    let (probe, _rx) = Probe::new(u32::MAX);
    for wait_ms in [0, 3, 15, 40] {
        let root = preempt_after(
            deep(&probe, &tally),
            Duration::from_millis(20),
            wait_ms,
            &tally,
        )
        .await;
        let again = Executor::new(root).spawn().unwrap().await.unwrap();
        assert_eq!(again.outcome.unwrap(), "done");
    }
}

#[tokio::test(start_paused = true)]
async fn pause_holds_at_the_next_boundary_and_resume_continues() {
    let tally = Tally::new();
    let m = in_turn(&["A", "B", "C"], Duration::from_millis(10), &tally);
    let exec = Executor::new(m);
    let events = exec.events();
    let handle = exec.spawn().unwrap();
    tokio::time::sleep(Duration::from_millis(15)).await;
    handle.pause();
    assert_eq!(tally.runs(), 2);
    tokio::time::sleep(Duration::from_millis(500)).await;
    // B finished at 20 ms; C has not started while paused.
    assert_eq!(tally.runs(), 2);
    assert_eq!(tally.live(), 0);
    handle.resume();
    let start = tokio::time::Instant::now();
    let fin = handle.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "done");
    assert_eq!(start.elapsed(), Duration::from_millis(10));
    assert_eq!(tally.runs(), 3);
    let kinds: Vec<_> = events
        .collect()
        .await
        .into_iter()
        .filter(|e| matches!(e.kind, EventKind::Paused | EventKind::Resumed))
        .map(|e| e.kind.clone())
        .collect();
    assert_eq!(kinds, [EventKind::Paused, EventKind::Resumed]);
}

#[tokio::test(start_paused = true)]
async fn preempt_while_paused_ends_preempted() {
    let tally = Tally::new();
    let m = in_turn(&["A", "B"], Duration::from_millis(10), &tally);
    let handle = Executor::new(m).spawn().unwrap();
    handle.pause();
    tokio::time::sleep(Duration::from_millis(50)).await;
    handle.preempt();
    let fin = handle.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "preempted");
    assert_eq!(tally.live(), 0);
}

#[tokio::test(start_paused = true)]
async fn preempt_before_the_first_poll_enters_nothing() {
    let tally = Tally::new();
    let (probe, _rx) = Probe::new(u32::MAX);
    let exec = Executor::new(deep(&probe, &tally));
    let events = exec.events();
    let handle = exec.spawn().unwrap();
    handle.preempt();
    let fin = handle.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "preempted");
    assert_eq!(tally.runs(), 0);
    let entered: Vec<_> = events
        .collect()
        .await
        .into_iter()
        .filter(|e| e.kind == EventKind::Enter)
        .collect();
    assert!(entered.is_empty(), "{entered:?}");
}

#[tokio::test(start_paused = true)]
async fn the_same_machine_can_be_preempted_again_and_again() {
    // SMACH #88 / YASMIN #102: a second preempt must work as the first did.
    let tally = Tally::new();
    let (probe, _rx) = Probe::new(u32::MAX);
    let mut machine = deep(&probe, &tally);
    for wait_ms in [5, 25, 45, 65] {
        machine = preempt_after(machine, DEADLINE, wait_ms, &tally).await;
    }
    let fin = Executor::new(machine).spawn().unwrap().await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "done");
}

#[tokio::test(start_paused = true)]
async fn late_subscribers_see_the_rest_of_the_run() {
    let tally = Tally::new();
    let m = in_turn(&["A", "B"], Duration::from_millis(10), &tally);
    let handle = Executor::new(m).spawn().unwrap();
    tokio::time::sleep(Duration::from_millis(15)).await;
    let late = handle.events();
    let controller = handle.controller();
    let fin = handle.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "done");
    let events = late.collect().await;
    let paths: Vec<(&str, &EventKind)> =
        events.iter().map(|e| (e.path.as_str(), &e.kind)).collect();
    assert_eq!(
        paths.first(),
        Some(&(
            "M/B",
            &EventKind::Outcome {
                outcome: "done".into(),
                reason: None
            }
        ))
    );
    assert!(matches!(
        paths.last(),
        Some((_, EventKind::Finished { .. }))
    ));
    // After the run, subscribing yields an empty stream.
    assert!(controller.events().collect().await.is_empty());
}
