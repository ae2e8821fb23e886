//! One activation of a state, the heart of the executor: the boundary (yield, pause,
//! preemption), `enter`, the state's `execute_now` or its future guarded by the preempt
//! deadline, the outcome check and `outcome`/`error`/`exit`; and [`Context`]'s methods that
//! run children through it.

use std::future::Future;
use std::sync::Arc;
use std::task::Poll;

use futures_util::FutureExt as _;
use tokio_util::sync::CancellationToken;
use tracing::Instrument;

use crate::cancel::Node;
use crate::context::{Context, Declared, PathRef, Run, Scope};
use crate::error::StateError;
use crate::event::EventKind;
use crate::outcome::Outcome;
use crate::state::{Child, State, join};
use crate::userdata::Userdata;

/// Emits `Exit { dropped: true }` if the activation is dropped before it finished.
struct ExitOnDrop<'a> {
    run: &'a Run,
    path: &'a PathRef<'a>,
    armed: bool,
}

impl Drop for ExitOnDrop<'_> {
    fn drop(&mut self) {
        if self.armed {
            self.run
                .events
                .emit(self.path, || EventKind::Exit { dropped: true });
        }
    }
}

/// Polls `fut` until it ends; if `token` is cancelled first, gives it the preempt deadline
/// and drops it when the deadline passes (`None`). Emits `preempt_requested` when it sees the
/// request while the state is still running, and `preempt_done` when a preempted state ends
/// (also when the state noticed the request itself).
async fn guarded<F: Future>(
    fut: F,
    node: &Node<'_>,
    run: &Run,
    path: &PathRef<'_>,
) -> Option<F::Output> {
    let mut fut = std::pin::pin!(fut);
    // Fast path: most quick states finish on their first poll; only a state that is still
    // running needs to be raced against the preempt request.
    let first = std::future::poll_fn(|cx| Poll::Ready(fut.as_mut().poll(cx))).await;
    let out = match first {
        Poll::Ready(out) => Some(out),
        Poll::Pending => loop {
            tokio::select! {
                biased;
                out = &mut fut => break Some(out),
                // A preempt of its container (or above) reaches its own token too.
                _ = node.parent().cancelled() => break None,
                // A soft cancel: a leaf takes it, a container lets its children take it.
                _ = run.soft.requested() => {
                    if node.is_leaf() {
                        run.cancel(node.token());
                        run.soft.serve();
                        break None;
                    }
                }
            }
        },
    };
    if let Some(out) = out {
        if run.is_cancelled(node.current()) {
            run.events.emit(path, || EventKind::PreemptRequested);
            run.events
                .emit(path, || EventKind::PreemptDone { dropped: false });
        }
        return Some(out);
    }
    run.events.emit(path, || EventKind::PreemptRequested);
    match tokio::time::timeout(run.preempt_deadline, fut).await {
        Ok(out) => {
            run.events
                .emit(path, || EventKind::PreemptDone { dropped: false });
            Some(out)
        }
        Err(_) => {
            run.events
                .emit(path, || EventKind::PreemptDone { dropped: true });
            None
        }
    }
}

/// What [`activate_now`] could not finish: the activation then continues in
/// [`activate_state`] from there.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Later {
    /// Nothing happened yet (it is time to yield, the run is paused, or tracing wants a span
    /// around the whole activation).
    NotStarted,
    /// `enter` was emitted and the state's `execute_now` returned `None`: `execute` is next.
    Entered,
}

/// The result of trying to run an activation without awaiting.
pub(crate) enum Now {
    /// The activation ended (its events are emitted); with the position of the outcome among
    /// the state's declared outcomes (`None` for an undeclared `preempted`).
    Done(Result<Outcome, StateError>, Option<usize>),
    /// It needs [`activate_state`], from this point.
    Later(Later),
}

/// The borrowed things one activation of a state runs with.
pub(crate) struct Activation<'a> {
    pub(crate) run: &'a Run,
    pub(crate) parent_path: Option<&'a PathRef<'a>>,
    pub(crate) parent_scope: &'a Scope<'a>,
    pub(crate) userdata: &'a mut crate::userdata::Userdata,
    pub(crate) token: &'a CancellationToken,
    pub(crate) state: &'a mut dyn State,
    pub(crate) slot: Slot<'a>,
}

