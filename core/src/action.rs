//! Action-server-style work: a goal goes in, feedback streams out, and the action ends as
//! succeeded, aborted (with a typed reason) or canceled. Robot adapters implement [`Action`];
//! the executor's `ActionState` turns any action into a state.

use async_trait::async_trait;
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

/// How an action ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionEnd<R, E> {
    /// The goal was reached; the result is attached.
    Succeeded(R),
    /// The action gave up; the reason says why.
    Aborted(E),
    /// The action stopped because its cancellation token was cancelled.
    Canceled,
}

impl<R, E> ActionEnd<R, E> {
    /// Whether the action succeeded.
    pub fn is_succeeded(&self) -> bool {
        matches!(self, ActionEnd::Succeeded(_))
    }
}

/// Where an action sends its feedback. Sending never blocks and never fails the action:
/// a full or closed channel drops the message, because feedback is advisory.
#[derive(Debug, Clone)]
pub struct FeedbackSender<F> {
    tx: Option<mpsc::Sender<F>>,
}

impl<F> FeedbackSender<F> {
    /// A sender that forwards feedback into `tx`.
    pub fn new(tx: mpsc::Sender<F>) -> Self {
        Self { tx: Some(tx) }
    }

    /// A sender that discards all feedback.
    pub fn discard() -> Self {
        Self { tx: None }
    }

    /// Sends one feedback message, dropping it when nobody keeps up.
    pub fn send(&self, feedback: F) {
        if let Some(tx) = &self.tx {
            let _ = tx.try_send(feedback);
        }
    }
}

/// A long-running, cancellable piece of work in the style of a ROS action server.
///
/// `run` must return soon after `cancel` is cancelled (with [`ActionEnd::Canceled`], after it
/// has stopped the robot); callers may drop the future if it does not return by their deadline.
#[async_trait]
pub trait Action: Send + Sync {
    /// What is asked for.
    type Goal: Clone + Send + Sync + 'static;
    /// Progress reports while running.
    type Feedback: Clone + Send + 'static;
    /// What a successful run returns.
    type Output: Clone + Send + Sync + 'static;
    /// Why a run was aborted.
    type Error: std::error::Error + Clone + Send + Sync + 'static;

    /// Runs one goal to its end.
    async fn run(
        &self,
        goal: Self::Goal,
        feedback: FeedbackSender<Self::Feedback>,
        cancel: CancellationToken,
    ) -> ActionEnd<Self::Output, Self::Error>;
}
