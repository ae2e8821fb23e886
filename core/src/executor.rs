//! [`Executor`]: runs a machine (any [`State`]) with initial userdata on tokio and hands back
//! an [`ExecutionHandle`] to preempt, pause, resume, watch and await it.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::AtomicU32;
use std::task::{Context as TaskContext, Poll};
use std::time::Duration;

use tokio::task::JoinHandle;
use tokio_util::sync::CancellationToken;

use crate::activation::{Activation, Later, Slot, activate_state};
use crate::cancel::{CancelCount, SoftCancel};
use crate::clock::Clock;
use crate::context::{Declared, Failure, PauseGate, Run, Scope};
use crate::error::{BuildError, ExecError, KeyTypeConflict, StateError};
use crate::event::{EventBus, EventKind, EventReceiver, WeakEventBus};
use crate::outcome::Outcome;
use crate::state::State;
use crate::structure::StructureNode;
use crate::userdata::Userdata;

/// How long a preempted state may take to return before its future is dropped, by default.
pub const DEFAULT_PREEMPT_DEADLINE: Duration = Duration::from_secs(5);

/// How many events a receiver may fall behind before it loses some, by default.
pub const DEFAULT_EVENT_CAPACITY: usize = 4096;

/// Runs a root state (usually a [`StateMachine`](crate::StateMachine)).
///
/// ```
/// # use roomtour_core::{Executor, FnState, Outcome, StateMachine};
/// # #[tokio::main(flavor = "current_thread")]
/// # async fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let machine = StateMachine::builder("HELLO")
///     .outcomes(["done"])
///     .add("SAY", FnState::new(["ok"], |_| Ok(Outcome::from("ok"))), [("ok", "done")])
///     .build()?;
/// let finished = Executor::new(machine).spawn()?.await?;
/// assert_eq!(finished.outcome?, "done");
/// # Ok(()) }
/// ```
pub struct Executor<S> {
    root: S,
    name: Arc<str>,
    userdata: Userdata,
    events: EventBus,
    preempt_deadline: Duration,
    clock: Option<Arc<dyn Clock>>,
}

impl<S: State + 'static> Executor<S> {
    /// An executor for `root`, with empty userdata.
    pub fn new(root: S) -> Self {
        let name: Arc<str> = root.name().unwrap_or("ROOT").into();
        Executor {
            root,
            name,
            userdata: Userdata::new(),
            events: EventBus::new(DEFAULT_EVENT_CAPACITY),
            preempt_deadline: DEFAULT_PREEMPT_DEADLINE,
            clock: None,
        }
    }

    /// The root's name in state paths (default: the root's [`State::name`], else `ROOT`).
    pub fn with_name(mut self, name: impl Into<Arc<str>>) -> Self {
        self.name = name.into();
        self
    }

    /// The initial userdata.
    pub fn with_userdata(mut self, userdata: Userdata) -> Self {
        self.userdata = userdata;
        self
    }

    /// How long a preempted state may take to return before its future is dropped.
    pub fn with_preempt_deadline(mut self, deadline: Duration) -> Self {
        self.preempt_deadline = deadline;
        self
    }

    /// How far a receiver may fall behind before it loses events. Receivers made before this
    /// call are dropped from the stream, so call it first.
    pub fn with_event_capacity(mut self, capacity: usize) -> Self {
        self.events = EventBus::new(capacity);
        self
    }

    /// The robot's clock: every event then carries its time as [`Event::sim_time`](crate::Event)
    /// (simulated time in a simulator), stamped when the event happens.
    pub fn with_clock(mut self, clock: Arc<dyn Clock>) -> Self {
        self.clock = Some(clock);
        self
    }

    /// Subscribes to the run's events; subscribe before [`Executor::spawn`] to see them all.
    pub fn events(&self) -> EventReceiver {
        self.events.subscribe()
    }

    /// The root's structure.
    pub fn structure(&self) -> StructureNode {
        self.root.describe(&self.name)
    }

    /// Checks the root's input keys against the initial userdata.
    pub fn check(&self) -> Result<(), BuildError> {
        for key in self.root.input_keys() {
            let Some(value) = self.userdata.value(key.name()) else {
                let state = match key.origin() {
                    Some(o) => format!("{}/{o}", self.name),
                    None => self.name.to_string(),
                };
                return Err(BuildError::KeyNotWritten {
                    key: key.name().to_string(),
                    type_name: key.value_type().name(),
                    state,
                });
            };
            if value.value_type() != key.value_type() {
                return Err(BuildError::KeyTypeMismatch(Box::new(KeyTypeConflict {
                    container: self.name.to_string(),
                    key: key.name().to_string(),
                    first: "initial userdata".into(),
                    first_type: value.value_type().name(),
                    second: key.origin().unwrap_or(&self.name).to_string(),
                    second_type: key.value_type().name(),
                })));
            }
        }
        Ok(())
    }

    fn prepare(self) -> (Prepared<S>, Controller) {
        let pause = Arc::new(PauseGate::default());
        let cancels = Arc::new(CancelCount::default());
        let soft = Arc::new(SoftCancel::default());
        let token = CancellationToken::new();
        let controller = Controller {
            name: self.name.clone(),
            pause: pause.clone(),
            cancels: cancels.clone(),
            soft: soft.clone(),
            token: token.clone(),
            events: self.events.weak(),
        };
        if let Some(clock) = self.clock {
            self.events.set_clock(clock);
        }
        let run = Run {
            events: self.events,
            pause,
            cancels,
            soft,
            preempt_deadline: self.preempt_deadline,
            steps: AtomicU32::new(0),
            failure: std::sync::Mutex::new(None),
        };
        let prepared = Prepared {
            root: self.root,
            name: self.name,
            userdata: self.userdata,
            run,
            token,
        };
        (prepared, controller)
    }

    /// Checks the inputs and runs the root in the current task, to its end.
    pub async fn run(self) -> Result<Finished<S>, BuildError> {
        self.check()?;
        let (prepared, _controller) = self.prepare();
        Ok(prepared.run().await)
    }
}

