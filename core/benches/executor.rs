//! Criterion benches of the executor: transition throughput of a ping-pong machine, nesting
//! depth, concurrence fan-out, cancel latency and the cost of being observed (events).
//! Run: `cargo bench -p roomtour-core --bench executor`.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use roomtour_core::{
    Concurrence, Context, Executor, FnState, Outcome, Rule, State, StateError, StateMachine,
    async_trait,
};

/// Returns "next" `count` times, then "done".
struct Countdown {
    left: u64,
    count: u64,
}

#[async_trait]
impl State for Countdown {
    fn outcomes(&self) -> Vec<Outcome> {
        vec!["next".into(), "done".into()]
    }
    async fn execute(&mut self, _ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        if self.left == 0 {
            self.left = self.count;
            return Ok("done".into());
        }
        self.left -= 1;
        Ok("next".into())
    }
}

fn ping_pong(transitions: u64) -> StateMachine {
    StateMachine::builder("PP")
        .outcomes(["done"])
        .add(
            "PING",
            Countdown {
                left: transitions / 2,
                count: transitions / 2,
            },
            [("next", "PONG"), ("done", "done")],
        )
        .add(
            "PONG",
            FnState::new(["ping"], |_| Ok(Outcome::from("ping"))),
            [("ping", "PING")],
        )
        .build()
        .unwrap()
}

/// A machine nested `depth` levels around a ping-pong of `transitions`.
fn nested(depth: usize, transitions: u64) -> StateMachine {
    let mut m = ping_pong(transitions);
    for level in 0..depth {
        m = StateMachine::builder(format!("L{level}"))
            .outcomes(["done"])
            .add("INNER", m, [("done", "done")])
            .build()
            .unwrap();
    }
    m
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

fn transitions(c: &mut Criterion) {
    let rt = runtime();
    let mut group = c.benchmark_group("ping_pong");
    const N: u64 = 10_000;
    group.throughput(Throughput::Elements(N + 1));
    let mut machine = Some(ping_pong(N));
    group.bench_function("unobserved", |b| {
        b.iter(|| {
            let fin = rt
                .block_on(Executor::new(machine.take().unwrap()).run())
                .unwrap();
            machine = Some(fin.root);
        })
    });
    group.bench_function("observed", |b| {
        b.iter(|| {
            let exec = Executor::new(machine.take().unwrap());
            let mut events = exec.events();
            let fin = rt.block_on(async move {
                let drain = tokio::spawn(async move { while events.recv().await.is_some() {} });
                let fin = exec.run().await.unwrap();
                drain.await.unwrap();
                fin
            });
            machine = Some(fin.root);
        })
    });
    group.finish();
}

fn nesting(c: &mut Criterion) {
    let rt = runtime();
    let mut group = c.benchmark_group("nesting_depth");
    for depth in [1, 5, 20] {
        group.bench_with_input(BenchmarkId::from_parameter(depth), &depth, |b, &depth| {
            let mut machine = Some(nested(depth, 2));
            b.iter(|| {
                let fin = rt
                    .block_on(Executor::new(machine.take().unwrap()).run())
                    .unwrap();
                machine = Some(fin.root);
            })
        });
    }
    group.finish();
}

fn fan_out(c: &mut Criterion) {
    let rt = runtime();
    let mut group = c.benchmark_group("concurrence_fan_out");
    for n in [2usize, 16, 128] {
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            let mut builder = Concurrence::builder("PAR")
                .outcomes(["succeeded"])
                .default_outcome("succeeded");
            let mut all = Vec::new();
            for i in 0..n {
                let name = format!("C{i}");
                builder = builder.add(
                    name.clone(),
                    FnState::new(["succeeded"], |_| Ok(Outcome::SUCCEEDED)),
                );
                all.push((name, "succeeded"));
            }
            let mut par = Some(
                builder
                    .outcome_map("succeeded", Rule::all(all))
                    .build()
                    .unwrap(),
            );
            b.iter(|| {
                let fin = rt
                    .block_on(Executor::new(par.take().unwrap()).run())
                    .unwrap();
                par = Some(fin.root);
            })
        });
    }
    group.finish();
}

/// From `preempt()` to the awaited end of a run whose leaf waits for the request.
fn cancel_latency(c: &mut Criterion) {
    struct Waiter;
    #[async_trait]
    impl State for Waiter {
        fn outcomes(&self) -> Vec<Outcome> {
            vec!["done".into()]
        }
        async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
            ctx.preempted().await;
            Ok(Outcome::PREEMPTED)
        }
    }
    let rt = runtime();
    c.bench_function("cancel_latency_depth_5", |b| {
        b.iter_custom(|iters| {
            rt.block_on(async {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let mut m = StateMachine::builder("L0")
                        .outcomes(["done"])
                        .add("W", Waiter, [("done", "done")])
                        .build()
                        .unwrap();
                    for level in 1..5 {
                        m = StateMachine::builder(format!("L{level}"))
                            .outcomes(["done"])
                            .add("INNER", m, [("done", "done")])
                            .build()
                            .unwrap();
                    }
                    let handle = Executor::new(m).spawn().unwrap();
                    tokio::task::yield_now().await;
                    let start = std::time::Instant::now();
                    handle.preempt();
                    let fin = handle.await.unwrap();
                    total += start.elapsed();
                    assert!(fin.outcome.unwrap().is_preempted());
                }
                total
            })
        })
    });
}

criterion_group!(benches, transitions, nesting, fan_out, cancel_latency);
criterion_main!(benches);
