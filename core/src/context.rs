//! The [`Context`] a state runs in: its view of the userdata (remapped, access-checked), its
//! cancellation, the pause gate and the event stream.

use std::fmt;
use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Duration;

use tokio::sync::Notify;
use tokio_util::sync::CancellationToken;

use crate::cancel::{CancelCount, Node, SoftCancel};
use crate::event::{EventBus, EventKind};
use crate::userdata::{AnyValue, Key, KeySpec, Userdata, UserdataError, Value};
use crate::written::WrittenValue;

/// What every activation of one run shares. The run's task owns it (and with it the event
/// sender, so the stream ends with the run); controllers share only [`Control`].
pub(crate) struct Run {
    pub(crate) events: EventBus,
    pub(crate) pause: Arc<PauseGate>,
    pub(crate) cancels: Arc<CancelCount>,
    /// Soft cancel requests.
    pub(crate) soft: Arc<SoftCancel>,
    pub(crate) preempt_deadline: Duration,
    /// Activations so far (approximately: all of a run's activations share one task).
    pub(crate) steps: AtomicU32,
    /// The latest failure-like end of a state (see [`Failure`]): what the run reports as
    /// the reason when it ends with an outcome other than the one hoped for.
    pub(crate) failure: std::sync::Mutex<Option<Failure>>,
}

/// Why a state ended the way it did: the latest state that ended `aborted`, `timed_out` or
/// `preempted`, failed with an error, or gave a reason ([`Context::explain`]). A container
/// that ends that way because its child did keeps the child's, more precise, record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    /// The state's full path, e.g. `CLEAN_BUILDING/CHANGE_TOOL`.
    pub path: String,
    /// Its outcome (`error` when it failed with an error).
    pub outcome: String,
    /// The reason it gave, or the error's message.
    pub reason: Option<String>,
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let state = self.path.rsplit('/').next().unwrap_or(&self.path);
        match &self.reason {
            Some(reason) => write!(f, "{state}: {reason}"),
            None => write!(f, "{state} ended `{}`", self.outcome),
        }
    }
}

impl Run {
    /// Records a failure-like end of the state at `path` (see [`Failure`]).
    #[cold]
    pub(crate) fn record_failure(&self, path: String, outcome: &str, reason: Option<String>) {
        let Ok(mut slot) = self.failure.lock() else {
            return;
        };
        // A container ending because its child did: the child's record says more.
        let from_child = slot.as_ref().is_some_and(|f| {
            reason.is_none()
                && f.path.len() > path.len()
                && f.path.starts_with(&path)
                && f.path.as_bytes()[path.len()] == b'/'
        });
        if !from_child {
            *slot = Some(Failure {
                path,
                outcome: outcome.to_string(),
                reason,
            });
        }
    }

    /// The latest failure record.
    pub(crate) fn failure(&self) -> Option<Failure> {
        self.failure.lock().ok().and_then(|f| f.clone())
    }
}

/// A run yields to the runtime once per this many activations (states that await yield
/// anyway). A yield is a trip through the scheduler and its I/O driver (a system call), so
/// not every few activations: 512 instant activations take some 30 µs.
const YIELD_EVERY: u32 = 512;

impl Run {
    /// Counts an activation; true when it is time to yield to the runtime.
    #[inline]
    pub(crate) fn tick(&self) -> bool {
        // A load and a store, not an atomic add: the count need not be exact.
        let n = self.steps.load(Ordering::Relaxed).wrapping_add(1);
        self.steps.store(n, Ordering::Relaxed);
        n.is_multiple_of(YIELD_EVERY)
    }

    /// Counts an activation unless it is time to yield to the runtime (then false, and the
    /// activation is left for [`Run::tick`]).
    #[inline]
    pub(crate) fn tick_unless_yield(&self) -> bool {
        let n = self.steps.load(Ordering::Relaxed).wrapping_add(1);
        if n.is_multiple_of(YIELD_EVERY) {
            return false;
        }
        self.steps.store(n, Ordering::Relaxed);
        true
    }

    #[inline]
    pub(crate) fn is_cancelled(&self, token: &CancellationToken) -> bool {
        self.cancels.any() && token.is_cancelled()
    }

    pub(crate) fn cancel(&self, token: &CancellationToken) {
        self.cancels.cancel(token);
    }

    /// Whether a state about to start under `token` ends `preempted` at once: its token was
    /// cancelled (a preempt) or a soft cancel is pending (it came between two states).
    #[inline]
    pub(crate) fn stops_at_boundary(&self, token: &CancellationToken) -> bool {
        self.cancels.any() && (token.is_cancelled() || self.soft.take_unserved())
    }
}

/// Preempts one child activation: its token (pass it to [`Context::run_child_with_token`] or
/// [`Context::run_child_in`]) and the way to cancel it.
#[derive(Clone)]
pub struct PreemptHandle {
    token: CancellationToken,
    cancels: Arc<CancelCount>,
}

impl PreemptHandle {
    /// The child's token.
    pub fn token(&self) -> &CancellationToken {
        &self.token
    }