impl<'a> Activation<'a> {
    /// The activation of `child` inside a container.
    #[inline]
    pub(crate) fn of_child(
        run: &'a Run,
        parent_path: &'a PathRef<'a>,
        parent_scope: &'a Scope<'a>,
        userdata: &'a mut crate::userdata::Userdata,
        token: &'a CancellationToken,
        child: &'a mut Child,
    ) -> Self {
        let Child {
            name,
            state,
            remap,
            outcomes,
            declared,
            awaits,
            written: _,
        } = child;
        Activation {
            run,
            parent_path: Some(parent_path),
            parent_scope,
            userdata,
            token,
            state: &mut **state,
            slot: Slot {
                name,
                remap,
                outcomes,
                declared,
                awaits: Some(awaits),
            },
        }
    }
}

/// What an activation needs to know about the state besides the state itself.
pub(crate) struct Slot<'a> {
    pub(crate) name: &'a str,
    pub(crate) remap: &'a [(Arc<str>, Arc<str>)],
    pub(crate) outcomes: &'a [Outcome],
    pub(crate) declared: &'a Declared,
    /// The container's note that this state's last activation awaited (none for the root).
    pub(crate) awaits: Option<&'a mut bool>,
}

/// Runs an activation without awaiting, as far as it can: the whole of it when the state
/// finishes in [`State::execute_now`] and nothing at the boundary needs to wait. Containers
/// that run children one after another call it first, so that an instant child costs neither
/// a boxed future nor the activation's own future; if it returns [`Now::Later`] they await
/// [`activate_state`] from there.
#[inline]
pub(crate) fn activate_now(act: &mut Activation<'_>) -> Now {
    let run = act.run;
    if act.slot.awaits.as_deref() == Some(&true)
        || run.pause.is_paused()
        || run.events.tracing()
        || !run.tick_unless_yield()
    {
        return Now::Later(Later::NotStarted);
    }
    if run.stops_at_boundary(act.token) {
        return Now::Done(Ok(Outcome::PREEMPTED), None);
    }
    let path = PathRef {
        name: act.slot.name,
        parent: act.parent_path,
    };
    // Asked once for the whole activation.
    let observed = run.events.observed();
    if observed {
        run.events.emit_now(path.to_string(), EventKind::Enter);
    }
    let now = {
        let mut ctx = Context {
            userdata: act.userdata,
            run,
            token: act.token,
            path,
            scope: Scope {
                remap: act.slot.remap,
                parent: Some(act.parent_scope),
            },
            declared: act.slot.declared,
            reason: None,
            node: None,
        };
        let out = act.state.execute_now(&mut ctx);
        (out, ctx.reason)
    };
    match now {
        (Some(out), reason) => {
            noticed_preempt(run, act.token, &path);
            let (result, position) =
                finish(run, &path, act.slot.outcomes, Some(out), observed, reason);
            Now::Done(result, position)
        }
        (None, _) => {
            if let Some(awaits) = act.slot.awaits.as_deref_mut() {
                *awaits = true;
            }
            Now::Later(Later::Entered)
        }
    }
}

/// An instant activation has no await point, so a preempt request can only have come in
/// while it ran: report it as seen and done.
#[inline]
fn noticed_preempt(run: &Run, token: &CancellationToken, path: &PathRef<'_>) {
    if run.is_cancelled(token) {
        preempt_seen(run, path);
    }
}

#[cold]
fn preempt_seen(run: &Run, path: &PathRef<'_>) {
    run.events.emit(path, || EventKind::PreemptRequested);
    run.events
        .emit(path, || EventKind::PreemptDone { dropped: false });
}

