//! `ChangeTool`: drive to the tool wagon and change to a named tool.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::action::{ActionEnd, FeedbackSender};
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use schemars::JsonSchema;
use serde::Deserialize;

use super::approach::{Approach, ApproachEnd, approach};
use super::context::MissionContext;
use super::drive::DriveEnd;
use super::go_to_next_dirt::check_approach;
use roomtour_core::limits;

use super::{ParamError, abort, emit, keys};
use crate::mission::{GoalPurpose, MissionEvent};

/// Parameters of `ChangeTool`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChangeToolParams {
    /// The tool to mount (e.g. `vacuum`).
    pub tool: String,
    /// Label of the fiducial marker on the tool wagon; its merged pose from the `markers`
    /// userdata locates the wagon.
    #[serde(default)]
    pub wagon_marker: Option<String>,
    /// The wagon's position `[x, y]` in the map frame, metres: used when no `wagon_marker` is
    /// given or the marker was not seen.
    #[serde(default)]
    pub wagon: Option<[f64; 2]>,
    /// Distance from the wagon at which the robot stops, facing it, metres.
    #[serde(default = "default_wagon_radius")]
    pub approach_radius_m: f64,
    /// Candidate poses on the circle around the wagon.
    #[serde(default = "default_candidates")]
    pub candidates: u32,
    /// Free candidates tried before giving up.
    #[serde(default = "default_attempts")]
    pub attempts: u32,
}

fn default_wagon_radius() -> f64 {
    0.7
}

fn default_candidates() -> u32 {
    16
}

fn default_attempts() -> u32 {
    4
}

/// Drives to a pose facing the tool wagon (located by its marker or given) at
/// `approach_radius_m` and changes to `tool`.
///
/// Reads `markers` when `wagon_marker` is given and something wrote it (declared as an output
/// so that it is optional); writes `tool`.
///
/// Outcomes: `succeeded`, `aborted` (wagon unknown or unreachable, tool change failed, or the
/// navigation server is gone).
pub struct ChangeTool {
    params: ChangeToolParams,
    approach: Approach,
    mission: Arc<MissionContext>,
}

impl ChangeTool {
    /// The behaviour with `params`.
    pub fn new(params: ChangeToolParams, mission: Arc<MissionContext>) -> Result<Self, ParamError> {
        if params.tool.trim().is_empty() {
            return Err(ParamError::new("tool", "must name a tool"));
        }
        if params.wagon_marker.is_none() && params.wagon.is_none() {
            return Err(ParamError::new(
                "wagon",
                "give the wagon's position `wagon: [x, y]` or its marker `wagon_marker: LABEL`",
            ));
        }
        if let Some([x, y]) = params.wagon
            && !(limits::COORDINATE_M.contains(x) && limits::COORDINATE_M.contains(y))
        {
            return Err(ParamError::new("wagon", "must be finite coordinates"));
        }
        let approach =
            check_approach(params.approach_radius_m, params.candidates, params.attempts)?;
        Ok(Self {
            params,
            approach,
            mission,
        })
    }
}

#[async_trait]
impl State for ChangeTool {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        // `markers` is read when present, never written: declaring it an output makes it
        // optional for the build-time key check (a mission may reach the wagon before any
        // detection ran, and then uses `wagon`).
        let mut keys = vec![keys::TOOL.spec()];
        if self.params.wagon_marker.is_some() {
            keys.push(keys::MARKERS.spec());
        }
        keys
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let from_marker = match &self.params.wagon_marker {
            Some(label) if ctx.contains(keys::MARKERS.name())? => ctx
                .get_ref(&keys::MARKERS)?
                .find(label)
                .map(|m| [m.pose.x, m.pose.y]),
            Some(_) => None,
            None => None,
        };
        // A robot of a fleet also knows the markers the others saw since its last merge.
        let from_marker = from_marker.or_else(|| {
            let label = self.params.wagon_marker.as_ref()?;
            let seat = self.mission.fleet()?;
            let m = seat.ledger.finds().markers();
            m.find(label).map(|m| [m.pose.x, m.pose.y])
        });
        let Some([x, y]) = from_marker.or(self.params.wagon) else {
            let reason = match &self.params.wagon_marker {
                Some(label) => format!(
                    "no tool wagon: its marker `{label}` was never seen and no `wagon` position is given"
                ),
                None => "no tool wagon position".to_string(),
            };
            return Ok(abort(ctx, reason));
        };
        let map = self.mission.inflated().await?;
        let snapshot = map.snapshot();
        let end = approach(
            &self.mission,
            ctx,
            &snapshot,
            (x, y),
            self.approach,
            GoalPurpose::ToolWagon,
        )
        .await;
        drop(snapshot);
        match end {
            ApproachEnd::Reached(_) => {}
            ApproachEnd::Stopped(DriveEnd::Preempted) => return Ok(Outcome::PREEMPTED),
            other => {
                return Ok(abort(
                    ctx,
                    format!("cannot reach the tool wagon at ({x:.2}, {y:.2}): {other}"),
                ));
            }
        }
        let end = self
            .mission
            .robot()
            .tools
            .run(
                self.params.tool.clone(),
                FeedbackSender::discard(),
                ctx.cancel_token(),
            )
            .await;
        match end {
            ActionEnd::Succeeded(tool) => {
                emit(ctx, MissionEvent::ToolChanged { tool: tool.clone() });
                ctx.set(&keys::TOOL, tool)?;
                Ok(Outcome::SUCCEEDED)
            }
            ActionEnd::Canceled if ctx.preempt_requested() => Ok(Outcome::PREEMPTED),
            ActionEnd::Aborted(e) => Ok(abort(
                ctx,
                format!("cannot change to `{}`: {e}", self.params.tool),
            )),
            ActionEnd::Canceled => Ok(abort(ctx, "tool change canceled by the robot".to_string())),
        }
    }
}
