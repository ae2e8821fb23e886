//! Transition throughput of the executor against the same two-state ping-pong machine written
//! by hand with statig, in the same process, plus the heap size of one built machine.
//!
//! `cargo run --release -p roomtour-core --example executor_bench` prints one JSON line:
//! `{"transitions_per_sec": N, "statig_transitions_per_sec": M, "ratio": M/N, "bytes_per_machine": B}`.
//! Rates are the best of 5 rounds by wall time; `cpu_ratio` (and `async_only_cpu_ratio`) use
//! the thread's CPU time instead, which time spent waiting for a CPU on a loaded machine does
//! not inflate.
//! The states of the machine decide without awaiting, so they finish in `State::execute_now`;
//! `async_only_transitions_per_sec` / `async_only_ratio` are the same machine with the states
//! seen only through their async `execute` (one boxed future per activation), as states that
//! await something are. statig's blocking API goes to stderr, for reference.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::time::Instant as Clock;

use roomtour_core::{Context, Executor, Outcome, State, StateError, StateMachine, async_trait};

/// Resident memory of this process, bytes (Linux).
fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// Time this thread spent on a CPU, from the scheduler's own accounting (Linux), in ns.
fn thread_cpu_ns() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    stat.split_whitespace().next()?.parse().ok()
}

/// Wall and CPU time of one measured run.
struct Stopwatch {
    wall: Clock,
    cpu: Option<u64>,
}

/// Transitions per second of one run, by wall time and by the thread's CPU time (the fairer
/// figure on a loaded machine: waiting for a CPU does not count).
#[derive(Clone, Copy, Default)]
struct Rate {
    wall: f64,
    cpu: f64,
}

impl Rate {
    fn best(self, other: Rate) -> Rate {
        Rate {
            wall: self.wall.max(other.wall),
            cpu: self.cpu.max(other.cpu),
        }
    }
}

impl Stopwatch {
    fn start() -> Self {
        Stopwatch {
            cpu: thread_cpu_ns(),
            wall: Clock::now(),
        }
    }
    fn rate(&self, transitions: u64) -> Rate {
        let wall = self.wall.elapsed().as_secs_f64();
        let cpu = match (self.cpu, thread_cpu_ns()) {
            (Some(a), Some(b)) if b > a => (b - a) as f64 * 1e-9,
            _ => wall,
        };
        Rate {
            wall: transitions as f64 / wall,
            cpu: transitions as f64 / cpu,
        }
    }
}

/// Transitions per measured run (at least 1,000,000 unless `EXECUTOR_BENCH_TRANSITIONS` says
/// otherwise, e.g. for a quick look under a profiler).
fn transitions() -> u64 {
    std::env::var("EXECUTOR_BENCH_TRANSITIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4_000_000)
}
const ROUNDS: usize = 5;

/// What the two states do; both decide without awaiting.
trait Step: Send {
    fn outcomes(&self) -> Vec<Outcome>;
    fn step(&mut self) -> Outcome;
}

/// PING: counts down and hands over to PONG, or ends the machine.
struct Ping {
    remaining: u64,
    budget: u64,
}

impl Step for Ping {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::from("pong"), Outcome::from("done")]
    }
    fn step(&mut self) -> Outcome {
        if self.remaining == 0 {
            // Ready for the next run.
            self.remaining = self.budget;
            return Outcome::from("done");
        }
        self.remaining -= 1;
        Outcome::from("pong")
    }
}

/// PONG: hands back to PING.
struct Pong;

impl Step for Pong {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::from("ping")]
    }
    fn step(&mut self) -> Outcome {
        Outcome::from("ping")
    }
}

/// A state that finishes in `execute_now`, as states that do not await should.
struct Instant<S>(S);

#[async_trait]
impl<S: Step> State for Instant<S> {
    fn outcomes(&self) -> Vec<Outcome> {
        self.0.outcomes()
    }
    fn execute_now(&mut self, _ctx: &mut Context<'_>) -> Option<Result<Outcome, StateError>> {
        Some(Ok(self.0.step()))
    }
    async fn execute(&mut self, _ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        Ok(self.0.step())
    }
}