/// One activation of a state: the heart of the executor. At the boundary it yields to the
/// runtime now and then and honours pause and preemption; then it emits `enter`, runs the
/// state (its `execute_now`, else its future guarded by the preempt deadline), checks the
/// outcome and emits `outcome`/`error` and `exit`. `from` says where [`activate_now`] left
/// off ([`Later::NotStarted`] when it was not called). Also gives the position of the outcome
/// among the state's declared outcomes.
pub(crate) async fn activate_state(
    act: Activation<'_>,
    from: Later,
) -> (Result<Outcome, StateError>, Option<usize>) {
    let Activation {
        run,
        parent_path,
        parent_scope,
        userdata,
        token,
        state,
        slot,
    } = act;
    if from == Later::NotStarted {
        if run.tick() {
            // Instant states could otherwise loop without ever giving the runtime back.
            tokio::task::yield_now().await;
        }
        if run.pause.is_paused() {
            tokio::select! {
                _ = run.pause.wait() => {}
                _ = token.cancelled() => {}
            }
        }
        if run.stops_at_boundary(token) {
            return (Ok(Outcome::PREEMPTED), None);
        }
    }
    let Slot {
        name,
        remap,
        outcomes,
        declared,
        awaits,
    } = slot;
    let path = PathRef {
        name,
        parent: parent_path,
    };
    let scope = Scope {
        remap,
        parent: Some(parent_scope),
    };
    if from == Later::NotStarted {
        run.events.emit(&path, || EventKind::Enter);
    }
    let mut exit = ExitOnDrop {
        run,
        path: &path,
        armed: true,
    };
    let span = if run.events.tracing() {
        tracing::debug_span!("state", path = %path)
    } else {
        tracing::Span::none()
    };
    let now = match from {
        Later::Entered => None,
        Later::NotStarted => {
            let mut ctx = Context {
                userdata: &mut *userdata,
                run,
                token,
                path,
                scope,
                declared,
                reason: None,
                node: None,
            };
            let now = if span.is_disabled() {
                state.execute_now(&mut ctx)
            } else {
                let _entered = span.enter();
                state.execute_now(&mut ctx)
            };
            now.map(|out| (out, ctx.reason))
        }
    };
    if let Some(awaits) = awaits {
        *awaits = now.is_none();
    }
    let result = match now {
        Some((out, reason)) => {
            noticed_preempt(run, token, &path);
            (Some(out), reason)
        }
        None => {
            // An activation that awaits has a token of its own (made when first asked for),
            // so that a soft cancel can reach it without its container (see `crate::cancel`).
            let node = Node::new(token);
            let mut ctx = Context {
                userdata,
                run,
                token,
                path,
                scope,
                declared,
                reason: None,
                node: Some(&node),
            };
            let out = if span.is_disabled() {
                guarded(state.execute(&mut ctx), &node, run, &path).await
            } else {
                guarded(state.execute(&mut ctx).instrument(span), &node, run, &path).await
            };
            (out, ctx.reason)
        }
    };
    exit.armed = false;
    let (result, reason) = result;
    finish(run, &path, outcomes, result, run.events.observed(), reason)
}

/// The end of an activation: checks the outcome and emits `outcome`/`error` and `exit`.
/// `None`: the state's future was dropped at the preempt deadline. Also gives the position of
/// the outcome among the declared ones. `observed`: whether events are wanted; `reason`: what
/// the state gave with [`Context::explain`].
#[inline(always)]
fn finish(
    run: &Run,
    path: &PathRef<'_>,
    outcomes: &[Outcome],
    result: Option<Result<Outcome, StateError>>,
    observed: bool,
    reason: Option<String>,
) -> (Result<Outcome, StateError>, Option<usize>) {
    match result {
        // The usual end, kept small: a declared outcome, maybe nobody listening.
        Some(Ok(outcome)) => match outcomes.iter().position(|o| *o == outcome) {
            Some(i) => {
                if reason.is_some() || is_failure(&outcome) {
                    run.record_failure(path.to_string(), outcome.as_str(), reason.clone());
                }
                if observed {
                    emit_outcome(run, path, &outcome, reason);
                }
                (Ok(outcome), Some(i))
            }
            None => (
                finish_unusual(run, path, outcomes, Some(Ok(outcome)), reason),
                None,
            ),
        },
        other => (finish_unusual(run, path, outcomes, other, reason), None),
    }
}

/// Outcomes that say something went wrong, recorded for the run's [`crate::Failure`].
#[inline]
fn is_failure(outcome: &Outcome) -> bool {
    let s = outcome.as_str();
    s == Outcome::ABORTED.as_str() || s == Outcome::TIMED_OUT.as_str() || outcome.is_preempted()
}

fn emit_outcome(run: &Run, path: &PathRef<'_>, outcome: &Outcome, reason: Option<String>) {
    run.events.emit(path, || EventKind::Outcome {
        outcome: outcome.clone(),
        reason,
    });
    run.events.emit(path, || EventKind::Exit { dropped: false });
}