impl<S: State + Send + 'static> Executor<S> {
    /// Checks the inputs and spawns the run on the current tokio runtime (current-thread or
    /// multi-thread).
    pub fn spawn(self) -> Result<ExecutionHandle<S>, BuildError> {
        self.check()?;
        let structure = self.structure();
        let (prepared, controller) = self.prepare();
        let join = tokio::spawn(prepared.run());
        Ok(ExecutionHandle {
            join,
            controller,
            structure,
        })
    }
}

struct Prepared<S> {
    root: S,
    name: Arc<str>,
    userdata: Userdata,
    run: Run,
    token: CancellationToken,
}

impl<S: State> Prepared<S> {
    async fn run(mut self) -> Finished<S> {
        self.run.events.start();
        self.run
            .events
            .emit_now(self.name.to_string(), EventKind::Started);
        let outcomes = self.root.outcomes();
        let declared = Declared {
            inputs: self.root.input_keys(),
            outputs: self.root.output_keys(),
        };
        let slot = Slot {
            name: &self.name,
            remap: &[],
            outcomes: &outcomes,
            declared: &declared,
            awaits: None,
        };
        let activation = Activation {
            run: &self.run,
            parent_path: None,
            parent_scope: &Scope::ROOT,
            userdata: &mut self.userdata,
            token: &self.token,
            state: &mut self.root,
            slot,
        };
        let (outcome, _) = activate_state(activation, Later::NotStarted).await;
        self.run.events.emit_now(
            self.name.to_string(),
            EventKind::Finished {
                outcome: outcome.as_ref().ok().cloned(),
            },
        );
        Finished {
            outcome,
            failure: self.run.failure(),
            userdata: self.userdata,
            root: self.root,
        }
    }
}

/// The end of a run: the outcome (or the error that ended it), the final userdata and the
/// root, which can be run again.
#[derive(Debug)]
pub struct Finished<S> {
    /// The root's outcome, or the error of the state that failed.
    pub outcome: Result<Outcome, StateError>,
    /// The latest state that ended `aborted`, `timed_out` or `preempted`, failed, or explained
    /// its outcome: why the run ended as it did when that is not the outcome hoped for.
    pub failure: Option<Failure>,
    /// The userdata at the end.
    pub userdata: Userdata,
    /// The root state, ready to run again.
    pub root: S,
}

