//! The [`State`] trait, the [`Child`] slot containers keep their children in, and
//! [`FnState`] for quick synchronous states.

use std::sync::Arc;

use async_trait::async_trait;

use crate::context::{Context, Declared};
use crate::error::{BuildError, StateError};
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
    pub(crate) written: Vec<Option<Vec<Arc<str>>>>,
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

pub(crate) fn join(outcomes: &[Outcome]) -> String {
    outcomes
        .iter()
        .map(|o| o.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The keys declared written on `outcome` in a list of per-outcome declarations (`None`: no
/// declaration, all outputs), as [`State::written_on`] answers.
pub(crate) fn written_on(
    declared: &[(Outcome, Vec<Arc<str>>)],
    outcome: &Outcome,
) -> Option<Vec<Arc<str>>> {
    declared
        .iter()
        .find(|(o, _)| o == outcome)
        .map(|(_, keys)| keys.clone())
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
        written_on(&self.written_on, outcome)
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