/// [`finish`] for a dropped future, `preempted`, an undeclared outcome or an error.
#[cold]
#[inline(never)]
fn finish_unusual(
    run: &Run,
    path: &PathRef<'_>,
    outcomes: &[Outcome],
    result: Option<Result<Outcome, StateError>>,
    reason: Option<String>,
) -> Result<Outcome, StateError> {
    let result = match result {
        None => {
            run.record_failure(
                path.to_string(),
                Outcome::PREEMPTED.as_str(),
                Some("preempted, and dropped at the preempt deadline".to_string()),
            );
            run.events.emit(path, || EventKind::Exit { dropped: true });
            return Ok(Outcome::PREEMPTED);
        }
        Some(Ok(outcome)) => {
            if outcomes.contains(&outcome) || outcome.is_preempted() {
                Ok(outcome)
            } else {
                Err(StateError::UndeclaredOutcome(Box::new(
                    crate::error::UndeclaredOutcome {
                        outcome: outcome.to_string(),
                        declared: join(outcomes),
                    },
                )))
            }
        }
        Some(Err(e)) => Err(e),
    };
    match result {
        Ok(outcome) => {
            if reason.is_some() || is_failure(&outcome) {
                run.record_failure(path.to_string(), outcome.as_str(), reason.clone());
            }
            emit_outcome(run, path, &outcome, reason);
            Ok(outcome)
        }
        Err(e) => {
            let e = match e {
                e @ StateError::At { .. } => e,
                e => {
                    run.record_failure(path.to_string(), "error", Some(e.to_string()));
                    StateError::At {
                        path: path.to_string(),
                        source: Box::new(e),
                    }
                }
            };
            run.events.emit(path, || EventKind::Error {
                message: e.to_string(),
            });
            run.events.emit(path, || EventKind::Exit { dropped: false });
            Err(e)
        }
    }
}

impl<'a> Context<'a> {
    /// Runs a child state (a container's step): enter event, the child's future guarded by
    /// this activation's preemption with the deadline, outcome check, exit event.
    pub fn run_child<'s>(
        &'s mut self,
        child: &'s mut Child,
    ) -> impl Future<Output = Result<Outcome, StateError>> + Send + 's {
        self.run_child_later(child, Later::NotStarted)
            .map(|(result, _)| result)
    }

    /// Runs a child without awaiting if it can (see [`activate_now`]); on
    /// [`Now::Later`], continue with [`Context::run_child_later`]. The `run_child!` macro of
    /// the containers does both.
    #[inline]
    pub(crate) fn run_child_now(&mut self, child: &mut Child) -> Now {
        let token = self.token();
        activate_now(&mut self.child_activation(child, token))
    }

    /// Runs (the rest of) a child's activation from where [`Context::run_child_now`] left it;
    /// also gives the position of the outcome among the child's declared outcomes.
    pub(crate) fn run_child_later<'s>(
        &'s mut self,
        child: &'s mut Child,
        from: Later,
    ) -> impl Future<Output = (Result<Outcome, StateError>, Option<usize>)> + Send + 's {
        let token = self.token();
        activate_state(self.child_activation(child, token), from)
    }

    /// Like [`Context::run_child`], but the child is preempted through `token` (make it with
    /// [`Context::child_token`]; cancel it with [`Context::request_preempt`]).
    pub fn run_child_with_token<'s>(
        &'s mut self,
        child: &'s mut Child,
        token: &'s CancellationToken,
    ) -> impl Future<Output = Result<Outcome, StateError>> + Send + 's {
        activate_state(self.child_activation(child, token), Later::NotStarted)
            .map(|(result, _)| result)
    }

    /// One activation of `child` under this one, on this activation's userdata.
    #[inline]
    fn child_activation<'s>(
        &'s mut self,
        child: &'s mut Child,
        token: &'s CancellationToken,
    ) -> Activation<'s> {
        if let Some(node) = self.node {
            node.mark_container();
        }
        Activation::of_child(
            self.run,
            &self.path,
            &self.scope,
            self.userdata,
            token,
            child,
        )
    }

    /// Runs a child on its own userdata (for concurrent children; see
    /// [`Context::userdata_copy`] and [`Context::merge_userdata`]).
    pub fn run_child_in<'s>(
        &'s self,
        child: &'s mut Child,
        userdata: &'s mut Userdata,
        token: &'s CancellationToken,
    ) -> impl Future<Output = Result<Outcome, StateError>> + Send + 's {
        if let Some(node) = self.node {
            node.mark_container();
        }
        activate_state(
            Activation::of_child(self.run, &self.path, &self.scope, userdata, token, child),
            Later::NotStarted,
        )
        .map(|(result, _)| result)
    }
}
