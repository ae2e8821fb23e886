//! The tool changer at the wagon and the cleaner: both take their configured time on the
//! simulated clock (the camera keeps taking frames meanwhile), fail with the world's
//! probabilities, and cleaning removes the dirt whose centre its disc covers.

use std::f64::consts::PI;
use std::sync::Arc;

use async_trait::async_trait;
use rand::Rng;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::{CleanError, Clock, Pose2D, ToolError};
use tokio_util::sync::CancellationToken;

use super::Shared;
use super::report::Ending;

fn ending<O, E>(end: &ActionEnd<O, E>) -> Ending {
    match end {
        ActionEnd::Succeeded(_) => Ending::Succeeded,
        ActionEnd::Aborted(_) => Ending::Aborted,
        ActionEnd::Canceled => Ending::Canceled,
    }
}

/// Changes tools at the wagon.
pub struct SimToolChanger {
    shared: Arc<Shared>,
}

impl SimToolChanger {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }

    async fn change(
        &self,
        tool: String,
        cancel: &CancellationToken,
    ) -> ActionEnd<String, ToolError> {
        let shared = &self.shared;
        let Some(wagon) = &shared.wagon else {
            return ActionEnd::Aborted(ToolError::Failed(
                "this world has no tool wagon".to_string(),
            ));
        };
        if !wagon.tools.contains(&tool) {
            return ActionEnd::Aborted(ToolError::UnknownTool(tool));
        }
        let distance_m = shared.lock().pose.distance(&wagon.pose());
        if distance_m > shared.robot.wagon_reach_m {
            return ActionEnd::Aborted(ToolError::NotAtWagon { distance_m });
        }
        // In a fleet the wagon serves one robot at a time: the others wait their turn.
        if let Some(m) = &shared.member
            && m.link.take_wagon(m.index, cancel).await.is_err()
        {
            return ActionEnd::Canceled;
        }
        let stood = shared.stand(shared.robot.tool_change_s, cancel).await;
        if let Some(m) = &shared.member {
            m.link.release_wagon(m.index);
        }
        if stood.is_err() {
            return ActionEnd::Canceled;
        }
        let mut state = shared.lock();
        let p = shared.failures.tool_change;
        if p > 0.0 && state.rng.gen_bool(p) {
            return ActionEnd::Aborted(ToolError::Failed(format!(
                "simulated failure: {tool} did not latch"
            )));
        }
        state.mounted = Some(tool.clone());
        ActionEnd::Succeeded(tool)
    }
}

#[async_trait]
impl Action for SimToolChanger {
    type Goal = String;
    type Feedback = ();
    type Output = String;
    type Error = ToolError;

    async fn run(
        &self,
        tool: String,
        _feedback: FeedbackSender<()>,
        cancel: CancellationToken,
    ) -> ActionEnd<String, ToolError> {
        let end = match self.shared.take_body(&cancel).await {
            Ok(_body) => {
                self.shared.lock().recorder.tool_changes.goals += 1;
                self.change(tool, &cancel).await
            }
            Err(_) => ActionEnd::Canceled,
        };
        self.shared.lock().recorder.tool_changes.count(ending(&end));
        end
    }
}

/// Cleans a disc of floor around a goal within reach of the robot.
pub struct SimCleaner {
    shared: Arc<Shared>,
}

impl SimCleaner {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }

    async fn clean(&self, goal: Pose2D, cancel: &CancellationToken) -> ActionEnd<f64, CleanError> {
        let shared = &self.shared;
        let cfg = &shared.robot;
        let (mounted, distance) = {
            let state = shared.lock();
            (state.mounted.clone(), state.pose.distance(&goal))
        };
        let right_tool = match (&mounted, &cfg.cleaning_tool) {
            (None, _) => false,
            (Some(_), None) => true,
            (Some(m), Some(needed)) => m == needed,
        };
        if !right_tool {
            return ActionEnd::Aborted(CleanError::WrongTool { mounted });
        }
        if !distance.is_finite() || distance > cfg.clean_reach_m {
            return ActionEnd::Aborted(CleanError::Failed(format!(
                "goal is {distance:.2} m from the robot, out of the {:.2} m reach",
                cfg.clean_reach_m
            )));
        }
        if shared.stand(cfg.clean_s, cancel).await.is_err() {
            return ActionEnd::Canceled;
        }
        let now = shared.clock.now();
        let mut state = shared.lock();
        let p = shared.failures.cleaning;
        if p > 0.0 && state.rng.gen_bool(p) {
            return ActionEnd::Aborted(CleanError::Failed(
                "simulated failure: brush jammed".to_string(),
            ));
        }
        super::mark_cleaned(&mut state.dirt, goal.x, goal.y, cfg.clean_radius_m, now);
        if let Some(m) = &shared.member {
            m.link.cleaned_at(goal.x, goal.y);
        }
        ActionEnd::Succeeded(PI * cfg.clean_radius_m * cfg.clean_radius_m)
    }
}

#[async_trait]
impl Action for SimCleaner {
    type Goal = Pose2D;
    type Feedback = ();
    type Output = f64;
    type Error = CleanError;

    async fn run(
        &self,
        goal: Pose2D,
        _feedback: FeedbackSender<()>,
        cancel: CancellationToken,
    ) -> ActionEnd<f64, CleanError> {
        let end = match self.shared.take_body(&cancel).await {
            Ok(_body) => {
                self.shared.lock().recorder.cleaning.goals += 1;
                self.clean(goal, &cancel).await
            }
            Err(_) => ActionEnd::Canceled,
        };
        self.shared.lock().recorder.cleaning.count(ending(&end));
        end
    }
}
