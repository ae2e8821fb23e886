//! [`Chain`]: children one after another, the one container behind [`Sequence`] (go on while
//! each succeeds) and [`Fallback`] (go on until one succeeds).

use std::collections::BTreeSet;
use std::marker::PhantomData;
use std::sync::Arc;

use async_trait::async_trait;

use super::{check_children, describe_chain, require_outcome, union};
use crate::context::Context;
use crate::error::{BuildError, StateError};
use crate::keyflow::{KeyTypes, needed, push_unique};
use crate::outcome::Outcome;
use crate::state::{Child, State};
use crate::structure::StructureNode;
use crate::userdata::KeySpec;

/// When a [`Chain`] goes on to its next child.
pub trait ChainRule: Send + 'static {
    /// The container's kind in structures (`Sequence`, `Fallback`).
    const KIND: &'static str;
    /// Whether a child may read what an earlier child wrote: true when the chain only goes on
    /// after success (an earlier child then surely wrote its keys).
    const AFTER_SUCCESS: bool;
    /// Whether the chain goes on after a child ended with `outcome` (`success` is the chain's
    /// success outcome).
    fn goes_on(outcome: &Outcome, success: &Outcome) -> bool {
        (outcome == success) == Self::AFTER_SUCCESS
    }
}

/// The rule of [`Sequence`]: go on while each child succeeds.
#[derive(Debug)]
pub struct WhileSucceeding;

impl ChainRule for WhileSucceeding {
    const KIND: &'static str = "Sequence";
    const AFTER_SUCCESS: bool = true;
}

/// The rule of [`Fallback`]: go on until a child succeeds.
#[derive(Debug)]
pub struct UntilSucceeded;

impl ChainRule for UntilSucceeded {
    const KIND: &'static str = "Fallback";
    const AFTER_SUCCESS: bool = false;
}

/// Runs its children in order; a child's outcome either lets the chain go on to the next
/// child (by the rule `R`) or ends the chain with it; after the last child the chain ends with
/// its outcome. `success` defaults to `succeeded`.
pub struct Chain<R> {
    name: Arc<str>,
    success: Outcome,
    children: Vec<Child>,
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
    rule: PhantomData<R>,
}

/// Runs its children in order; the first outcome that is not the success outcome (default
/// `succeeded`) ends the sequence with that outcome. Keys a child writes are available to the
/// children after it.
pub type Sequence = Chain<WhileSucceeding>;

/// Tries its children in order until one ends with the success outcome (default
/// `succeeded`); if none does, it ends with the last child's outcome. Since a failed child may
/// not have written its keys, every child's input keys are inputs of the fallback.
pub type Fallback = Chain<UntilSucceeded>;

/// Builds a [`Sequence`] (children added with [`ChainBuilder::then`]).
pub type SequenceBuilder = ChainBuilder<WhileSucceeding>;

/// Builds a [`Fallback`] (children added with [`ChainBuilder::or`]).
pub type FallbackBuilder = ChainBuilder<UntilSucceeded>;

impl<R: ChainRule> Chain<R> {
    /// An empty chain called `name`.
    pub fn builder(name: impl Into<Arc<str>>) -> ChainBuilder<R> {
        ChainBuilder {
            name: name.into(),
            success: Outcome::SUCCEEDED,
            children: Vec::new(),
            rule: PhantomData,
        }
    }
}

/// Builds a [`Chain`].
pub struct ChainBuilder<R> {
    name: Arc<str>,
    success: Outcome,
    children: Vec<Child>,
    rule: PhantomData<R>,
}

impl SequenceBuilder {
    /// Appends a child.
    pub fn then(self, name: impl Into<Arc<str>>, state: impl State + 'static) -> Self {
        self.then_child(Child::new(name, Box::new(state)))
    }

    /// Appends a prepared child (boxed state, remapping).
    pub fn then_child(self, child: Child) -> Self {
        self.child(child)
    }
}

impl FallbackBuilder {
    /// Appends a child to try.
    pub fn or(self, name: impl Into<Arc<str>>, state: impl State + 'static) -> Self {
        self.or_child(Child::new(name, Box::new(state)))
    }

    /// Appends a prepared child to try.
    pub fn or_child(self, child: Child) -> Self {
        self.child(child)
    }
}

impl<R: ChainRule> ChainBuilder<R> {
    /// The success outcome (default `succeeded`).
    pub fn success(mut self, outcome: impl Into<Outcome>) -> Self {
        self.success = outcome.into();
        self
    }

    children_methods!(child);

    /// Checks and builds.
    pub fn build(self) -> Result<Chain<R>, BuildError> {
        let name = self.name.as_ref();
        check_children(name, &self.children)?;
        let mut outcomes = vec![self.success.clone()];
        let mut types = KeyTypes::default();
        let mut written = BTreeSet::new();
        let (mut inputs, mut outputs) = (Vec::new(), Vec::new());
        let last = self.children.len() - 1;
        for (i, c) in self.children.iter().enumerate() {
            require_outcome(name, c, &self.success)?;
            // The chain ends with what does not let it go on, and with anything after the last.
            let ends: Vec<Outcome> = c
                .outcomes()
                .iter()
                .filter(|o| i == last || !R::goes_on(o, &self.success))
                .cloned()
                .collect();
            union(&mut outcomes, &ends);
            let (r, w) = (c.input_keys(), c.output_keys());
            types.add_all(name, c.name(), &r)?;
            types.add_all(name, c.name(), &w)?;
            if R::AFTER_SUCCESS {
                needed(&r, &written, &mut inputs);
            } else {
                r.into_iter().for_each(|k| push_unique(&mut inputs, k));
            }
            for k in w {
                written.insert(k.name_arc().clone());
                push_unique(&mut outputs, k);
            }
        }
        Ok(Chain {
            name: self.name,
            success: self.success,
            children: self.children,
            outcomes,
            inputs,
            outputs,
            rule: PhantomData,
        })
    }
}

#[async_trait]
impl<R: ChainRule> State for Chain<R> {
    container_face!();

    fn describe(&self, name: &str) -> StructureNode {
        let name = if name.is_empty() { &self.name } else { name };
        describe_chain(
            name,
            R::KIND,
            &self.outcomes,
            (&self.inputs, &self.outputs),
            &self.children,
            |o| R::goes_on(o, &self.success),
        )
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        // There is at least one child (checked when built), so `last` is always replaced.
        let mut last = self.success.clone();
        for child in &mut self.children {
            let outcome = run_child!(ctx, child)?;
            if ctx.preempt_requested() || outcome.is_preempted() {
                return Ok(Outcome::PREEMPTED);
            }
            if !R::goes_on(&outcome, &self.success) {
                return Ok(outcome);
            }
            last = outcome;
        }
        Ok(last)
    }
}

impl<R> std::fmt::Debug for Chain<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Chain")
            .field("name", &self.name)
            .field("success", &self.success)
            .finish_non_exhaustive()
    }
}
