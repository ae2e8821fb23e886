//! [`Sequence`]: children in order while each succeeds.

use std::collections::BTreeSet;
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

/// Runs its children in order; the first outcome that is not the success outcome (default
/// `succeeded`) ends the sequence with that outcome. Keys a child writes are available to the
/// children after it.
pub struct Sequence {
    name: Arc<str>,
    success: Outcome,
    children: Vec<Child>,
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
}

impl Sequence {
    /// An empty sequence called `name` (add children with [`SequenceBuilder::then`]).
    pub fn builder(name: impl Into<Arc<str>>) -> SequenceBuilder {
        SequenceBuilder {
            name: name.into(),
            success: Outcome::SUCCEEDED,
            children: Vec::new(),
        }
    }
}

/// Builds a [`Sequence`].
pub struct SequenceBuilder {
    name: Arc<str>,
    success: Outcome,
    children: Vec<Child>,
}

impl SequenceBuilder {
    /// The outcome that lets the sequence go on (default `succeeded`).
    pub fn success(mut self, outcome: impl Into<Outcome>) -> Self {
        self.success = outcome.into();
        self
    }

    /// Appends a child.
    pub fn then(mut self, name: impl Into<Arc<str>>, state: impl State + 'static) -> Self {
        self.children.push(Child::new(name, Box::new(state)));
        self
    }

    /// Appends a prepared child (boxed state, remapping).
    pub fn then_child(mut self, child: Child) -> Self {
        self.children.push(child);
        self
    }

    /// Remaps a key of the child added last.
    pub fn remap(mut self, from: impl Into<Arc<str>>, to: impl Into<Arc<str>>) -> Self {
        if let Some(c) = self.children.last_mut() {
            c.add_remap(from.into(), to.into());
        }
        self
    }

    /// Checks and builds.
    pub fn build(self) -> Result<Sequence, BuildError> {
        let name = self.name.as_ref();
        check_children(name, &self.children)?;
        let mut outcomes = vec![self.success.clone()];
        let mut types = KeyTypes::default();
        let mut written = BTreeSet::new();
        let (mut inputs, mut outputs) = (Vec::new(), Vec::new());
        for c in &self.children {
            require_outcome(name, c, &self.success)?;
            union(&mut outcomes, c.outcomes());
            let (r, w) = (c.input_keys(), c.output_keys());
            types.add_all(name, c.name(), &r)?;
            types.add_all(name, c.name(), &w)?;
            needed(&r, &written, &mut inputs);
            for k in w {
                written.insert(k.name_arc().clone());
                push_unique(&mut outputs, k);
            }
        }
        Ok(Sequence {
            name: self.name,
            success: self.success,
            children: self.children,
            outcomes,
            inputs,
            outputs,
        })
    }
}

#[async_trait]
impl State for Sequence {
    fn outcomes(&self) -> Vec<Outcome> {
        self.outcomes.clone()
    }
    fn input_keys(&self) -> Vec<KeySpec> {
        self.inputs.clone()
    }
    fn output_keys(&self) -> Vec<KeySpec> {
        self.outputs.clone()
    }
    fn name(&self) -> Option<&str> {
        Some(&self.name)
    }

    fn describe(&self, name: &str) -> StructureNode {
        let name = if name.is_empty() { &self.name } else { name };
        describe_chain(
            name,
            "Sequence",
            &self.outcomes,
            (&self.inputs, &self.outputs),
            &self.children,
            |o| o == &self.success,
        )
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        for child in &mut self.children {
            let outcome = run_child!(ctx, child)?;
            if ctx.preempt_requested() || outcome.is_preempted() {
                return Ok(Outcome::PREEMPTED);
            }
            if outcome != self.success {
                return Ok(outcome);
            }
        }
        Ok(self.success.clone())
    }
}
