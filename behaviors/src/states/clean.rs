//! `Clean`: clean the current dirt spot.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::action::{ActionEnd, FeedbackSender};
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use roomtour_robot::Pose2D;
use schemars::JsonSchema;
use serde::Deserialize;

use super::context::MissionContext;
use super::drive::{heading, robot_pose};
use super::{ParamError, emit, keys};
use crate::mission::{DirtLedger, DirtStatus, MissionEvent};

/// Parameters of `Clean` (none).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CleanParams {}

/// Cleans at the current dirt spot (the cleaner's goal: the spot's position, heading from the
/// robot towards it). Success marks the spot `cleaned` (not yet verified; see
/// `GoToInspectLocation`); failure marks it `failed`.
///
/// Reads `current_dirt`; reads and writes `dirt`.
///
/// Outcomes: `succeeded`, `aborted` (the cleaner failed).
pub struct Clean {
    mission: Arc<MissionContext>,
}

impl Clean {
    /// The behaviour.
    pub fn new(_params: CleanParams, mission: Arc<MissionContext>) -> Result<Self, ParamError> {
        Ok(Self { mission })
    }
}

#[async_trait]
impl State for Clean {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }

    fn input_keys(&self) -> Vec<KeySpec> {
        vec![keys::CURRENT_DIRT.spec(), keys::DIRT.spec()]
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        vec![keys::DIRT.spec()]
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let id = ctx.get(&keys::CURRENT_DIRT)?;
        let mut dirt: DirtLedger = ctx.get(&keys::DIRT)?;
        let Some(spot) = dirt.get_mut(id) else {
            return Err(StateError::failed(format!(
                "current dirt spot {id} is not in the `dirt` ledger"
            )));
        };
        let yaw = match robot_pose(&self.mission).await {
            Some(p) => heading(p.x, p.y, spot.x, spot.y),
            None => 0.0,
        };
        let goal = Pose2D::new(spot.x, spot.y, yaw);
        spot.attempts += 1;
        let end = self
            .mission
            .robot()
            .cleaner
            .run(goal, FeedbackSender::discard(), ctx.cancel_token())
            .await;
        let outcome = match end {
            ActionEnd::Succeeded(_) => {
                spot.status = DirtStatus::Cleaned;
                spot.verified = false;
                Outcome::SUCCEEDED
            }
            ActionEnd::Canceled if ctx.preempt_requested() => Outcome::PREEMPTED,
            failed => {
                let reason = match failed {
                    ActionEnd::Aborted(e) => e.to_string(),
                    _ => "canceled by the robot".to_owned(),
                };
                spot.status = DirtStatus::Failed;
                emit(ctx, MissionEvent::DirtFailed { id, reason });
                Outcome::ABORTED
            }
        };
        ctx.set(&keys::DIRT, dirt)?;
        Ok(outcome)
    }
}