/// The same state with only an async `execute`, as states that await something have: each
/// activation pays for `async_trait`'s boxed future.
struct AsyncOnly<S>(S);

#[async_trait]
impl<S: Step> State for AsyncOnly<S> {
    fn outcomes(&self) -> Vec<Outcome> {
        self.0.outcomes()
    }
    async fn execute(&mut self, _ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        Ok(self.0.step())
    }
}

/// The ping-pong machine; `async_only` hides the states' `execute_now`.
fn ping_pong(transitions: u64, async_only: bool) -> StateMachine {
    // PING runs transitions/2 + 1 times, PONG transitions/2 times.
    let half = transitions / 2;
    let ping = Ping {
        remaining: half,
        budget: half,
    };
    let (ping, pong): (Box<dyn State>, Box<dyn State>) = if async_only {
        (Box::new(AsyncOnly(ping)), Box::new(AsyncOnly(Pong)))
    } else {
        (Box::new(Instant(ping)), Box::new(Instant(Pong)))
    };
    StateMachine::builder("PING_PONG")
        .outcomes(["done"])
        .add_boxed("PING", ping, [("pong", "PONG"), ("done", "done")])
        .add_boxed("PONG", pong, [("ping", "PING")])
        .build()
        .unwrap()
}

mod by_hand {
    //! The same machine with statig (async handlers, as roomtour's states are async).
    #![allow(missing_docs)]
    use statig::prelude::*;

    pub struct PingPong {
        pub remaining: u64,
        pub transitions: u64,
    }

    pub enum Event {
        Step,
    }

    #[state_machine(initial = "State::ping()")]
    impl PingPong {
        #[state]
        async fn ping(&mut self, event: &Event) -> Outcome<State> {
            let Event::Step = event;
            self.transitions += 1;
            if self.remaining == 0 {
                return Handled;
            }
            self.remaining -= 1;
            Transition(State::pong())
        }

        #[state]
        async fn pong(&mut self, event: &Event) -> Outcome<State> {
            let Event::Step = event;
            self.transitions += 1;
            Transition(State::ping())
        }
    }
}

mod by_hand_blocking {
    //! And with statig's blocking API, for reference.
    #![allow(missing_docs)]
    use statig::prelude::*;

    pub struct PingPong {
        pub remaining: u64,
        pub transitions: u64,
    }

    pub enum Event {
        Step,
    }

    #[state_machine(initial = "State::ping()")]
    impl PingPong {
        #[state]
        fn ping(&mut self, event: &Event) -> Outcome<State> {
            let Event::Step = event;
            self.transitions += 1;
            if self.remaining == 0 {
                return Handled;
            }
            self.remaining -= 1;
            Transition(State::pong())
        }

        #[state]
        fn pong(&mut self, event: &Event) -> Outcome<State> {
            let Event::Step = event;
            self.transitions += 1;
            Transition(State::ping())
        }
    }
}

async fn roomtour_rate(machine: StateMachine) -> (Rate, StateMachine) {
    let watch = Stopwatch::start();
    let fin = Executor::new(machine).run().await.unwrap();
    let rate = watch.rate(transitions() + 1);
    assert_eq!(fin.outcome.unwrap(), "done");
    // Every activation of PING or PONG is one transition.
    (rate, fin.root)
}

async fn statig_rate() -> Rate {
    use statig::awaitable::IntoStateMachineExt as _;
    let mut sm = by_hand::PingPong {
        remaining: transitions() / 2,
        transitions: 0,
    }
    .state_machine();
    let watch = Stopwatch::start();
    loop {
        sm.handle(&by_hand::Event::Step).await;
        if sm.inner().remaining == 0 && matches!(sm.state(), by_hand::State::Ping {}) {
            sm.handle(&by_hand::Event::Step).await;
            break;
        }
    }
    let rate = watch.rate(transitions() + 1);
    assert_eq!(sm.inner().transitions, transitions() + 1);
    rate
}

