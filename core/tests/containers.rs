#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Sequence, Fallback, Retry, Timeout, ForEach, Concurrence.

mod common;

use std::time::Duration;

use common::{Scripted, Tally, either, finish};
use roomtour_core::{
    BuildError, Child, Concurrence, Executor, Fallback, FnState, ForEach, Key, KeySpec, Outcome,
    Retry, Rule, Sequence, StateMachine, Timeout, Userdata,
};
use tokio::time::Instant;

const ROOMS: Key<Vec<String>> = Key::new("rooms");
const ROOM: Key<String> = Key::new("room");
const VISITED: Key<Vec<String>> = Key::new("visited");
const ATTEMPT: Key<u32> = Key::new("attempt");

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

async fn run(state: impl roomtour_core::State + 'static, ud: Userdata) -> (Outcome, Userdata) {
    let fin = finish(state, ud).await;
    (fin.outcome.unwrap(), fin.userdata)
}

#[tokio::test]
async fn sequence_stops_at_first_failure() {
    let t = Tally::new();
    let seq = Sequence::builder("SEQ")
        .then("A", either("succeeded", &t))
        .then("B", either("aborted", &t))
        .then("C", Scripted::new(&["succeeded"], &["succeeded"], &t))
        .build()
        .unwrap();
    assert_eq!(run(seq, Userdata::new()).await.0, "aborted");
    assert_eq!(t.runs(), 2);
}

#[tokio::test]
async fn sequence_requires_success_outcome_and_flows_keys() {
    let t = Tally::new();
    let e = Sequence::builder("SEQ")
        .then("A", Scripted::new(&["done"], &["done"], &t))
        .build()
        .err()
        .unwrap();
    assert!(matches!(e, BuildError::UndeclaredOutcome { ref state, .. } if state == "A"));
    // B reads what A writes: not an input of the sequence.
    let w = FnState::new(["succeeded"], |ctx| {
        ctx.set(&ROOM, "hall".into())?;
        Ok(Outcome::SUCCEEDED)
    })
    .output(&ROOM);
    let r = FnState::new(["succeeded"], |ctx| {
        let room = ctx.get(&ROOM)?;
        ctx.set(&VISITED, vec![room])?;
        Ok(Outcome::SUCCEEDED)
    })
    .input(&ROOM)
    .output(&VISITED);
    let seq = Sequence::builder("SEQ")
        .then("W", w)
        .then("R", r)
        .build()
        .unwrap();
    use roomtour_core::State;
    assert!(seq.input_keys().is_empty());
    let (o, ud) = run(seq, Userdata::new()).await;
    assert_eq!(o, "succeeded");
    assert_eq!(ud.get(&VISITED).unwrap(), ["hall"]);
}

#[tokio::test]
async fn fallback_tries_until_success() {
    let t = Tally::new();
    let fb = Fallback::builder("FB")
        .or("A", either("aborted", &t))
        .or("B", either("succeeded", &t))
        .or("C", Scripted::new(&["succeeded"], &["succeeded"], &t))
        .build()
        .unwrap();
    assert_eq!(run(fb, Userdata::new()).await.0, "succeeded");
    assert_eq!(t.runs(), 2);
    let t = Tally::new();
    let fb = Fallback::builder("FB")
        .or("A", either("aborted", &t))
        .or(
            "B",
            Scripted::new(&["succeeded", "blocked"], &["blocked"], &t),
        )
        .build()
        .unwrap();
    assert_eq!(run(fb, Userdata::new()).await.0, "blocked");
    assert_eq!(t.runs(), 2);
}

#[tokio::test(start_paused = true)]
async fn retry_counts_attempts_exactly() {
    for (script, expect_outcome, expect_runs) in [
        (vec!["aborted"], "aborted", 3),
        (vec!["aborted", "succeeded"], "succeeded", 2),
        (vec!["succeeded"], "succeeded", 1),
        (vec!["aborted", "blocked"], "blocked", 2),
    ] {
        let t = Tally::new();
        let retry = Retry::builder(
            "TRY",
            Scripted::new(&["succeeded", "aborted", "blocked"], &script, &t),
            3,
        )
        .delay(ms(100))
        .attempt_key(ATTEMPT)
        .build()
        .unwrap();
        let start = Instant::now();
        let (o, ud) = run(retry, Userdata::new()).await;
        assert_eq!(o, expect_outcome, "{script:?}");
        assert_eq!(t.runs(), expect_runs, "{script:?}");
        assert_eq!(ud.get(&ATTEMPT).unwrap(), expect_runs);
        assert_eq!(start.elapsed(), ms(100) * (expect_runs - 1));
    }
    let t = Tally::new();
    let zero = Retry::builder("X", Scripted::new(&["aborted"], &["aborted"], &t), 0).build();
    assert!(matches!(zero, Err(BuildError::Invalid { .. })));
}

