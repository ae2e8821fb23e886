//! A generic scripted, recording [`Action`]: the mock navigator, tool changer and cleaner.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use async_trait::async_trait;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_core::robot::Clock;
use tokio_util::sync::CancellationToken;

use super::reply::{Reply, ReplyEnd};

/// One goal the action received, and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Call<G, O, E> {
    /// The goal as sent.
    pub goal: G,
    /// Clock time when the goal arrived.
    pub started: f64,
    /// Clock time when it ended (`None` while running or when the caller dropped it).
    pub ended: Option<f64>,
    /// How it ended (`None` while running or when the caller dropped the future).
    pub end: Option<ActionEnd<O, E>>,
}

type GoalFn<G, T> = Box<dyn Fn(&G) -> T + Send + Sync>;
type SuccessHook<G, O> = Box<dyn Fn(&G, &O) + Send + Sync>;
type GoalRule<G, O, E> = (GoalFn<G, bool>, Reply<O, E>);

/// The script: per-goal rules first, then the queue of one-shot replies, then the default.
struct Script<G, O, E> {
    rules: Vec<GoalRule<G, O, E>>,
    queue: VecDeque<Reply<O, E>>,
    default: Reply<O, E>,
    calls: Vec<Call<G, O, E>>,
}

/// A scripted action: each goal gets the reply of the first matching rule ([`Self::on_goal`]),
/// else the next queued reply ([`Self::push`]), else the default ([`Self::set_default`],
/// initially immediate success). Every goal is recorded ([`Self::calls`]).
pub struct ScriptedAction<G, F, O, E> {
    script: Mutex<Script<G, O, E>>,
    clock: Arc<dyn Clock>,
    output: GoalFn<G, O>,
    feedback: Option<GoalFn<G, F>>,
    on_success: Option<SuccessHook<G, O>>,
}

impl<G, F, O, E> std::fmt::Debug for ScriptedAction<G, F, O, E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ScriptedAction").finish_non_exhaustive()
    }
}

impl<G, F, O, E> ScriptedAction<G, F, O, E>
where
    G: Clone,
    O: Clone,
    E: Clone,
{
    /// An action that succeeds at once with `output(goal)` unless scripted otherwise; call
    /// times are read from `clock`.
    pub fn new(clock: Arc<dyn Clock>, output: impl Fn(&G) -> O + Send + Sync + 'static) -> Self {
        Self {
            script: Mutex::new(Script {
                rules: Vec::new(),
                queue: VecDeque::new(),
                default: Reply::succeed(),
                calls: Vec::new(),
            }),
            clock,
            output: Box::new(output),
            feedback: None,
            on_success: None,
        }
    }

    /// Sends `feedback(goal)` once when each goal starts.
    pub fn with_feedback(mut self, feedback: impl Fn(&G) -> F + Send + Sync + 'static) -> Self {
        self.feedback = Some(Box::new(feedback));
        self
    }

    /// Calls `hook(goal, output)` whenever a goal succeeds (e.g. to move the mock robot).
    pub fn with_on_success(mut self, hook: impl Fn(&G, &O) + Send + Sync + 'static) -> Self {
        self.on_success = Some(Box::new(hook));
        self
    }

    fn lock(&self) -> MutexGuard<'_, Script<G, O, E>> {
        // A panicking test thread must not hide the calls recorded so far.
        self.script.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Every goal matching `matches` gets `reply` (rules are tried in the order added).
    pub fn on_goal(
        &self,
        matches: impl Fn(&G) -> bool + Send + Sync + 'static,
        reply: Reply<O, E>,
    ) {
        self.lock().rules.push((Box::new(matches), reply));
    }

    /// The next goal not matched by a rule gets `reply` (replies are used once, in order).
    pub fn push(&self, reply: Reply<O, E>) {
        self.lock().queue.push_back(reply);
    }

    /// Goals matched by no rule and finding the queue empty get `reply`.
    pub fn set_default(&self, reply: Reply<O, E>) {
        self.lock().default = reply;
    }

    /// Every goal received so far, in order.
    pub fn calls(&self) -> Vec<Call<G, O, E>> {
        self.lock().calls.clone()
    }

    /// The goals received so far, in order.
    pub fn goals(&self) -> Vec<G> {
        self.lock().calls.iter().map(|c| c.goal.clone()).collect()
    }

    /// How many goals were received.
    pub fn call_count(&self) -> usize {
        self.lock().calls.len()
    }

    fn reply_for(&self, goal: &G) -> (usize, Reply<O, E>) {
        let mut script = self.lock();
        let reply = match script.rules.iter().find(|(m, _)| m(goal)) {
            Some((_, reply)) => reply.clone(),
            None => match script.queue.pop_front() {
                Some(reply) => reply,
                None => script.default.clone(),
            },
        };
        script.calls.push(Call {
            goal: goal.clone(),
            started: self.clock.now(),
            ended: None,
            end: None,
        });
        (script.calls.len() - 1, reply)
    }

    fn record_end(&self, index: usize, end: &ActionEnd<O, E>) {
        let now = self.clock.now();
        if let Some(call) = self.lock().calls.get_mut(index) {
            call.ended = Some(now);
            call.end = Some(end.clone());
        }
    }
}

#[async_trait]
impl<G, F, O, E> Action for ScriptedAction<G, F, O, E>
where
    G: Clone + Send + Sync + 'static,
    F: Clone + Send + 'static,
    O: Clone + Send + Sync + 'static,
    E: std::error::Error + Clone + Send + Sync + 'static,
{
    type Goal = G;
    type Feedback = F;
    type Output = O;
    type Error = E;

    async fn run(
        &self,
        goal: G,
        feedback: FeedbackSender<F>,
        cancel: CancellationToken,
    ) -> ActionEnd<O, E> {
        let (index, reply) = self.reply_for(&goal);
        if let Some(make) = &self.feedback {
            feedback.send(make(&goal));
        }
        let end = tokio::select! {
            biased;
            () = cancel.cancelled() => ActionEnd::Canceled,
            end = finish(reply, &goal, &self.output) => end,
        };
        if let (ActionEnd::Succeeded(out), Some(hook)) = (&end, &self.on_success) {
            hook(&goal, out);
        }
        self.record_end(index, &end);
        end
    }
}

async fn finish<G, O, E>(
    reply: Reply<O, E>,
    goal: &G,
    output: &(dyn Fn(&G) -> O + Send + Sync),
) -> ActionEnd<O, E> {
    if !reply.delay.is_zero() {
        tokio::time::sleep(reply.delay).await;
    }
    match reply.end {
        ReplyEnd::Succeed => ActionEnd::Succeeded(output(goal)),
        ReplyEnd::SucceedWith(out) => ActionEnd::Succeeded(out),
        ReplyEnd::Fail(reason) => ActionEnd::Aborted(reason),
        ReplyEnd::Hang => std::future::pending().await,
    }
}
