//! The lifecycle of one action goal (accepted → executing → canceling → succeeded / aborted /
//! canceled): a transition function over [`GoalStatus`], small enough that a state-machine
//! library (and its proc macro in every embedder's build) is not worth it.

/// Where a goal is in its lifecycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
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

impl GoalStatus {
    /// Where `event` takes a goal in this status. Terminal statuses are final; a goal being
    /// canceled may still finish (or fail) before the cancel takes effect.
    fn after(self, event: GoalEvent) -> GoalStatus {
        use GoalEvent as E;
        use GoalStatus as S;
        match (self, event) {
            (S::Succeeded | S::Aborted | S::Canceled, _) => self,
            (_, E::Succeed) => S::Succeeded,
            (_, E::Abort) => S::Aborted,
            (_, E::Canceled) => S::Canceled,
            (S::Accepted, E::Execute) => S::Executing,
            (S::Executing | S::Canceling, E::Execute) => self,
            (S::Accepted | S::Executing | S::Canceling, E::CancelRequested) => S::Canceling,
        }
    }
}

/// One goal's lifecycle. Terminal statuses are final: later events are ignored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GoalLifecycle {
    status: GoalStatus,
}

impl GoalLifecycle {
    /// A goal that was just accepted.
    pub fn new() -> Self {
        GoalLifecycle {
            status: GoalStatus::Accepted,
        }
    }

    /// The current status.
    pub fn status(&self) -> GoalStatus {
        self.status
    }

    /// Feeds an event; returns the new status if it changed.
    pub fn handle(&mut self, event: GoalEvent) -> Option<GoalStatus> {
        let before = self.status;
        self.status = before.after(event);
        (self.status != before).then_some(self.status)
    }
}

impl Default for GoalLifecycle {
    fn default() -> Self {
        Self::new()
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
    fn every_status_and_event() {
        use GoalEvent as E;
        use GoalStatus as S;
        let events = [
            E::Execute,
            E::CancelRequested,
            E::Succeed,
            E::Abort,
            E::Canceled,
        ];
        // One row a status: where each event of `events` takes it (kept one row a line).
        #[rustfmt::skip]
        let table = [
            (S::Accepted, [S::Executing, S::Canceling, S::Succeeded, S::Aborted, S::Canceled]),
            (S::Executing, [S::Executing, S::Canceling, S::Succeeded, S::Aborted, S::Canceled]),
            (S::Canceling, [S::Canceling, S::Canceling, S::Succeeded, S::Aborted, S::Canceled]),
            (S::Succeeded, [S::Succeeded; 5]),
            (S::Aborted, [S::Aborted; 5]),
            (S::Canceled, [S::Canceled; 5]),
        ];
        for (from, row) in table {
            for (event, to) in events.into_iter().zip(row) {
                assert_eq!(from.after(event), to, "{from:?} on {event:?}");
            }
        }
    }

    #[test]
    fn finishing_while_canceling_wins() {
        let mut g = GoalLifecycle::new();
        g.handle(GoalEvent::Execute);
        g.handle(GoalEvent::CancelRequested);
        assert_eq!(g.handle(GoalEvent::Succeed), Some(GoalStatus::Succeeded));
    }
}