/// Controls a run from anywhere (cheap to clone): cancel the active state, preempt, pause,
/// resume, events.
#[derive(Clone)]
pub struct Controller {
    name: Arc<str>,
    pause: Arc<PauseGate>,
    cancels: Arc<CancelCount>,
    soft: Arc<SoftCancel>,
    token: CancellationToken,
    events: WeakEventBus,
}

impl Controller {
    /// The hard stop: asks the whole run to stop. The active states get the request, whatever
    /// has not returned by the preempt deadline is dropped, and every container ends
    /// `preempted` at once, so the run ends with `preempted`.
    pub fn preempt(&self) {
        self.cancels.cancel(&self.token);
    }

    /// The soft cancel: cancels only the active leaf state (in a [`Concurrence`]
    /// (crate::Concurrence), the active leaf of every branch). It gets the request and the
    /// preempt deadline like a preempt, ends `preempted`, and its machine then follows that
    /// state's `preempted` transition, so a mission can route a cancel to a clean-up state
    /// (a nested machine without one ends `preempted`, and its parent follows the nested
    /// machine's). Between two states (e.g. while paused), the next state to start is
    /// cancelled.
    pub fn cancel_state(&self) {
        self.events
            .emit_now(self.name.to_string(), EventKind::CancelRequested);
        self.soft.request(&self.cancels);
    }

    /// Whether a preempt was requested.
    pub fn is_preempt_requested(&self) -> bool {
        self.token.is_cancelled()
    }

    /// Pauses the run: states stop at their next pause point (every state boundary).
    pub fn pause(&self) {
        if self.pause.set(true) {
            self.events
                .emit_now(self.name.to_string(), EventKind::Paused);
        }
    }

    /// Resumes a paused run.
    pub fn resume(&self) {
        if self.pause.set(false) {
            self.events
                .emit_now(self.name.to_string(), EventKind::Resumed);
        }
    }

    /// Whether the run is paused.
    pub fn is_paused(&self) -> bool {
        self.pause.is_paused()
    }

    /// Subscribes to the run's events from now on (empty if the run has ended).
    pub fn events(&self) -> EventReceiver {
        self.events.subscribe()
    }
}

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("name", &self.name)
            .field("paused", &self.is_paused())
            .finish_non_exhaustive()
    }
}

/// A spawned run. Await it (or [`ExecutionHandle::join`]) for the [`Finished`] run.
pub struct ExecutionHandle<S> {
    join: JoinHandle<Finished<S>>,
    controller: Controller,
    structure: StructureNode,
}

impl<S> ExecutionHandle<S> {
    /// See [`Controller::preempt`].
    pub fn preempt(&self) {
        self.controller.preempt();
    }

    /// See [`Controller::cancel_state`].
    pub fn cancel_state(&self) {
        self.controller.cancel_state();
    }

    /// See [`Controller::pause`].
    pub fn pause(&self) {
        self.controller.pause();
    }

    /// See [`Controller::resume`].
    pub fn resume(&self) {
        self.controller.resume();
    }

    /// See [`Controller::events`].
    pub fn events(&self) -> EventReceiver {
        self.controller.events()
    }

    /// The structure of what runs.
    pub fn structure(&self) -> &StructureNode {
        &self.structure
    }

    /// A controller to keep after the handle is awaited or moved.
    pub fn controller(&self) -> Controller {
        self.controller.clone()
    }

    /// Whether the run has ended.
    pub fn is_finished(&self) -> bool {
        self.join.is_finished()
    }

    /// Waits for the end of the run.
    pub async fn join(self) -> Result<Finished<S>, ExecError> {
        self.await
    }
}

impl<S> Future for ExecutionHandle<S> {
    type Output = Result<Finished<S>, ExecError>;

    fn poll(mut self: Pin<&mut Self>, cx: &mut TaskContext<'_>) -> Poll<Self::Output> {
        Pin::new(&mut self.join)
            .poll(cx)
            .map(|r| r.map_err(|e| ExecError::Join(e.to_string())))
    }
}

impl<S> std::fmt::Debug for ExecutionHandle<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExecutionHandle")
            .field("controller", &self.controller)
            .finish_non_exhaustive()
    }
}