fn statig_blocking_rate() -> f64 {
    use statig::blocking::IntoStateMachineExt as _;
    let mut sm = by_hand_blocking::PingPong {
        remaining: transitions() / 2,
        transitions: 0,
    }
    .state_machine();
    let start = Clock::now();
    loop {
        sm.handle(&by_hand_blocking::Event::Step);
        if sm.inner().remaining == 0 && matches!(sm.state(), by_hand_blocking::State::Ping {}) {
            sm.handle(&by_hand_blocking::Event::Step);
            break;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    assert_eq!(
        std::hint::black_box(sm.inner().transitions),
        transitions() + 1
    );
    (transitions() + 1) as f64 / secs
}

// The measured runs are separate functions that are never inlined, so that a profiler can
// count each on its own, e.g. `valgrind --tool=callgrind --toggle-collect='executor_bench::instant_run'`.

#[inline(never)]
fn instant_run(rt: &tokio::runtime::Runtime, machine: StateMachine) -> (Rate, StateMachine) {
    rt.block_on(roomtour_rate(machine))
}

#[inline(never)]
fn async_only_run(rt: &tokio::runtime::Runtime, machine: StateMachine) -> (Rate, StateMachine) {
    rt.block_on(roomtour_rate(machine))
}

#[inline(never)]
fn statig_run(rt: &tokio::runtime::Runtime) -> Rate {
    rt.block_on(statig_rate())
}

fn main() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();

    let (mut best, mut best_async, mut best_statig) =
        (Rate::default(), Rate::default(), Rate::default());
    let mut best_blocking = 0f64;
    let n = transitions();
    let mut machine = ping_pong(n, false);
    let mut async_machine = ping_pong(n, true);
    for _ in 0..ROUNDS {
        let (rate, m) = instant_run(&rt, machine);
        machine = m;
        best = best.best(rate);
        let (rate, m) = async_only_run(&rt, async_machine);
        async_machine = m;
        best_async = best_async.best(rate);
        best_statig = best_statig.best(statig_run(&rt));
        best_blocking = best_blocking.max(statig_blocking_rate());
    }
    // Memory of one built machine: resident growth over many machines, so allocator overhead
    // counts too (no counting allocator, which would slow the hot path it measures).
    const MACHINES: usize = 100_000;
    let before = resident_bytes().unwrap_or(0);
    let machines: Vec<StateMachine> = (0..MACHINES).map(|_| ping_pong(n, false)).collect();
    let after = resident_bytes().unwrap_or(0);
    let bytes_per_machine = after.saturating_sub(before) as f64 / MACHINES as f64;
    drop(machines);

    eprintln!(
        "wall: roomtour {:.0}/s (states finishing in execute_now), {:.0}/s (the same states \
         through async execute only), statig async {:.0}/s, statig blocking {best_blocking:.0}/s; \
         cpu: {:.0}/s, {:.0}/s, statig async {:.0}/s; {bytes_per_machine:.0} bytes per machine",
        best.wall, best_async.wall, best_statig.wall, best.cpu, best_async.cpu, best_statig.cpu
    );
    let ratio = |statig: f64, rate: f64| (statig / rate * 1000.0).round() / 1000.0;
    println!(
        "{}",
        serde_json::json!({
            "transitions_per_sec": best.wall.round() as u64,
            "statig_transitions_per_sec": best_statig.wall.round() as u64,
            "ratio": ratio(best_statig.wall, best.wall),
            "bytes_per_machine": bytes_per_machine.round() as u64,
            "cpu_ratio": ratio(best_statig.cpu, best.cpu),
            "async_only_transitions_per_sec": best_async.wall.round() as u64,
            "async_only_ratio": ratio(best_statig.wall, best_async.wall),
            "async_only_cpu_ratio": ratio(best_statig.cpu, best_async.cpu),
        })
    );
}
