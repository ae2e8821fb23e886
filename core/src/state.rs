//! The [`State`] trait, the [`Child`] slot containers keep their children in, and
//! [`FnState`] for quick synchronous states.

use std::future::Future;
use std::sync::Arc;
use std::task::Poll;

use async_trait::async_trait;
use tokio_util::sync::CancellationToken;
use tracing::Instrument;

use crate::context::{Context, Declared, PathRef, Run, Scope};
use crate::error::{BuildError, StateError};
use crate::event::EventKind;
use crate::outcome::Outcome;
use crate::structure::StructureNode;
use crate::userdata::KeySpec;

/// An async state: it runs until it returns one of its declared outcomes (or an error).
///
/// A state declares its outcomes and the userdata keys it reads and writes; the build-time
/// check uses them, and at run time the [`Context`] only lets the state touch those keys
/// (input keys are read-only). Every state may also return [`Outcome::PREEMPTED`] without
/// declaring it. Containers are states too.
///
/// `execute` may be called again after it returned (or after its future was dropped): each
/// call is a new activation and must behave as new.
#[async_trait]
pub trait State: Send {
    /// The outcomes this state may return.
    fn outcomes(&self) -> Vec<Outcome>;

    /// The keys it reads (read-only), in its own names.
    fn input_keys(&self) -> Vec<KeySpec> {
        Vec::new()
    }

    /// The keys it writes (and may read), in its own names.
    fn output_keys(&self) -> Vec<KeySpec> {
        Vec::new()
    }

    /// Its own name, if it has one (containers do); the executor names the root by it.
    fn name(&self) -> Option<&str> {
        None
    }

    /// The output keys (in its own names) it surely writes when it ends with `outcome`;
    /// `None` (the default) means all of its output keys. A [`StateMachine`](crate::StateMachine)
    /// follows it when it checks that every key is written before a state reads it: a key
    /// written on some outcomes only must come from elsewhere (another state, or the initial
    /// userdata) on the others. Other containers take all output keys as written.
    fn written_on(&self, outcome: &Outcome) -> Option<Vec<Arc<str>>> {
        let _ = outcome;
        None
    }

    /// Its structure; containers include their children. `name` is what its container calls it.
    fn describe(&self, name: &str) -> StructureNode {
        StructureNode::leaf(
            name,
            short_type_name(std::any::type_name::<Self>()),
            &self.outcomes(),
            &self.input_keys(),
            &self.output_keys(),
        )
    }

    /// Runs one activation synchronously, if this state can finish it without waiting.
    ///
    /// The executor calls it first at every activation. `Some(result)` ends the activation
    /// with that result and [`State::execute`] is not called; `None` (the default) means this
    /// activation needs `execute`, which the executor then awaits, so a state that returns
    /// `None` must not have changed anything yet.
    ///
    /// States that decide or do bookkeeping without awaiting (such as [`FnState`]) implement
    /// it to skip the boxed future of [`State::execute`]: an instant activation then costs no
    /// allocation. Such a state cannot be preempted part-way (it has no await point); as for
    /// any state, a preempt request is honoured at the boundary before it starts.
    fn execute_now(&mut self, ctx: &mut Context<'_>) -> Option<Result<Outcome, StateError>> {
        let _ = ctx;
        None
    }

    /// Runs one activation.
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError>;
}

#[async_trait]
impl State for Box<dyn State> {
    fn outcomes(&self) -> Vec<Outcome> {
        (**self).outcomes()
    }
    fn input_keys(&self) -> Vec<KeySpec> {
        (**self).input_keys()
    }
    fn output_keys(&self) -> Vec<KeySpec> {
        (**self).output_keys()
    }
    fn name(&self) -> Option<&str> {
        (**self).name()
    }
    fn written_on(&self, outcome: &Outcome) -> Option<Vec<Arc<str>>> {
        (**self).written_on(outcome)
    }
    fn describe(&self, name: &str) -> StructureNode {
        (**self).describe(name)
    }
    fn execute_now(&mut self, ctx: &mut Context<'_>) -> Option<Result<Outcome, StateError>> {
        (**self).execute_now(ctx)
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        (**self).execute(ctx).await
    }
}

/// `a::b::Thing<c::D>` → `Thing<D>`.
pub(crate) fn short_type_name(full: &str) -> &str {
    let base = full.split('<').next().unwrap_or(full);
    match base.rfind("::") {
        Some(i) => &full[i + 2..],
        None => full,
    }
}

