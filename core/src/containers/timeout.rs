//! [`Timeout`]: a child that must finish within a duration.

use std::sync::Arc;
use std::time::Duration;

use async_trait::async_trait;

use super::{check_children, union};
use crate::clock::Clock;
use crate::context::Context;
use crate::error::{BuildError, StateError};
use crate::outcome::Outcome;
use crate::state::{Child, State};
use crate::structure::StructureNode;
use crate::userdata::KeySpec;

/// Runs its child; if the child has not ended after `limit`, the child is preempted (it gets
/// the preempt deadline, then it is dropped) and the timeout ends with `timed_out`.
///
/// The limit is wall-clock (tokio) time unless a [`Clock`] is given ([`Timeout::with_clock`]):
/// with the robot's clock, a simulator running faster than real time times out after the
/// same simulated time as a real robot would.
pub struct Timeout {
    // What its parent sees.
    name: Arc<str>,
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
    // What it runs, and for how long.
    child: Child,
    limit: Duration,
    clock: Option<Arc<dyn Clock>>,
}

impl Timeout {
    /// `state` (its child name: `name`) must end within `limit`.
    pub fn new(
        name: impl Into<Arc<str>>,
        state: impl State + 'static,
        limit: Duration,
    ) -> Result<Self, BuildError> {
        Self::with_child(Child::new(name, Box::new(state)), limit)
    }

    /// A prepared child must end within `limit`.
    pub fn with_child(child: Child, limit: Duration) -> Result<Self, BuildError> {
        let name: Arc<str> = format!("TIMEOUT_{}", child.name()).into();
        check_children(&name, std::slice::from_ref(&child))?;
        let mut outcomes = child.outcomes().to_vec();
        union(&mut outcomes, &[Outcome::TIMED_OUT]);
        Ok(Timeout {
            name,
            inputs: child.input_keys(),
            outputs: child.output_keys(),
            child,
            limit,
            clock: None,
            outcomes,
        })
    }

    /// Measures the limit on `clock` (e.g. the robot's, simulated time) instead of wall time.
    pub fn with_clock(mut self, clock: Arc<dyn Clock>) -> Self {
        self.clock = Some(clock);
        self
    }

    /// The container's own name (default `TIMEOUT_<child>`).
    pub fn named(mut self, name: impl Into<Arc<str>>) -> Self {
        self.name = name.into();
        self
    }
}

#[async_trait]
impl State for Timeout {
    container_face!();

    fn describe(&self, name: &str) -> StructureNode {
        let limit = format!("limit: {:.3}s", self.limit.as_secs_f64());
        super::describe_single(self, name, "Timeout", &self.child, &[], vec![limit])
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let handle = ctx.preempt_handle();
        let clock = self.clock.clone();
        let mut deadline = match &clock {
            Some(c) => c.sleep_until(c.now() + self.limit.as_secs_f64()),
            None => Box::pin(tokio::time::sleep(self.limit)),
        };
        let mut timed_out = false;
        let outcome = {
            let run = ctx.run_child_with_token(&mut self.child, handle.token());
            tokio::pin!(run);
            loop {
                tokio::select! {
                    biased;
                    outcome = &mut run => break outcome?,
                    _ = &mut deadline, if !timed_out => {
                        timed_out = true;
                        handle.preempt();
                    }
                }
            }
        };
        if ctx.preempt_requested() {
            return Ok(Outcome::PREEMPTED);
        }
        if timed_out {
            return Ok(Outcome::TIMED_OUT);
        }
        Ok(outcome)
    }
}
