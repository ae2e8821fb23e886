//! roomtour-core: the executor of roomtour missions. It knows nothing of robots: poses, the
//! adapter traits and the occupancy grid live in `roomtour-robot` (core/robot).
//!
//! * [`action`]: long-running, cancellable, action-server-style work (goal → feedback → end).
//! * [`Clock`]: the time source that [`Timeout`] and event stamps may run on (wall time, or a
//!   robot's simulated time).
//!
//! # The executor
//!
//! Missions are typed, hierarchical, async state machines:
//!
//! * A [`State`] is async: `execute(&mut self, &mut Context)` runs until it returns one of its
//!   declared [`Outcome`]s (or a [`StateError`]). It declares its outcomes and its input and
//!   output keys ([`KeySpec`]: name + Rust type). Every state may also end with
//!   [`Outcome::PREEMPTED`]. [`FnState`] makes a state from a closure.
//! * Userdata ([`Userdata`]) is a typed blackboard: typed keys ([`Key<T>`]) for any
//!   `T: Clone + Send + Sync + Serialize + DeserializeOwned` ([`Value`]), per-state remapping
//!   of key names, read-only inputs. A [`Context`] lets a state touch only its declared keys.
//! * Containers are states and nest to any depth: [`StateMachine`] (built with
//!   [`StateMachine::builder`], checked by [`StateMachineBuilder::build`]: every outcome has a
//!   transition, every target exists, every state is reachable, every key has one type; keys
//!   read before anything writes them become the machine's inputs, which the [`Executor`]
//!   checks against the initial userdata). The builder is fully dynamic (string names,
//!   boxed states, run-time key specs), so a loader can build machines from files.
//! * Cancellation is structural: every activation runs under a cancellation token that is a
//!   child of its parent's; a preempt request reaches the active leaf, which gets the preempt
//!   deadline to return before its future is dropped. `preempted` propagates up; a preempted
//!   machine can run again and behaves as new. Pause/resume act at every state boundary and
//!   at [`Context::pause_point`].
//! * [`ActionState`] turns any [`action::Action`] into a state (succeeded / aborted / preempted /
//!   timed_out, goal/feedback/result in userdata keys); its goal follows the [`GoalLifecycle`].
//! * Introspection: every enter, outcome, exit, userdata write, preempt and pause is an
//!   [`Event`] (serde) on a bounded broadcast channel ([`EventReceiver`]) and a `tracing`
//!   event; [`JsonLinesWriter`] writes them as JSON lines. [`State::describe`] gives the
//!   [`StructureNode`] tree, which [`to_dot`] and [`to_mermaid`] draw.
//! * [`Executor`] runs a root state with initial userdata and returns an
//!   [`ExecutionHandle`]: `preempt()`, `pause()`, `resume()`, `events()`, `structure()`, and
//!   awaiting it gives the [`Finished`] run (outcome, userdata, the root to run again).
//!
//! ```
//! use roomtour_core::{Executor, FnState, Key, Outcome, StateMachine, Userdata};
//!
//! const COUNT: Key<u32> = Key::new("count");
//!
//! # #[tokio::main(flavor = "current_thread")]
//! # async fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let machine = StateMachine::builder("COUNTER")
//!     .outcomes(["done"])
//!     .add(
//!         "BUMP",
//!         FnState::new(["again", "enough"], |ctx| {
//!             let n = ctx.get(&COUNT)? + 1;
//!             ctx.set(&COUNT, n)?;
//!             Ok(Outcome::from(if n < 3 { "again" } else { "enough" }))
//!         })
//!         .output(&COUNT),
//!         [("again", "BUMP"), ("enough", "done")],
//!     )
//!     .build()?;
//! let run = Executor::new(machine)
//!     .with_userdata(Userdata::new().with(&COUNT, 0))
//!     .spawn()?;
//! let finished = run.await?;
//! assert_eq!(finished.outcome?, "done");
//! assert_eq!(finished.userdata.get(&COUNT)?, 3);
//! # Ok(()) }
//! ```