/// A named child of a container, with its key remapping. The state's outcomes and keys are
/// read once, when the child is made.
pub struct Child {
    pub(crate) name: Arc<str>,
    pub(crate) state: Box<dyn State>,
    pub(crate) remap: Vec<(Arc<str>, Arc<str>)>,
    pub(crate) outcomes: Vec<Outcome>,
    pub(crate) declared: Declared,
    /// Per declared outcome (same order): the output keys surely written, in its own names
    /// (`None`: all); empty when it declares nothing of the kind (the usual case).
    written: Vec<Option<Vec<Arc<str>>>>,
    /// Its last activation needed `execute`: the next one goes straight to the async path
    /// (which still tries `execute_now` first), without a synchronous attempt before it.
    pub(crate) awaits: bool,
}

impl Child {
    /// A child named `name`.
    pub fn new(name: impl Into<Arc<str>>, state: Box<dyn State>) -> Self {
        let outcomes = state.outcomes();
        let mut written: Vec<Option<Vec<Arc<str>>>> =
            outcomes.iter().map(|o| state.written_on(o)).collect();
        if written.iter().all(Option::is_none) {
            written = Vec::new();
        }
        let declared = Declared {
            inputs: state.input_keys(),
            outputs: state.output_keys(),
        };
        Child {
            name: name.into(),
            state,
            remap: Vec::new(),
            outcomes,
            declared,
            written,
            awaits: false,
        }
    }

    /// Its key `from` is the container's key `to`.
    pub fn remap(mut self, from: impl Into<Arc<str>>, to: impl Into<Arc<str>>) -> Self {
        self.add_remap(from.into(), to.into());
        self
    }