#[tokio::test(start_paused = true)]
async fn timeout_preempts_child_at_exact_time() {
    let t = Tally::new();
    let slow = Scripted::new(&["succeeded"], &["succeeded"], &t).delay(ms(500));
    let to = Timeout::new("SLOW", slow, ms(200)).unwrap();
    let start = Instant::now();
    assert_eq!(run(to, Userdata::new()).await.0, "timed_out");
    assert_eq!(start.elapsed(), ms(200));
    assert_eq!(t.live(), 0);
    // A stubborn child is dropped one preempt deadline later.
    let slow = Scripted::new(&["succeeded"], &["succeeded"], &t)
        .delay(ms(10_000))
        .stubborn();
    let to = Timeout::new("SLOW", slow, ms(200)).unwrap();
    let start = Instant::now();
    let fin = Executor::new(to)
        .with_preempt_deadline(ms(300))
        .spawn()
        .unwrap()
        .await
        .unwrap();
    assert_eq!(fin.outcome.unwrap(), "timed_out");
    assert_eq!(start.elapsed(), ms(500));
    assert_eq!(t.live(), 0);
    // In time: the child's own outcome.
    let quick = Scripted::new(&["succeeded"], &["succeeded"], &t).delay(ms(199));
    let to = Timeout::new("QUICK", quick, ms(200)).unwrap();
    assert_eq!(run(to, Userdata::new()).await.0, "succeeded");
}

/// A clock that jumps: only `advance` moves it (like a simulator at full speed).
struct JumpClock {
    ticks: std::sync::atomic::AtomicU64,
    moved: tokio::sync::Notify,
}

impl JumpClock {
    fn advance(&self) {
        self.ticks.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        self.moved.notify_waiters();
    }
}

impl roomtour_core::Clock for JumpClock {
    fn now(&self) -> f64 {
        self.ticks.load(std::sync::atomic::Ordering::SeqCst) as f64
    }
    fn sleep_until(&self, t: f64) -> futures_util::future::BoxFuture<'_, ()> {
        Box::pin(async move {
            loop {
                let moved = self.moved.notified();
                tokio::pin!(moved);
                moved.as_mut().enable();
                if self.now() >= t {
                    return;
                }
                moved.await;
            }
        })
    }
}

/// Moves `clock` one second per millisecond of tokio time until preempted.
struct Ticker(std::sync::Arc<JumpClock>);

#[async_trait::async_trait]
impl roomtour_core::State for Ticker {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED]
    }
    async fn execute(
        &mut self,
        ctx: &mut roomtour_core::Context<'_>,
    ) -> Result<Outcome, roomtour_core::StateError> {
        while !ctx.preempt_requested() {
            self.0.advance();
            tokio::time::sleep(ms(1)).await;
        }
        Ok(Outcome::PREEMPTED)
    }
}

#[tokio::test(start_paused = true)]
async fn timeout_on_a_clock_counts_that_clocks_time() {
    let clock = std::sync::Arc::new(JumpClock {
        ticks: 0.into(),
        moved: tokio::sync::Notify::new(),
    });
    let to = Timeout::new("TICK", Ticker(clock.clone()), Duration::from_secs(50))
        .unwrap()
        .with_clock(clock.clone());
    let start = Instant::now();
    assert_eq!(run(to, Userdata::new()).await.0, "timed_out");
    // 50 clock seconds are 50 ms of tokio time, not 50 s.
    assert_eq!(roomtour_core::Clock::now(&*clock), 50.0);
    assert!(start.elapsed() < ms(60), "{:?}", start.elapsed());
}

fn visit() -> impl roomtour_core::State {
    FnState::new(["succeeded", "blocked"], |ctx| {
        let room = ctx.get(&ROOM)?;
        if room == "locked" {
            return Ok(Outcome::from("blocked"));
        }
        let mut v = if ctx.contains(VISITED.name())? {
            ctx.get(&VISITED)?
        } else {
            Vec::new()
        };
        v.push(room);
        ctx.set(&VISITED, v)?;
        Ok(Outcome::SUCCEEDED)
    })
    .input(&ROOM)
    .output(&VISITED)
}

#[tokio::test]
async fn for_each_visits_every_item_in_order() {
    let fe = ForEach::builder("ROOMS", ROOMS, ROOM, "VISIT", visit())
        .build()
        .unwrap();
    use roomtour_core::State;
    assert_eq!(fe.input_keys(), vec![ROOMS.spec()]);
    let rooms = vec!["a".to_string(), "b".into(), "c".into()];
    let (o, ud) = run(fe, Userdata::new().with(&ROOMS, rooms.clone())).await;
    assert_eq!(o, "succeeded");
    assert_eq!(ud.get(&VISITED).unwrap(), rooms);
    assert_eq!(ud.get(&ROOM).unwrap(), "c");
}