/// The four [`State`] methods of a container that keeps its `name`, `outcomes`, `inputs` and
/// `outputs` in fields of those names (the machine, chains, concurrence, for-each).
macro_rules! container_face {
    () => {
        fn outcomes(&self) -> Vec<$crate::Outcome> {
            self.outcomes.clone()
        }
        fn input_keys(&self) -> Vec<$crate::KeySpec> {
            self.inputs.clone()
        }
        fn output_keys(&self) -> Vec<$crate::KeySpec> {
            self.outputs.clone()
        }
        fn name(&self) -> Option<&str> {
            Some(&self.name)
        }
    };
}

/// A builder's `outcomes` method, adding to its `outcomes` field (`$what` names the container
/// in the documentation).
macro_rules! outcomes_method {
    ($what:literal) => {
        #[doc = concat!("Declares the ", $what, "'s outcomes.")]
        pub fn outcomes<I, O>(mut self, outcomes: I) -> Self
        where
            I: IntoIterator<Item = O>,
            O: Into<$crate::Outcome>,
        {
            $crate::outcome::add_new(&mut self.outcomes, outcomes);
            self
        }
    };
}

/// Runs a child of a container (`ctx.run_child(child).await`, as a `Result`): without
/// awaiting when the child can finish at once, so that an instant child costs no future.
macro_rules! run_child {
    ($ctx:expr, $child:expr) => {{
        let ctx: &mut $crate::Context<'_> = $ctx;
        let child: &mut $crate::state::Child = $child;
        match ctx.run_child_now(&mut *child) {
            $crate::activation::Now::Done(result, _) => result,
            $crate::activation::Now::Later(from) => ctx.run_child_later(child, from).await.0,
        }
    }};
}

pub mod action;
mod action_state;
mod activation;
mod cancel;
mod clock;
mod containers;
mod context;
mod error;
mod event;
mod executor;
mod goal;
pub mod input;
mod keyflow;
pub mod limits;
mod machine;
mod outcome;
mod state;
mod structure;
mod userdata;
mod written;

pub use action_state::{ActionState, GoalSource};
pub use clock::{Clock, WallClock};
pub use containers::{
    Chain, ChainBuilder, ChainRule, Concurrence, ConcurrenceBuilder, Fallback, FallbackBuilder,
    ForEach, ForEachBuilder, Retry, RetryBuilder, Rule, Sequence, SequenceBuilder, Timeout,
    UntilSucceeded, WhileSucceeding,
};
pub use context::{Context, Failure, PreemptHandle};
pub use error::{BuildError, ExecError, KeyTypeConflict, StateError, UndeclaredOutcome};
#[cfg(feature = "serde")]
pub use event::JsonLinesWriter;
pub use event::{Event, EventKind, EventReceiver};
pub use executor::{
    Controller, DEFAULT_EVENT_CAPACITY, DEFAULT_PREEMPT_DEADLINE, ExecutionHandle, Executor,
    Finished,
};
pub use goal::{GoalEvent, GoalLifecycle, GoalStatus};
pub use machine::{StateMachine, StateMachineBuilder};
pub use outcome::{Outcome, outcomes};
pub use state::{Child, FnState, State};
pub use structure::{
    Exercised, KeyInfo, StructureNode, TransitionInfo, to_dot, to_dot_exercised, to_mermaid,
    to_mermaid_exercised,
};
pub use userdata::{AnyValue, Key, KeySpec, Userdata, UserdataError, Value, ValueType};
pub use written::WrittenValue;

/// The README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
mod readme {}

/// Re-exported so states need no direct dependency to implement [`State`].
pub use async_trait::async_trait;
/// Re-exported: the token type of [`Context::cancel_token`].
pub use tokio_util::sync::CancellationToken;