    /// Asks the child to stop (it gets the preempt deadline, then it is dropped).
    pub fn preempt(&self) {
        self.cancels.cancel(&self.token);
    }

    /// Whether it was asked to stop (directly or through its parents).
    pub fn is_preempted(&self) -> bool {
        self.token.is_cancelled()
    }
}

impl fmt::Debug for PreemptHandle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PreemptHandle")
            .field("preempted", &self.is_preempted())
            .finish()
    }
}

/// Pause flag plus a wake-up for those waiting on it.
#[derive(Default)]
pub(crate) struct PauseGate {
    paused: AtomicBool,
    notify: Notify,
}

impl PauseGate {
    pub(crate) fn set(&self, paused: bool) -> bool {
        let was = self.paused.swap(paused, Ordering::AcqRel);
        if !paused {
            self.notify.notify_waiters();
        }
        was != paused
    }

    #[inline]
    pub(crate) fn is_paused(&self) -> bool {
        self.paused.load(Ordering::Acquire)
    }

    /// Waits until not paused.
    pub(crate) async fn wait(&self) {
        loop {
            let notified = self.notify.notified();
            tokio::pin!(notified);
            // Register before checking, so a resume in between is not lost.
            notified.as_mut().enable();
            if !self.is_paused() {
                return;
            }
            notified.await;
        }
    }
}

/// A state's path, as a chain of borrowed names (formatted only when needed).
#[derive(Clone, Copy)]
pub(crate) struct PathRef<'a> {
    pub(crate) name: &'a str,
    pub(crate) parent: Option<&'a PathRef<'a>>,
}

impl fmt::Display for PathRef<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(parent) = self.parent {
            write!(f, "{parent}/")?;
        }
        f.write_str(self.name)
    }
}

/// The remapping chain from a state's key names up to the top-level names.
#[derive(Clone, Copy)]
pub(crate) struct Scope<'a> {
    pub(crate) remap: &'a [(Arc<str>, Arc<str>)],
    pub(crate) parent: Option<&'a Scope<'a>>,
}

impl Scope<'_> {
    pub(crate) const ROOT: Scope<'static> = Scope {
        remap: &[],
        parent: None,
    };

    /// The top-level name of `name`.
    fn resolve<'s>(&'s self, name: &'s str) -> &'s str {
        let mut name = name;
        let mut scope = Some(self);
        while let Some(s) = scope {
            if let Some((_, to)) = s.remap.iter().find(|(from, _)| from.as_ref() == name) {
                name = to;
            }
            scope = s.parent;
        }
        name
    }
}

/// A state's declared keys.
#[derive(Debug, Clone, Default)]
pub(crate) struct Declared {
    pub(crate) inputs: Vec<KeySpec>,
    pub(crate) outputs: Vec<KeySpec>,
}

impl Declared {
    fn readable(&self, name: &str) -> bool {
        self.inputs.iter().any(|k| k.name() == name) || self.writable(name).is_some()
    }
    pub(crate) fn writable(&self, name: &str) -> Option<&KeySpec> {
        self.outputs.iter().find(|k| k.name() == name)
    }
}

/// What a running state sees: its userdata (through its declared, remapped keys), its
/// preemption, the pause gate and the event stream. Containers also run their children
/// through it ([`Context::run_child`]).
pub struct Context<'a> {
    pub(crate) userdata: &'a mut Userdata,
    pub(crate) run: &'a Run,
    pub(crate) token: &'a CancellationToken,
    pub(crate) path: PathRef<'a>,
    pub(crate) scope: Scope<'a>,
    pub(crate) declared: &'a Declared,
    /// Why this activation ends as it does ([`Context::explain`]).
    pub(crate) reason: Option<String>,
    /// Its own cancellation, when it may wait (none while it runs without awaiting).
    pub(crate) node: Option<&'a Node<'a>>,
}

