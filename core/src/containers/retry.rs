//! [`Retry`]: run a child again while it fails, up to N attempts.

use std::sync::Arc;
use std::time::Duration;

use async_trait::async_trait;

use super::{check_children, require_outcome};
use crate::context::Context;
use crate::error::{BuildError, StateError};
use crate::keyflow::push_unique;
use crate::outcome::Outcome;
use crate::state::{Child, State};
use crate::structure::StructureNode;
use crate::userdata::{Key, KeySpec};

/// Runs its child up to `attempts` times in all: again after each outcome in `retry_on`
/// (default `aborted`), optionally after a delay. It ends with the child's first other
/// outcome, or with the last attempt's outcome. The attempt number (1, 2, ...) can be written
/// to a key before each attempt.
pub struct Retry {
    name: Arc<str>,
    child: Child,
    attempts: u32,
    retry_on: Vec<Outcome>,
    delay: Duration,
    attempt_key: Option<Key<u32>>,
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
}

impl Retry {
    /// Retries `state` (its child name: `name`) up to `attempts` times in all.
    pub fn builder(
        name: impl Into<Arc<str>>,
        state: impl State + 'static,
        attempts: u32,
    ) -> RetryBuilder {
        Self::with_child(Child::new(name, Box::new(state)), attempts)
    }

    /// Retries a prepared child.
    pub fn with_child(child: Child, attempts: u32) -> RetryBuilder {
        RetryBuilder(Retry {
            name: format!("RETRY_{}", child.name()).into(),
            child,
            attempts,
            retry_on: vec![Outcome::ABORTED],
            delay: Duration::ZERO,
            attempt_key: None,
            outcomes: Vec::new(),
            inputs: Vec::new(),
            outputs: Vec::new(),
        })
    }
}

/// Builds a [`Retry`] (the container itself, its outcomes and keys worked out by `build`).
pub struct RetryBuilder(Retry);

impl RetryBuilder {
    /// The container's own name (default `RETRY_<child>`), used in errors and structure.
    pub fn named(mut self, name: impl Into<Arc<str>>) -> Self {
        self.0.name = name.into();
        self
    }

    /// The outcomes that cause another attempt.
    pub fn retry_on(mut self, outcomes: impl IntoIterator<Item = impl Into<Outcome>>) -> Self {
        self.0.retry_on = crate::outcome::outcomes(outcomes);
        self
    }

    /// Waits this long before each new attempt (preemptable).
    pub fn delay(mut self, delay: Duration) -> Self {
        self.0.delay = delay;
        self
    }

    /// Writes the attempt number to `key` before each attempt.
    pub fn attempt_key(mut self, key: Key<u32>) -> Self {
        self.0.attempt_key = Some(key);
        self
    }

    /// Checks and builds.
    pub fn build(self) -> Result<Retry, BuildError> {
        let this = self.0;
        check_children(&this.name, std::slice::from_ref(&this.child))?;
        if this.attempts == 0 {
            return Err(BuildError::Invalid {
                container: this.name.to_string(),
                message: "attempts must be at least 1".into(),
            });
        }
        for o in &this.retry_on {
            require_outcome(&this.name, &this.child, o)?;
        }
        let mut outputs = this.child.output_keys();
        if let Some(k) = &this.attempt_key {
            push_unique(&mut outputs, k.spec());
        }
        Ok(Retry {
            outcomes: this.child.outcomes().to_vec(),
            inputs: this.child.input_keys(),
            outputs,
            ..this
        })
    }
}

#[async_trait]
impl State for Retry {
    container_face!();

    fn describe(&self, name: &str) -> StructureNode {
        let mut notes = vec![format!("attempts: {}", self.attempts)];
        if !self.delay.is_zero() {
            notes.push(format!("delay: {:.3}s", self.delay.as_secs_f64()));
        }
        super::describe_single(self, name, "Retry", &self.child, &self.retry_on, notes)
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let mut attempt = 1;
        loop {
            if let Some(k) = &self.attempt_key {
                ctx.set(k, attempt)?;
            }
            let outcome = run_child!(ctx, &mut self.child)?;
            if ctx.preempt_requested() || outcome.is_preempted() {
                return Ok(Outcome::PREEMPTED);
            }
            if attempt >= self.attempts || !self.retry_on.contains(&outcome) {
                return Ok(outcome);
            }
            attempt += 1;
            if !self.delay.is_zero() {
                tokio::select! {
                    _ = tokio::time::sleep(self.delay) => {}
                    _ = ctx.preempted() => return Ok(Outcome::PREEMPTED),
                }
            }
        }
    }
}
