//! What a scripted action does with one goal.

use std::time::Duration;

/// How a scripted goal ends.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplyEnd<O, E> {
    /// Succeed with the action's default output for the goal.
    Succeed,
    /// Succeed with this output.
    SucceedWith(O),
    /// Abort with this reason.
    Fail(E),
    /// Never end on its own: wait until the goal is canceled.
    Hang,
}

/// The scripted answer to one goal: wait `delay` (cancellable), then end as `end`.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply<O, E> {
    /// How long the action runs before it ends.
    pub delay: Duration,
    /// How it ends.
    pub end: ReplyEnd<O, E>,
}

impl<O, E> Reply<O, E> {
    /// Succeed at once with the default output.
    pub fn succeed() -> Self {
        Self {
            delay: Duration::ZERO,
            end: ReplyEnd::Succeed,
        }
    }

    /// Succeed at once with `output`.
    pub fn succeed_with(output: O) -> Self {
        Self {
            delay: Duration::ZERO,
            end: ReplyEnd::SucceedWith(output),
        }
    }

    /// Abort at once with `reason`.
    pub fn fail(reason: E) -> Self {
        Self {
            delay: Duration::ZERO,
            end: ReplyEnd::Fail(reason),
        }
    }

    /// Run until canceled.
    pub fn hang() -> Self {
        Self {
            delay: Duration::ZERO,
            end: ReplyEnd::Hang,
        }
    }

    /// The same reply, ending only after `delay` (tokio time, so paused-clock tests are instant).
    pub fn after(mut self, delay: Duration) -> Self {
        self.delay = delay;
        self
    }
}