impl<'a> Context<'a> {
    /// The token to check (not to wait on): its own if made, else its container's, which a
    /// token of its own would follow.
    #[inline]
    fn current_token(&self) -> &'a CancellationToken {
        match self.node {
            Some(node) => node.current(),
            None => self.token,
        }
    }

    /// This activation's token: its own when it may wait (so that a soft cancel reaches it
    /// alone), else its container's.
    #[inline]
    pub(crate) fn token(&self) -> &'a CancellationToken {
        match self.node {
            Some(node) => node.token(),
            None => self.token,
        }
    }

    /// Says why this activation ends as it is about to (e.g. why it returns `aborted`): the
    /// reason goes with the state's `outcome` event and, when the run ends other than hoped,
    /// into [`crate::Finished::failure`]. The last call wins.
    pub fn explain(&mut self, reason: impl Into<String>) {
        self.reason = Some(reason.into());
    }

    /// The full path of this state, e.g. `CLEAN_BUILDING/INSPECT_ROOM`.
    pub fn path(&self) -> String {
        self.path.to_string()
    }

    /// The value of `key` (an input or output key of this state), cloned.
    pub fn get<T: Value>(&self, key: &Key<T>) -> Result<T, UserdataError> {
        self.get_ref(key).cloned()
    }

    /// A reference to the value of `key` (an input or output key of this state).
    pub fn get_ref<T: Value>(&self, key: &Key<T>) -> Result<&T, UserdataError> {
        let name = self.readable(key.name())?;
        self.userdata.get_ref(name)
    }

    /// Whether `key` (an input or output key of this state) holds a value.
    pub fn contains(&self, name: &str) -> Result<bool, UserdataError> {
        let name = self.readable(name)?;
        Ok(self.userdata.contains(name))
    }

    /// The type-erased value named `name` (an input or output key of this state).
    pub fn value(&self, name: &str) -> Result<&AnyValue, UserdataError> {
        let resolved = self.readable(name)?;
        self.userdata
            .value(resolved)
            .ok_or_else(|| UserdataError::Missing {
                key: resolved.to_string(),
            })
    }

    /// Writes `key`, which must be an output key of this state.
    pub fn set<T: Value>(&mut self, key: &Key<T>, value: T) -> Result<(), UserdataError> {
        self.set_value(key.name(), AnyValue::new(value))
    }

    /// Writes a type-erased value to `name`, which must be an output key of this state with
    /// the value's type.
    pub fn set_value(&mut self, name: &str, value: AnyValue) -> Result<(), UserdataError> {
        let Some(spec) = self.declared.writable(name) else {
            return Err(UserdataError::UndeclaredWrite {
                state: self.path(),
                key: name.to_string(),
            });
        };
        if spec.value_type() != value.value_type() {
            return Err(UserdataError::WriteType {
                state: self.path(),
                key: name.to_string(),
                declared: spec.value_type().name(),
                found: value.value_type().name(),
            });
        }
        let resolved = self.scope.resolve(name);
        if self.run.events.observed() {
            let kind = EventKind::Write {
                key: resolved.to_string(),
                type_name: value.value_type().name().to_string(),
                value: WrittenValue::live(value.clone()),
            };
            self.run.events.emit_now(self.path(), kind);
        }
        self.userdata.insert_value(resolved, value);
        Ok(())
    }

    fn readable<'n>(&'n self, name: &'n str) -> Result<&'n str, UserdataError> {
        if !self.declared.readable(name) {
            return Err(UserdataError::UndeclaredRead {
                state: self.path(),
                key: name.to_string(),
            });
        }
        Ok(self.scope.resolve(name))
    }

    /// Whether this activation has been asked to stop. Long-running states should check it
    /// (or await [`Context::preempted`]) and return [`Outcome::PREEMPTED`] soon after.
    pub fn preempt_requested(&self) -> bool {
        self.run.is_cancelled(self.current_token())
    }

    /// Completes when this activation is asked to stop.
    pub fn preempted(&self) -> impl Future<Output = ()> + Send + 'a {
        self.token().cancelled()
    }

    /// A token that is cancelled when this activation is preempted; hand it to actions.
    /// Cancelling it yourself affects only what you gave it to.
    pub fn cancel_token(&self) -> CancellationToken {
        self.token().child_token()
    }

    /// How long a preempted state may take to return before it is dropped.
    pub fn preempt_deadline(&self) -> Duration {
        self.run.preempt_deadline
    }

    /// Whether the run is paused.
    pub fn is_paused(&self) -> bool {
        self.run.pause.is_paused()
    }

    /// Waits while the run is paused; returns early when this activation is preempted.
    /// Containers call it between states; long-running leaves may call it too.
    pub async fn pause_point(&self) {
        if !self.run.pause.is_paused() {
            return;
        }
        tokio::select! {
            _ = self.run.pause.wait() => {}
            _ = self.token().cancelled() => {}
        }
    }

    /// Emits an event for this state; `kind` is only called when somebody listens.
    pub fn emit(&self, kind: impl FnOnce() -> EventKind) {
        self.run.events.emit(&self.path, kind);
    }

    /// A fresh token for one child activation: cancelled when this activation is preempted,
    /// or on its own through [`Context::request_preempt`].
    pub fn child_token(&self) -> CancellationToken {
        self.token().child_token()
    }

    /// Asks the child running under `token` to stop.
    pub fn request_preempt(&self, token: &CancellationToken) {
        self.run.cancel(token);
    }

    /// A fresh child token with the means to preempt it later, even while the child's future
    /// holds this context (as `Timeout` and `Concurrence` need).
    pub fn preempt_handle(&self) -> PreemptHandle {
        PreemptHandle {
            token: self.token().child_token(),
            cancels: self.run.cancels.clone(),
        }
    }

    /// A copy of the whole userdata that records what is written to it.
    pub fn userdata_copy(&self) -> Userdata {
        self.userdata.tracked_copy()
    }

    /// Copies what was written to `copy` (made by [`Context::userdata_copy`]) back.
    pub fn merge_userdata(&mut self, copy: &mut Userdata) {
        self.userdata.merge_written(copy);
    }
}

impl fmt::Debug for Context<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Context")
            .field("path", &self.path.to_string())
            .finish_non_exhaustive()
    }
}