    pub(crate) fn add_remap(&mut self, from: Arc<str>, to: Arc<str>) {
        self.remap.retain(|(f, _)| *f != from);
        self.remap.push((from, to));
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its declared outcomes.
    pub fn outcomes(&self) -> &[Outcome] {
        &self.outcomes
    }

    /// Whether it declares `outcome`.
    pub fn declares(&self, outcome: &str) -> bool {
        self.outcomes.iter().any(|o| o == outcome)
    }

    /// The container's name for its key `own`.
    fn container_name(&self, own: &Arc<str>) -> Arc<str> {
        self.remap
            .iter()
            .find(|(from, _)| from == own)
            .map(|(_, to)| to.clone())
            .unwrap_or_else(|| own.clone())
    }

    /// The output keys it surely writes when it ends with `outcome`, in the container's names
    /// (`None`: all of them, see [`State::written_on`]).
    pub fn written_on(&self, outcome: &Outcome) -> Option<Vec<Arc<str>>> {
        let i = self.outcomes.iter().position(|o| o == outcome)?;
        let own = self.written.get(i)?.as_ref()?;
        Some(own.iter().map(|k| self.container_name(k)).collect())
    }

    fn mapped(&self, spec: &KeySpec) -> KeySpec {
        let name = self.container_name(spec.name_arc());
        let origin: Arc<str> = match spec.origin() {
            Some(o) => format!("{}/{o}", self.name).into(),
            None => self.name.clone(),
        };
        spec.renamed(name, Some(origin))
    }

    /// Its input keys in the container's names (origin: this child).
    pub fn input_keys(&self) -> Vec<KeySpec> {
        self.declared
            .inputs
            .iter()
            .map(|k| self.mapped(k))
            .collect()
    }

    /// Its output keys in the container's names.
    pub fn output_keys(&self) -> Vec<KeySpec> {
        self.declared
            .outputs
            .iter()
            .map(|k| self.mapped(k))
            .collect()
    }

    /// Its structure, with its remapping.
    pub fn describe(&self) -> StructureNode {
        let mut node = self.state.describe(&self.name);
        node.remapping = self
            .remap
            .iter()
            .map(|(f, t)| (f.to_string(), t.to_string()))
            .collect();
        node
    }

    /// Checks that every remapped key is declared by the state, and that the keys it says it
    /// writes on an outcome are output keys.
    pub fn check_remap(&self, container: &str) -> Result<(), BuildError> {
        for (outcome, written) in self.outcomes.iter().zip(&self.written) {
            for key in written.iter().flatten() {
                if self.declared.writable(key).is_none() {
                    return Err(BuildError::WrittenKeyNotOutput {
                        container: container.to_string(),
                        state: self.name.to_string(),
                        outcome: outcome.to_string(),
                        key: key.to_string(),
                    });
                }
            }
        }
        for (from, _) in &self.remap {
            let known = self
                .declared
                .inputs
                .iter()
                .chain(&self.declared.outputs)
                .any(|k| k.name() == from.as_ref());
            if !known {
                return Err(BuildError::RemapUnknownKey {
                    container: container.to_string(),
                    state: self.name.to_string(),
                    key: from.to_string(),
                });
            }
        }
        Ok(())
    }

    /// The state itself.
    pub fn state(&self) -> &dyn State {
        &*self.state
    }
}

impl std::fmt::Debug for Child {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Child")
            .field("name", &self.name)
            .field("outcomes", &self.outcomes)
            .finish_non_exhaustive()
    }
}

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
    token: &CancellationToken,
    run: &Run,
    path: &PathRef<'_>,
) -> Option<F::Output> {
    let mut fut = std::pin::pin!(fut);
    // Fast path: most quick states finish on their first poll; only a state that is still
    // running needs to be raced against the preempt request.
    let first = std::future::poll_fn(|cx| Poll::Ready(fut.as_mut().poll(cx))).await;
    let out = match first {
        Poll::Ready(out) => Some(out),
        Poll::Pending => {
            tokio::select! {
                biased;
                out = &mut fut => Some(out),
                _ = token.cancelled() => None,
            }
        }
    };
    if let Some(out) = out {
        if run.is_cancelled(token) {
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
            // An activation that awaits gets a token of its own, so that a soft cancel can
            // reach it without its container (see `crate::active`).
            let registered = run.active.register(token);
            let own = &registered.node.token;
            let mut ctx = Context {
                userdata,
                run,
                token: own,
                path,
                scope,
                declared,
                reason: None,
                node: Some(&registered.node),
            };
            let out = if span.is_disabled() {
                guarded(state.execute(&mut ctx), own, run, &path).await
            } else {
                guarded(state.execute(&mut ctx).instrument(span), own, run, &path).await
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

pub(crate) fn join(outcomes: &[Outcome]) -> String {
    outcomes
        .iter()
        .map(|o| o.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A state made of a synchronous closure: handy for decisions, bookkeeping and tests.
///
/// It runs through [`State::execute_now`], so an activation costs no allocation.
///
/// ```
/// use roomtour_core::{FnState, Key, Outcome};
/// const COUNT: Key<u32> = Key::new("count");
/// let bump = FnState::new(["done"], |ctx| {
///     let n = ctx.get(&COUNT)?;
///     ctx.set(&COUNT, n + 1)?;
///     Ok(Outcome::from("done"))
/// })
/// .output(&COUNT);
/// # let _ = bump;
/// ```
pub struct FnState<F> {
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
    written_on: Vec<(Outcome, Vec<Arc<str>>)>,
    run: F,
}

impl<F> FnState<F>
where
    F: FnMut(&mut Context<'_>) -> Result<Outcome, StateError> + Send,
{
    /// A state with these outcomes running `run`.
    pub fn new<I, O>(outcomes: I, run: F) -> Self
    where
        I: IntoIterator<Item = O>,
        O: Into<Outcome>,
    {
        FnState {
            outcomes: crate::outcome::outcomes(outcomes),
            inputs: Vec::new(),
            outputs: Vec::new(),
            written_on: Vec::new(),
            run,
        }
    }

    /// Declares an input key.
    pub fn input(mut self, key: impl Into<KeySpec>) -> Self {
        self.inputs.push(key.into());
        self
    }

    /// Declares an output key.
    pub fn output(mut self, key: impl Into<KeySpec>) -> Self {
        self.outputs.push(key.into());
        self
    }

    /// Says that on `outcome` it surely writes only these output keys (see
    /// [`State::written_on`]; by default every output key counts as written on every outcome).
    pub fn writes_on<I, K>(mut self, outcome: impl Into<Outcome>, keys: I) -> Self
    where
        I: IntoIterator<Item = K>,
        K: Into<KeySpec>,
    {
        let outcome = outcome.into();
        let keys = keys
            .into_iter()
            .map(|k| k.into().name_arc().clone())
            .collect();
        self.written_on.retain(|(o, _)| *o != outcome);
        self.written_on.push((outcome, keys));
        self
    }
}

#[async_trait]
impl<F> State for FnState<F>
where
    F: FnMut(&mut Context<'_>) -> Result<Outcome, StateError> + Send,
{
    fn outcomes(&self) -> Vec<Outcome> {
        self.outcomes.clone()
    }
    fn input_keys(&self) -> Vec<KeySpec> {
        self.inputs.clone()
    }
    fn output_keys(&self) -> Vec<KeySpec> {
        self.outputs.clone()
    }
    fn written_on(&self, outcome: &Outcome) -> Option<Vec<Arc<str>>> {
        self.written_on
            .iter()
            .find(|(o, _)| o == outcome)
            .map(|(_, keys)| keys.clone())
    }
    fn describe(&self, name: &str) -> StructureNode {
        StructureNode::leaf(name, "FnState", &self.outcomes, &self.inputs, &self.outputs)
    }
    fn execute_now(&mut self, ctx: &mut Context<'_>) -> Option<Result<Outcome, StateError>> {
        Some((self.run)(ctx))
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        (self.run)(ctx)
    }
}
