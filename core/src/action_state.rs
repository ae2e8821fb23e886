//! [`ActionState`]: any [`Action`] as a state, with outcomes succeeded / aborted / preempted /
//! timed_out and its goal, feedback and result in userdata keys.

use std::sync::Arc;
use std::time::Duration;

use async_trait::async_trait;
use tokio::sync::mpsc;
use tokio::time::Instant;

use crate::action::{Action, ActionEnd, FeedbackSender};
use crate::context::Context;
use crate::error::StateError;
use crate::event::EventKind;
use crate::goal::{GoalEvent, GoalLifecycle, GoalStatus};
use crate::outcome::Outcome;
use crate::state::State;
use crate::structure::StructureNode;
use crate::userdata::{Key, KeySpec, Value};

/// Where an [`ActionState`] takes its goal from.
#[derive(Debug, Clone)]
pub enum GoalSource<G> {
    /// Read from a userdata key (an input key of the state).
    Key(Key<G>),
    /// Always this goal.
    Fixed(G),
}

/// How many feedback messages may wait before the oldest are dropped.
const FEEDBACK_BUFFER: usize = 32;

/// Runs an [`Action`] as a state.
///
/// * outcomes: `succeeded` (the result is written to the result key), `aborted` (the error
///   text is written to the error key), `preempted` (the state was preempted and the action
///   stopped), `timed_out` (the action ran longer than the timeout; it was canceled, and dropped
///   if it did not stop within the preempt deadline);
/// * feedback is written to the feedback key as it arrives (each write is an event);
/// * the goal's [`GoalLifecycle`] is reported as `goal_status` events.
///
/// `A` may be a trait object such as `dyn Navigator`.
pub struct ActionState<A: Action + ?Sized> {
    action: Arc<A>,
    goal: GoalSourceErased<A>,
    feedback: Option<Key<FeedbackOf<A>>>,
    result: Option<Key<OutputOf<A>>>,
    error: Option<Key<String>>,
    timeout: Option<Duration>,
    last_status: Option<GoalStatus>,
}

type GoalOf<A> = <A as Action>::Goal;
type FeedbackOf<A> = <A as Action>::Feedback;
type OutputOf<A> = <A as Action>::Output;
type GoalSourceErased<A> = GoalSource<GoalOf<A>>;

impl<A> ActionState<A>
where
    A: Action + ?Sized + 'static,
    A::Goal: Value,
    A::Feedback: Value,
    A::Output: Value,
{
    /// Runs `action` on the goal from `goal`.
    pub fn new(action: Arc<A>, goal: GoalSource<A::Goal>) -> Self {
        ActionState {
            action,
            goal,
            feedback: None,
            result: None,
            error: None,
            timeout: None,
            last_status: None,
        }
    }

    /// Runs `action` on the goal read from `key`.
    pub fn with_goal_key(action: Arc<A>, key: Key<A::Goal>) -> Self {
        Self::new(action, GoalSource::Key(key))
    }

    /// Runs `action` on a fixed goal.
    pub fn with_goal(action: Arc<A>, goal: A::Goal) -> Self {
        Self::new(action, GoalSource::Fixed(goal))
    }

    /// Writes feedback to `key`.
    pub fn feedback_to(mut self, key: Key<A::Feedback>) -> Self {
        self.feedback = Some(key);
        self
    }

    /// Writes the result to `key`.
    pub fn result_to(mut self, key: Key<A::Output>) -> Self {
        self.result = Some(key);
        self
    }

    /// Writes the abort reason (its `Display` text) to `key`.
    pub fn error_to(mut self, key: Key<String>) -> Self {
        self.error = Some(key);
        self
    }

    /// Ends with `timed_out` if the action runs longer than `timeout`.
    pub fn timeout(mut self, timeout: Duration) -> Self {
        self.timeout = Some(timeout);
        self
    }

    /// The final status of the last goal.
    pub fn last_status(&self) -> Option<GoalStatus> {
        self.last_status
    }
}

fn report(ctx: &Context<'_>, life: &mut GoalLifecycle, event: GoalEvent) {
    if let Some(status) = life.handle(event) {
        ctx.emit(|| EventKind::GoalStatus {
            status: status.as_str().to_string(),
        });
    }
}

/// Why the state asked the action to stop.
#[derive(Clone, Copy, PartialEq)]
enum StopReason {
    Preempted,
    TimedOut,
}