#[tokio::test]
async fn for_each_breaks_on_other_outcome_and_works_dynamically() {
    let body = Child::new("VISIT", Box::new(visit()));
    let fe = ForEach::dynamic(
        "ROOMS",
        KeySpec::of::<Vec<String>>("rooms"),
        ROOM.spec(),
        body,
    )
    .exhausted("all_done")
    .build()
    .unwrap();
    use roomtour_core::State;
    assert_eq!(
        fe.outcomes(),
        vec![Outcome::from("all_done"), "blocked".into()]
    );
    let rooms = vec!["a".to_string(), "locked".into(), "c".into()];
    let (o, ud) = run(fe, Userdata::new().with(&ROOMS, rooms)).await;
    assert_eq!(o, "blocked");
    assert_eq!(ud.get(&VISITED).unwrap(), ["a"]);
}

fn conc(
    t: &std::sync::Arc<Tally>,
    a: (&'static str, u64),
    b: (&'static str, u64),
    rules: Vec<(&'static str, Rule)>,
) -> Concurrence {
    let mut builder = Concurrence::builder("PAR")
        .outcomes(["succeeded", "aborted", "mixed"])
        .default_outcome("mixed")
        .add(
            "A",
            Scripted::new(&["succeeded", "aborted"], &[a.0], t).delay(ms(a.1)),
        )
        .add(
            "B",
            Scripted::new(&["succeeded", "aborted"], &[b.0], t).delay(ms(b.1)),
        );
    for (o, r) in rules {
        builder = builder.outcome_map(o, r);
    }
    builder.build().unwrap()
}

#[tokio::test(start_paused = true)]
async fn concurrence_all_any_and_default() {
    let rules = || {
        vec![
            (
                "succeeded",
                Rule::all([("A", "succeeded"), ("B", "succeeded")]),
            ),
            ("aborted", Rule::any([("A", "aborted"), ("B", "aborted")])),
        ]
    };
    let t = Tally::new();
    let start = Instant::now();
    let (o, _) = run(
        conc(&t, ("succeeded", 100), ("succeeded", 300), rules()),
        Userdata::new(),
    )
    .await;
    assert_eq!((o.as_str(), start.elapsed()), ("succeeded", ms(300)));
    // Any: decided when A aborts at 100 ms, B is preempted then.
    let start = Instant::now();
    let (o, _) = run(
        conc(&t, ("aborted", 100), ("succeeded", 300), rules()),
        Userdata::new(),
    )
    .await;
    assert_eq!((o.as_str(), start.elapsed()), ("aborted", ms(100)));
    assert_eq!(t.live(), 0);
    // No rule holds: the default.
    let (o, _) = run(
        conc(&t, ("succeeded", 100), ("succeeded", 300), vec![]),
        Userdata::new(),
    )
    .await;
    assert_eq!(o, "mixed");
}

#[test]
fn concurrence_rejects_shared_writes_and_bad_maps() {
    let w = || FnState::new(["succeeded"], |_| Ok(Outcome::SUCCEEDED)).output(&ROOM);
    let e = Concurrence::builder("PAR")
        .outcomes(["succeeded"])
        .default_outcome("succeeded")
        .add("A", w())
        .add("B", w())
        .build()
        .err()
        .unwrap();
    assert!(
        matches!(e, BuildError::ConcurrentKey { ref key, ref first, ref second, .. } if key == "room" && first == "B" && second == "A"),
        "{e:?}"
    );
    let r = FnState::new(["succeeded"], |_| Ok(Outcome::SUCCEEDED)).input(&ROOM);
    let e = Concurrence::builder("PAR")
        .outcomes(["succeeded"])
        .default_outcome("succeeded")
        .add("A", w())
        .add("B", r)
        .build()
        .err()
        .unwrap();
    assert!(matches!(
        e,
        BuildError::ConcurrentKey {
            conflict: "written/read",
            ..
        }
    ));
    let e = Concurrence::builder("PAR")
        .outcomes(["succeeded"])
        .default_outcome("succeeded")
        .add("A", w())
        .outcome_map("succeeded", Rule::any([("NOPE", "succeeded")]))
        .build()
        .err()
        .unwrap();
    assert!(e.to_string().contains("NOPE"), "{e}");
}

#[tokio::test]
async fn concurrence_merges_children_writes() {
    const A: Key<u32> = Key::new("a");
    const B: Key<u32> = Key::new("b");
    let par = Concurrence::builder("PAR")
        .outcomes(["succeeded"])
        .default_outcome("succeeded")
        .add(
            "A",
            FnState::new(["succeeded"], |ctx| {
                ctx.set(&A, 1)?;
                Ok(Outcome::SUCCEEDED)
            })
            .output(&A),
        )
        .add(
            "B",
            FnState::new(["succeeded"], |ctx| {
                ctx.set(&A, 2)?;
                Ok(Outcome::SUCCEEDED)
            })
            .output(&A),
        )
        .remap("a", "b")
        .build()
        .unwrap();
    let m = StateMachine::builder("M")
        .outcomes(["done"])
        .add("PAR", par, [("succeeded", "done")])
        .build()
        .unwrap();
    let (o, ud) = run(m, Userdata::new()).await;
    assert_eq!(o, "done");
    assert_eq!((ud.get(&A).unwrap(), ud.get(&B).unwrap()), (1, 2));
}
