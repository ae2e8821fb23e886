//! A generic scripted, recording [`Action`]: the mock navigator, tool changer and cleaner.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use async_trait::async_trait;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::Clock;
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
type SuccessHook<G, O> = Arc<dyn Fn(&G, &O) + Send + Sync>;
/// A rule: given the goal and its 0-based call index, the reply, if the rule applies.
type GoalRule<G, O, E> = Box<dyn Fn(&G, usize) -> Option<Reply<O, E>> + Send + Sync>;

/// The script: per-goal rules first, then the queue of one-shot replies, then the default.
struct Script<G, O, E> {
    rules: Vec<GoalRule<G, O, E>>,
    queue: VecDeque<Reply<O, E>>,
    default: Reply<O, E>,
    calls: Vec<Call<G, O, E>>,
    /// Goals in flight: call index and the token that cancels them from outside.
    running: Vec<(usize, CancellationToken)>,
    on_success: Vec<SuccessHook<G, O>>,
    /// How long a goal takes before its reply's own delay (none: no time).
    duration: Option<DurationFn<G>>,
}

type DurationFn<G> = Arc<dyn Fn(&G) -> Duration + Send + Sync>;

/// A scripted action: each goal gets the reply of the first rule that gives one
/// ([`Self::on_goal`], [`Self::on_call`]), else the next queued reply ([`Self::push`]), else
/// the default ([`Self::set_default`], initially immediate success). Every goal is recorded
/// ([`Self::calls`]); goals in flight can be canceled from outside ([`Self::cancel_running`]).
pub struct ScriptedAction<G, F, O, E> {
    script: Mutex<Script<G, O, E>>,
    clock: Arc<dyn Clock>,
    output: GoalFn<G, O>,
    feedback: Option<GoalFn<G, F>>,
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
                running: Vec::new(),
                on_success: Vec::new(),
                duration: None,
            }),
            clock,
            output: Box::new(output),
            feedback: None,
        }
    }

    /// Sends `feedback(goal)` once when each goal starts.
    pub fn with_feedback(mut self, feedback: impl Fn(&G) -> F + Send + Sync + 'static) -> Self {
        self.feedback = Some(Box::new(feedback));
        self
    }

    /// Calls `hook(goal, output)` whenever a goal succeeds (e.g. to move the mock robot).
    pub fn with_on_success(self, hook: impl Fn(&G, &O) + Send + Sync + 'static) -> Self {
        self.add_on_success(hook);
        self
    }

    /// Also calls `hook(goal, output)` whenever a goal succeeds, after the hooks added before.
    pub fn add_on_success(&self, hook: impl Fn(&G, &O) + Send + Sync + 'static) {
        self.lock().on_success.push(Arc::new(hook));
    }

    fn lock(&self) -> MutexGuard<'_, Script<G, O, E>> {
        // A panicking test thread must not hide the calls recorded so far.
        self.script.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Every goal matching `matches` gets `reply` (rules are tried in the order added).
    pub fn on_goal(&self, matches: impl Fn(&G) -> bool + Send + Sync + 'static, reply: Reply<O, E>)
    where
        O: Send + Sync + 'static,
        E: Send + Sync + 'static,
    {
        self.on_call(move |goal, _| matches(goal).then(|| reply.clone()));
    }

    /// A rule that sees the goal and its 0-based call index (over all goals of this action)
    /// and gives the reply, or `None` to leave the goal to the next rule.
    pub fn on_call(&self, rule: impl Fn(&G, usize) -> Option<Reply<O, E>> + Send + Sync + 'static) {
        self.lock().rules.push(Box::new(rule));
    }

    /// Every goal takes `duration(goal)` (e.g. its travel time) before its reply's own
    /// delay; a goal that hangs hangs all the same.
    pub fn set_duration(&self, duration: impl Fn(&G) -> Duration + Send + Sync + 'static) {
        self.lock().duration = Some(Arc::new(duration));
    }

    /// Cancels every goal in flight (as the robot's own stack would); they end
    /// [`ActionEnd::Canceled`]. Returns how many there were.
    pub fn cancel_running(&self) -> usize {
        let script = self.lock();
        for (_, token) in &script.running {
            token.cancel();
        }
        script.running.len()
    }

    /// Whether a goal is in flight.
    pub fn is_running(&self) -> bool {
        !self.lock().running.is_empty()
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

    fn reply_for(&self, goal: &G, stop: &CancellationToken) -> (usize, Reply<O, E>) {
        let mut script = self.lock();
        let index = script.calls.len();
        let reply = match script.rules.iter().find_map(|rule| rule(goal, index)) {
            Some(reply) => reply,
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
        script.running.push((index, stop.clone()));
        let mut reply = reply;
        if let Some(d) = &script.duration {
            reply.delay += d(goal);
        }
        (index, reply)
    }

    fn record_end(&self, index: usize, end: &ActionEnd<O, E>) {
        let now = self.clock.now();
        if let Some(call) = self.lock().calls.get_mut(index) {
            call.ended = Some(now);
            call.end = Some(end.clone());
        }
    }

    fn success_hooks(&self) -> Vec<SuccessHook<G, O>> {
        self.lock().on_success.clone()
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
        let stop = CancellationToken::new();
        let (index, reply) = self.reply_for(&goal, &stop);
        let _in_flight = InFlight {
            script: &self.script,
            index,
        };
        if let Some(make) = &self.feedback {
            feedback.send(make(&goal));
        }
        let end = tokio::select! {
            biased;
            () = cancel.cancelled() => ActionEnd::Canceled,
            () = stop.cancelled() => ActionEnd::Canceled,
            end = finish(reply, &goal, &self.output) => end,
        };
        if let ActionEnd::Succeeded(out) = &end {
            // Hooks run outside the script's lock: they may script this action again.
            for hook in self.success_hooks() {
                hook(&goal, out);
            }
        }
        self.record_end(index, &end);
        end
    }
}

/// Takes a goal off the in-flight list however its future ends (also when it is dropped).
struct InFlight<'a, G, O, E> {
    script: &'a Mutex<Script<G, O, E>>,
    index: usize,
}

impl<G, O, E> Drop for InFlight<'_, G, O, E> {
    fn drop(&mut self) {
        let mut script = self.script.lock().unwrap_or_else(PoisonError::into_inner);
        script.running.retain(|(i, _)| *i != self.index);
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