#[async_trait]
impl<A> State for ActionState<A>
where
    A: Action + ?Sized + 'static,
    A::Goal: Value,
    A::Feedback: Value,
    A::Output: Value,
{
    fn outcomes(&self) -> Vec<Outcome> {
        vec![
            Outcome::SUCCEEDED,
            Outcome::ABORTED,
            Outcome::PREEMPTED,
            Outcome::TIMED_OUT,
        ]
    }

    fn input_keys(&self) -> Vec<KeySpec> {
        match &self.goal {
            GoalSource::Key(k) => vec![k.spec()],
            GoalSource::Fixed(_) => Vec::new(),
        }
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        let mut keys = Vec::new();
        if let Some(k) = &self.feedback {
            keys.push(k.spec());
        }
        if let Some(k) = &self.result {
            keys.push(k.spec());
        }
        if let Some(k) = &self.error {
            keys.push(k.spec());
        }
        keys
    }

    fn describe(&self, name: &str) -> StructureNode {
        let mut node = StructureNode::leaf(
            name,
            "ActionState",
            &self.outcomes(),
            &self.input_keys(),
            &self.output_keys(),
        );
        if let Some(t) = self.timeout {
            node.notes.push(format!("timeout: {:.3}s", t.as_secs_f64()));
        }
        node
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let goal = match &self.goal {
            GoalSource::Key(k) => ctx.get(k)?,
            GoalSource::Fixed(g) => g.clone(),
        };
        let mut life = GoalLifecycle::new();
        ctx.emit(|| EventKind::GoalStatus {
            status: GoalStatus::Accepted.as_str().to_string(),
        });
        let token = ctx.cancel_token();
        let (tx, mut rx) = mpsc::channel(FEEDBACK_BUFFER);
        let sender = if self.feedback.is_some() {
            FeedbackSender::new(tx)
        } else {
            FeedbackSender::discard()
        };
        let action = self.action.clone();
        let run = action.run(goal, sender, token.clone());
        tokio::pin!(run);
        report(ctx, &mut life, GoalEvent::Execute);

        let timeout_at = self.timeout.map(|t| Instant::now() + t);
        let mut stop: Option<StopReason> = None;
        let mut drop_at: Option<Instant> = None;
        let end = loop {
            tokio::select! {
                biased;
                end = &mut run => break Some(end),
                Some(fb) = rx.recv(), if self.feedback.is_some() => {
                    if let Some(key) = &self.feedback {
                        ctx.set(key, fb)?;
                    }
                }
                _ = ctx.preempted(), if stop.is_none() => {
                    // The action's token is a child of ours, so it is cancelled already; the
                    // container's guard drops us if the action overruns the deadline.
                    stop = Some(StopReason::Preempted);
                    report(ctx, &mut life, GoalEvent::CancelRequested);
                }
                _ = sleep_until(timeout_at), if stop.is_none() && timeout_at.is_some() => {
                    stop = Some(StopReason::TimedOut);
                    report(ctx, &mut life, GoalEvent::CancelRequested);
                    ctx.request_preempt(&token);
                    drop_at = Some(Instant::now() + ctx.preempt_deadline());
                }
                _ = sleep_until(drop_at), if drop_at.is_some() => break None,
            }
        };
        // Feedback that arrived with the end still counts.
        if let Some(key) = &self.feedback {
            while let Ok(fb) = rx.try_recv() {
                ctx.set(key, fb)?;
            }
        }
        let outcome = match end {
            Some(ActionEnd::Succeeded(result)) => {
                report(ctx, &mut life, GoalEvent::Succeed);
                if let Some(key) = &self.result {
                    ctx.set(key, result)?;
                }
                Outcome::SUCCEEDED
            }
            Some(ActionEnd::Aborted(error)) => {
                report(ctx, &mut life, GoalEvent::Abort);
                if let Some(key) = &self.error {
                    ctx.set(key, error.to_string())?;
                }
                Outcome::ABORTED
            }
            Some(ActionEnd::Canceled) => {
                report(ctx, &mut life, GoalEvent::Canceled);
                match stop {
                    Some(StopReason::TimedOut) => Outcome::TIMED_OUT,
                    _ => Outcome::PREEMPTED,
                }
            }
            None => {
                // Timed out and did not stop in time: the action's future is dropped here.
                report(ctx, &mut life, GoalEvent::Canceled);
                Outcome::TIMED_OUT
            }
        };
        self.last_status = Some(life.status());
        Ok(outcome)
    }
}

async fn sleep_until(at: Option<Instant>) {
    match at {
        Some(at) => tokio::time::sleep_until(at).await,
        None => std::future::pending().await,
    }
}
