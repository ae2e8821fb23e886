//! `GoToStart`: the mission's return leg, back to where the tour started.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use roomtour_robot::Pose2D;
use schemars::JsonSchema;
use serde::Deserialize;

use super::approach::{Approach, candidates};
use super::context::MissionContext;
use super::drive::{DriveEnd, drive, robot_pose};
use roomtour_core::limits;

use super::{ParamError, emit, keys};
use crate::mission::{GoalPurpose, MissionEvent};

/// Parameters of `GoToStart`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GoToStartParams {
    /// Where to return `[x, y, yaw]` (map frame, metres and radians); the start pose recorded
    /// by `AnalyzeMap` in `room_plan` when absent.
    pub pose: Option<[f64; 3]>,
    /// When the start pose itself cannot be reached: the radius, metres, of the circle of free
    /// poses around it that are tried instead.
    pub tolerance_m: f64,
    /// How many of those nearby poses are tried before the return counts as failed.
    pub attempts: u32,
}

impl Default for GoToStartParams {
    fn default() -> Self {
        Self {
            pose: None,
            tolerance_m: 0.5,
            attempts: 3,
        }
    }
}

/// Drives back to the start pose (given, or the one in `room_plan`); if navigation to it
/// fails, to up to `attempts` free poses `tolerance_m` around it.
///
/// Reads `room_plan` unless `pose` is given.
///
/// Outcomes: `succeeded` (back at the start or next to it), `aborted` (no pose reached, or the
/// navigation server is gone). A failed return is announced as a `return_failed` event.
pub struct GoToStart {
    params: GoToStartParams,
    mission: Arc<MissionContext>,
}

impl GoToStart {
    /// The behaviour with `params`.
    pub fn new(params: GoToStartParams, mission: Arc<MissionContext>) -> Result<Self, ParamError> {
        if let Some(p) = params.pose
            && !p.iter().all(|v| v.is_finite())
        {
            return Err(ParamError::new(
                "pose",
                "must be finite numbers [x, y, yaw]",
            ));
        }
        ParamError::in_range(
            "tolerance_m",
            params.tolerance_m,
            &limits::MISSION_DISTANCE_M,
        )?;
        if params.attempts > 100 {
            return Err(ParamError::new(
                "attempts",
                format!("{} is more than 100 attempts", params.attempts),
            ));
        }
        Ok(Self { params, mission })
    }

    fn fail(&self, ctx: &mut Context<'_>, pose: Pose2D, attempts: u32, reason: String) -> Outcome {
        tracing::warn!(path = %ctx.path(), "cannot return to the start: {reason}");
        ctx.explain(format!("cannot return to the start: {reason}"));
        emit(
            ctx,
            MissionEvent::ReturnFailed {
                pose,
                attempts,
                reason,
            },
        );
        Outcome::ABORTED
    }
}

#[async_trait]
impl State for GoToStart {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }

    fn input_keys(&self) -> Vec<KeySpec> {
        if self.params.pose.is_some() {
            Vec::new()
        } else {
            vec![keys::ROOM_PLAN.spec()]
        }
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let start = match self.params.pose {
            Some([x, y, yaw]) => Pose2D::new(x, y, yaw),
            None => ctx.get_ref(&keys::ROOM_PLAN)?.start,
        };
        let mut goals = vec![start];
        if self.params.attempts > 0 {
            let map = self.mission.inflated().await?;
            let snapshot = map.snapshot();
            let from = robot_pose(&self.mission).await;
            let approach = Approach {
                radius_m: self.params.tolerance_m,
                candidates: 16,
                attempts: self.params.attempts as usize,
            };
            // Nearby poses keep the start's heading: the robot is to park, not to look at it.
            goals.extend(
                candidates(&snapshot, (start.x, start.y), from, approach)
                    .into_iter()
                    .take(approach.attempts)
                    .map(|p| Pose2D::new(p.x, p.y, start.yaw)),
            );
        }
        let mut attempts = 0;
        let mut last_error = String::from("no free pose near the start");
        for goal in goals {
            ctx.pause_point().await;
            attempts += 1;
            match drive(&self.mission, ctx, goal, GoalPurpose::Return).await {
                DriveEnd::Reached(pose) => {
                    emit(ctx, MissionEvent::Returned { pose, attempts });
                    return Ok(Outcome::SUCCEEDED);
                }
                DriveEnd::Preempted => return Ok(Outcome::PREEMPTED),
                end if end.is_fatal() => {
                    return Ok(self.fail(ctx, start, attempts, format!("{end:?}")));
                }
                DriveEnd::Failed(e) => last_error = e.to_string(),
            }
        }
        Ok(self.fail(ctx, start, attempts, last_error))
    }
}
