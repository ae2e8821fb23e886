//! Driving to one goal on behalf of a behaviour: the navigation action with its feedback turned
//! into robot-pose events, cancelled through the behaviour's preemption.

use roomtour_core::Context;
use roomtour_core::action::{ActionEnd, FeedbackSender};
use roomtour_robot::{NavError, NavFeedback, Pose2D};
use tokio::sync::mpsc;

use super::context::MissionContext;
use super::{announce_finds, emit};
use crate::inflation::LiveObstacle;
use crate::mission::{GoalPurpose, MissionEvent};

/// Robot poses closer than this to the last one sent (metres, or radians of heading) are not
/// sent again: enough for a viewer's trail without flooding the event stream.
const POSE_STEP_M: f64 = 0.2;
const POSE_STEP_RAD: f64 = 0.3;

/// How one drive ended.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum DriveEnd {
    /// At the goal; the robot's final pose.
    Reached(Pose2D),
    /// Navigation gave up.
    Failed(NavError),
    /// The behaviour was preempted (the goal was cancelled).
    Preempted,
}

impl std::fmt::Display for DriveEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DriveEnd::Reached(p) => write!(f, "reached ({:.2}, {:.2})", p.x, p.y),
            DriveEnd::Failed(e) => write!(f, "{e}"),
            DriveEnd::Preempted => write!(f, "preempted"),
        }
    }
}

impl DriveEnd {
    /// Whether the failure means the navigation stack itself is gone (no point trying another
    /// goal).
    pub(crate) fn is_fatal(&self) -> bool {
        matches!(self, DriveEnd::Failed(NavError::ServerLost(_)))
    }
}

/// Thins out robot poses for the event stream.
#[derive(Debug, Default)]
struct PoseTrail {
    last: Option<Pose2D>,
}

impl PoseTrail {
    fn offer(&mut self, ctx: &Context<'_>, pose: Pose2D) {
        let far = self.last.is_none_or(|l| {
            l.distance(&pose) >= POSE_STEP_M || angle_diff(l.yaw, pose.yaw).abs() >= POSE_STEP_RAD
        });
        if far {
            self.last = Some(pose);
            emit(ctx, MissionEvent::RobotPose { pose });
        }
    }
}

/// `a - b` wrapped to (-π, π].
pub(crate) fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// Heading from (`x0`, `y0`) towards (`x1`, `y1`); 0 when they coincide.
pub(crate) fn heading(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    if (x1 - x0).hypot(y1 - y0) < 1e-9 {
        0.0
    } else {
        (y1 - y0).atan2(x1 - x0)
    }
}

/// Drives to `goal`; a preempt of `ctx` cancels the goal.
pub(crate) async fn drive(
    mission: &MissionContext,
    ctx: &Context<'_>,
    goal: Pose2D,
    purpose: GoalPurpose,
) -> DriveEnd {
    if ctx.preempt_requested() {
        return DriveEnd::Preempted;
    }
    emit(
        ctx,
        MissionEvent::Goal {
            pose: goal,
            purpose,
        },
    );
    let (tx, mut rx) = mpsc::channel::<NavFeedback>(64);
    let cancel = ctx.cancel_token();
    let navigator = &mission.robot().navigator;
    let run = navigator.run(goal, FeedbackSender::new(tx), cancel);
    tokio::pin!(run);
    let mut trail = PoseTrail::default();
    let end = loop {
        // Feedback first: which of the two is taken when both are ready must not depend on
        // chance, or the events (and the trace) of two runs of one seed would differ.
        tokio::select! {
            biased;
            Some(fb) = rx.recv() => {
                mission.observe(fb.pose).await;
                trail.offer(ctx, fb.pose);
                announce_finds(ctx, mission);
            }
            end = &mut run => break end,
        }
    };
    while let Ok(fb) = rx.try_recv() {
        mission.observe(fb.pose).await;
        trail.offer(ctx, fb.pose);
    }
    announce_finds(ctx, mission);
    let (reached, reason, result) = match end {
        ActionEnd::Succeeded(pose) => {
            mission.observe(pose).await;
            trail.offer(ctx, pose);
            (true, None, DriveEnd::Reached(pose))
        }
        ActionEnd::Aborted(e) => {
            if let NavError::GoalBlocked { x, y } = e {
                learn_blocked(mission, x, y).await;
            }
            (false, Some(e.to_string()), DriveEnd::Failed(e))
        }
        ActionEnd::Canceled if ctx.preempt_requested() => {
            (false, Some("canceled".into()), DriveEnd::Preempted)
        }
        // Cancelled by somebody else (the robot's own stack): a failure like any other.
        ActionEnd::Canceled => {
            let e = NavError::Failed {
                code: 0,
                message: "goal canceled by the navigation stack".into(),
            };
            (false, Some(e.to_string()), DriveEnd::Failed(e))
        }
    };
    emit(
        ctx,
        MissionEvent::GoalEnded {
            pose: goal,
            reached,
            reason,
        },
    );
    result
}

/// The robot found (`x`, `y`) blocked: put a live obstacle there, so that later checks (e.g.
/// inspection poses close by) skip it instead of driving there again.
async fn learn_blocked(mission: &MissionContext, x: f64, y: f64) {
    if let Ok(map) = mission.inflated().await
        && let Err(e) = map.add_obstacle(LiveObstacle { x, y, radius: 0.0 })
    {
        tracing::debug!("cannot mark ({x:.2}, {y:.2}) blocked: {e}");
    }
}

/// The robot's pose from its pose source, if it answers.
pub(crate) async fn robot_pose(mission: &MissionContext) -> Option<Pose2D> {
    mission.robot().pose.pose().await.ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn angle_diff_wraps() {
        assert!((angle_diff(PI - 0.1, -PI + 0.1) + 0.2).abs() < 1e-12);
        assert!((angle_diff(0.3, 0.1) - 0.2).abs() < 1e-12);
        assert!((heading(0.0, 0.0, 0.0, 1.0) - PI / 2.0).abs() < 1e-12);
        assert_eq!(heading(1.0, 1.0, 1.0, 1.0), 0.0);
    }
}
