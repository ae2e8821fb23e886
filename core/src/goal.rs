//! The lifecycle of one action goal (accepted → executing → canceling → succeeded / aborted /
//! canceled), as a statig state machine. The synchronous statig API is used on purpose: its
//! machines are `Send`, so the [`ActionState`](crate::ActionState) that drives one can run on
//! any tokio runtime (statig's async handlers are not `Send`).

use serde::{Deserialize, Serialize};

/// Where a goal is in its lifecycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalStatus {
    /// Handed to the action, not yet running.
    Accepted,
    /// Running.
    Executing,
    /// Asked to stop, not stopped yet.
    Canceling,
    /// Ended with a result.
    Succeeded,
    /// Ended without reaching the goal.
    Aborted,
    /// Ended because it was canceled.
    Canceled,
}

impl GoalStatus {
    /// Whether the goal has ended.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            GoalStatus::Succeeded | GoalStatus::Aborted | GoalStatus::Canceled
        )
    }

    /// The status as a word (`"executing"`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            GoalStatus::Accepted => "accepted",
            GoalStatus::Executing => "executing",
            GoalStatus::Canceling => "canceling",
            GoalStatus::Succeeded => "succeeded",
            GoalStatus::Aborted => "aborted",
            GoalStatus::Canceled => "canceled",
        }
    }
}

/// What happens to a goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalEvent {
    /// The action started running it.
    Execute,
    /// Someone asked to cancel it.
    CancelRequested,
    /// The action reached the goal.
    Succeed,
    /// The action gave up.
    Abort,
    /// The action stopped because it was canceled.
    Canceled,
}

mod machine {
    #![allow(missing_docs)]
    use super::GoalEvent;
    use statig::prelude::*;

    #[derive(Default)]
    pub(super) struct Lifecycle;

    #[state_machine(initial = "State::accepted()", state(derive(Debug, Clone, PartialEq)))]
    impl Lifecycle {
        #[state]
        fn accepted(event: &GoalEvent) -> Outcome<State> {
            match event {
                GoalEvent::Execute => Transition(State::executing()),
                GoalEvent::CancelRequested => Transition(State::canceling()),
                GoalEvent::Succeed => Transition(State::succeeded()),
                GoalEvent::Abort => Transition(State::aborted()),
                GoalEvent::Canceled => Transition(State::canceled()),
            }
        }

        #[state]
        fn executing(event: &GoalEvent) -> Outcome<State> {
            match event {
                GoalEvent::Execute => Handled,
                GoalEvent::CancelRequested => Transition(State::canceling()),
                GoalEvent::Succeed => Transition(State::succeeded()),
                GoalEvent::Abort => Transition(State::aborted()),
                GoalEvent::Canceled => Transition(State::canceled()),
            }
        }

        #[state]
        fn canceling(event: &GoalEvent) -> Outcome<State> {
            match event {
                GoalEvent::Execute | GoalEvent::CancelRequested => Handled,
                // The action may still finish (or fail) before the cancel takes effect.
                GoalEvent::Succeed => Transition(State::succeeded()),
                GoalEvent::Abort => Transition(State::aborted()),
                GoalEvent::Canceled => Transition(State::canceled()),
            }
        }

        #[state]
        fn succeeded(event: &GoalEvent) -> Outcome<State> {
            let _ = event;
            Handled
        }

        #[state]
        fn aborted(event: &GoalEvent) -> Outcome<State> {
            let _ = event;
            Handled
        }

        #[state]
        fn canceled(event: &GoalEvent) -> Outcome<State> {
            let _ = event;
            Handled
        }
    }

    pub(super) type Machine = statig::blocking::StateMachine<Lifecycle>;

    pub(super) fn status(state: &State) -> super::GoalStatus {
        use super::GoalStatus as S;
        match state {
            State::Accepted {} => S::Accepted,
            State::Executing {} => S::Executing,
            State::Canceling {} => S::Canceling,
            State::Succeeded {} => S::Succeeded,
            State::Aborted {} => S::Aborted,
            State::Canceled {} => S::Canceled,
        }
    }
}

/// One goal's lifecycle. Terminal statuses are final: later events are ignored.
pub struct GoalLifecycle {
    machine: machine::Machine,
}

impl GoalLifecycle {
    /// A goal that was just accepted.
    pub fn new() -> Self {
        use statig::blocking::IntoStateMachineExt as _;
        GoalLifecycle {
            machine: machine::Lifecycle.state_machine(),
        }
    }

    /// The current status.
    pub fn status(&self) -> GoalStatus {
        machine::status(self.machine.state())
    }

    /// Feeds an event; returns the new status if it changed.
    pub fn handle(&mut self, event: GoalEvent) -> Option<GoalStatus> {
        let before = self.status();
        self.machine.handle(&event);
        let after = self.status();
        (after != before).then_some(after)
    }
}

impl Default for GoalLifecycle {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for GoalLifecycle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GoalLifecycle")
            .field("status", &self.status())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_and_canceled_paths() {
        let mut g = GoalLifecycle::new();
        assert_eq!(g.status(), GoalStatus::Accepted);
        assert_eq!(g.handle(GoalEvent::Execute), Some(GoalStatus::Executing));
        assert_eq!(g.handle(GoalEvent::Execute), None);
        assert_eq!(
            g.handle(GoalEvent::CancelRequested),
            Some(GoalStatus::Canceling)
        );
        assert_eq!(g.handle(GoalEvent::Canceled), Some(GoalStatus::Canceled));
        // Terminal: nothing moves it any more.
        assert_eq!(g.handle(GoalEvent::Succeed), None);
        assert!(g.status().is_terminal());
    }

    #[test]
    fn finishing_while_canceling_wins() {
        let mut g = GoalLifecycle::new();
        g.handle(GoalEvent::Execute);
        g.handle(GoalEvent::CancelRequested);
        assert_eq!(g.handle(GoalEvent::Succeed), Some(GoalStatus::Succeeded));
    }
}
