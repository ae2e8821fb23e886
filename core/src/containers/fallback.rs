//! [`Fallback`]: children in order until one succeeds.

use std::sync::Arc;

use async_trait::async_trait;

use super::{check_children, describe_chain, require_outcome, union};
use crate::context::Context;
use crate::error::{BuildError, StateError};
use crate::keyflow::{KeyTypes, push_unique};
use crate::outcome::Outcome;
use crate::state::{Child, State};
use crate::structure::StructureNode;
use crate::userdata::KeySpec;

/// Tries its children in order until one ends with the success outcome (default
/// `succeeded`); if none does, it ends with the last child's outcome. Since a failed child may
/// not have written its keys, every child's input keys are inputs of the fallback.
pub struct Fallback {
    name: Arc<str>,
    success: Outcome,
    children: Vec<Child>,
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
}

impl Fallback {
    /// An empty fallback called `name` (add children with [`FallbackBuilder::or`]).
    pub fn builder(name: impl Into<Arc<str>>) -> FallbackBuilder {
        FallbackBuilder {
            name: name.into(),
            success: Outcome::SUCCEEDED,
            children: Vec::new(),
        }
    }
}

/// Builds a [`Fallback`].
pub struct FallbackBuilder {
    name: Arc<str>,
    success: Outcome,
    children: Vec<Child>,
}

impl FallbackBuilder {
    /// The outcome that ends the fallback (default `succeeded`).
    pub fn success(mut self, outcome: impl Into<Outcome>) -> Self {
        self.success = outcome.into();
        self
    }

    /// Appends a child to try.
    pub fn or(mut self, name: impl Into<Arc<str>>, state: impl State + 'static) -> Self {
        self.children.push(Child::new(name, Box::new(state)));
        self
    }

    /// Appends a prepared child.
    pub fn or_child(mut self, child: Child) -> Self {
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
    pub fn build(self) -> Result<Fallback, BuildError> {
        let name = self.name.as_ref();
        check_children(name, &self.children)?;
        let mut outcomes = vec![self.success.clone()];
        let mut types = KeyTypes::default();
        let (mut inputs, mut outputs) = (Vec::new(), Vec::new());
        for c in &self.children {
            require_outcome(name, c, &self.success)?;
            let (r, w) = (c.input_keys(), c.output_keys());
            types.add_all(name, c.name(), &r)?;
            types.add_all(name, c.name(), &w)?;
            r.into_iter().for_each(|k| push_unique(&mut inputs, k));
            w.into_iter().for_each(|k| push_unique(&mut outputs, k));
        }
        if let Some(last) = self.children.last() {
            union(&mut outcomes, last.outcomes());
        }
        Ok(Fallback {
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
impl State for Fallback {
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
            "Fallback",
            &self.outcomes,
            (&self.inputs, &self.outputs),
            &self.children,
            |o| o != &self.success,
        )
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let mut last = Outcome::ABORTED;
        for child in &mut self.children {
            let outcome = run_child!(ctx, child)?;
            if ctx.preempt_requested() || outcome.is_preempted() {
                return Ok(Outcome::PREEMPTED);
            }
            if outcome == self.success {
                return Ok(outcome);
            }
            last = outcome;
        }
        Ok(last)
    }
}
