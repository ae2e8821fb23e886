//! Test states shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use roomtour_core::{
    Context, Executor, Finished, KeySpec, Outcome, State, StateError, StateMachine, Userdata,
    async_trait, outcomes,
};

/// Runs `root` from `userdata` to its end (the run itself must not fail to start or join).
pub async fn finish<S: State + Send + 'static>(root: S, userdata: Userdata) -> Finished<S> {
    Executor::new(root)
        .with_userdata(userdata)
        .spawn()
        .unwrap()
        .await
        .unwrap()
}

/// The names of `keys`, in order.
pub fn key_names(keys: &[KeySpec]) -> Vec<&str> {
    keys.iter().map(KeySpec::name).collect()
}

/// Counts how many states are running now and how many activations happened.
#[derive(Default, Debug)]
pub struct Tally {
    pub live: AtomicU32,
    pub runs: AtomicU32,
}

impl Tally {
    pub fn new() -> Arc<Self> {
        Arc::new(Self::default())
    }
    pub fn live(&self) -> u32 {
        self.live.load(Ordering::SeqCst)
    }
    pub fn runs(&self) -> u32 {
        self.runs.load(Ordering::SeqCst)
    }
}

/// Decrements `live` when dropped, so dropped futures count as ended.
pub struct LiveGuard(Arc<Tally>);

impl LiveGuard {
    pub fn enter(tally: &Arc<Tally>) -> Self {
        tally.live.fetch_add(1, Ordering::SeqCst);
        tally.runs.fetch_add(1, Ordering::SeqCst);
        LiveGuard(tally.clone())
    }
}

impl Drop for LiveGuard {
    fn drop(&mut self) {
        self.0.live.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Returns the outcomes of `script` in turn (cycling), after sleeping `delay` (obediently:
/// a preempt ends the sleep with `preempted`, unless `stubborn`).
pub struct Scripted {
    pub declared: Vec<Outcome>,
    pub script: Vec<Outcome>,
    pub next: usize,
    pub delay: Duration,
    pub stubborn: bool,
    pub tally: Arc<Tally>,
}

impl Scripted {
    pub fn new(declared: &[&'static str], script: &[&'static str], tally: &Arc<Tally>) -> Self {
        Scripted {
            declared: outcomes(declared.iter().copied()),
            script: outcomes(script.iter().copied()),
            next: 0,
            delay: Duration::ZERO,
            stubborn: false,
            tally: tally.clone(),
        }
    }
    pub fn delay(mut self, d: Duration) -> Self {
        self.delay = d;
        self
    }
    pub fn stubborn(mut self) -> Self {
        self.stubborn = true;
        self
    }
}

/// A child that may succeed or abort and ends with `outcome` (one of the two) every time.
pub fn either(outcome: &'static str, tally: &Arc<Tally>) -> Scripted {
    Scripted::new(&["succeeded", "aborted"], &[outcome], tally)
}

/// A machine `M` that runs `names` in turn (each state sleeps `step`, then ends `done`) and ends
/// `done` after the last.
pub fn in_turn(names: &[&str], step: Duration, tally: &Arc<Tally>) -> StateMachine {
    let mut m = StateMachine::builder("M").outcomes(["done"]);
    for (i, name) in names.iter().enumerate() {
        let next = names.get(i + 1).copied().unwrap_or("done");
        let state = Scripted::new(&["done"], &["done"], tally).delay(step);
        m = m.add(*name, state, [("done", next)]);
    }
    m.build().unwrap()
}

#[async_trait]
impl State for Scripted {
    fn outcomes(&self) -> Vec<Outcome> {
        self.declared.clone()
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let _live = LiveGuard::enter(&self.tally);
        if !self.delay.is_zero() {
            if self.stubborn {
                tokio::time::sleep(self.delay).await;
            } else {
                tokio::select! {
                    _ = tokio::time::sleep(self.delay) => {}
                    _ = ctx.preempted() => return Ok(Outcome::PREEMPTED),
                }
            }
        }
        let o = self.script[self.next % self.script.len()].clone();
        self.next += 1;
        Ok(o)
    }
}
