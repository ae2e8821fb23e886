//! `GoToInspectLocation`: look at a cleaned spot again and mark it cleaned or failed.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use roomtour_robot::Detection;
use schemars::JsonSchema;
use serde::Deserialize;
use tokio::sync::broadcast;

use super::approach::{ApproachEnd, approach};
use super::context::MissionContext;
use super::drive::DriveEnd;
use super::go_to_next_dirt::check_approach;
use roomtour_core::limits;

use super::{ParamError, abort, emit, keys};
use crate::detections::to_map;
use crate::mission::{DirtLedger, DirtStatus, GoalPurpose, MissionEvent};

/// The outcome when the spot is not seen any more (or could not be looked at).
pub const CLEANED: Outcome = Outcome::from_static("cleaned");
/// The outcome when the spot is still seen.
pub const DIRTY: Outcome = Outcome::from_static("dirty");

/// Parameters of `GoToInspectLocation`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GoToInspectLocationParams {
    /// Distance from the spot to look at it from, metres (within the camera's range).
    pub look_distance_m: f64,
    /// Candidate poses on the circle around the spot.
    pub candidates: u32,
    /// Free candidates tried before giving up on looking.
    pub attempts: u32,
    /// A dirt detection closer than this to the spot (metres) means it is still dirty.
    pub match_m: f64,
    /// Cleaning attempts per spot: a spot still dirty after fewer attempts goes back to
    /// `unprocessed` (to be cleaned again), after this many it is `failed`.
    pub max_attempts: u32,
    /// Detection label of dirt.
    pub dirt_label: String,
}

impl Default for GoToInspectLocationParams {
    fn default() -> Self {
        Self {
            look_distance_m: 1.2,
            candidates: 16,
            attempts: 3,
            match_m: 0.3,
            max_attempts: 2,
            dirt_label: "dirt".into(),
        }
    }
}

/// Drives to a pose facing the current spot from `look_distance_m` with detection on, and
/// checks what the camera saw on the way in: a dirt detection within `match_m` of the spot
/// means it is still dirty. Clean: the spot is `cleaned` and verified. Dirty: back to
/// `unprocessed` while attempts remain, else `failed`. When no look pose can be reached the
/// spot keeps the status cleaning gave it, unverified, and the outcome follows that status.
/// Detection is left as it was (on when a `DetectionOn` session runs, else off).
///
/// Reads `current_dirt`; reads and writes `dirt`.
///
/// Outcomes: `cleaned`, `dirty`, `aborted` (the navigation server or the detector is gone).
pub struct GoToInspectLocation {
    params: GoToInspectLocationParams,
    approach: super::approach::Approach,
    mission: Arc<MissionContext>,
}

impl GoToInspectLocation {
    /// The behaviour with `params`.
    pub fn new(
        params: GoToInspectLocationParams,
        mission: Arc<MissionContext>,
    ) -> Result<Self, ParamError> {
        let approach = check_approach(params.look_distance_m, params.candidates, params.attempts)
            .map_err(|e| match e.field.as_str() {
            "approach_radius_m" => ParamError::new("look_distance_m", e.message),
            _ => e,
        })?;
        ParamError::in_range("match_m", params.match_m, &limits::MISSION_DISTANCE_M)?;
        if params.max_attempts == 0 {
            return Err(ParamError::new("max_attempts", "must be at least 1"));
        }
        Ok(Self {
            params,
            approach,
            mission,
        })
    }
}

/// Whether any dirt detection waiting in `rx` lies within `match_m` of (`x`, `y`).
fn still_seen(
    rx: &mut broadcast::Receiver<Detection>,
    label: &str,
    x: f64,
    y: f64,
    match_m: f64,
) -> bool {
    let mut seen = false;
    loop {
        match rx.try_recv() {
            Ok(d) if d.label == label => {
                let p = to_map(&d).translation;
                seen |= (p.x - x).hypot(p.y - y) < match_m;
            }
            Ok(_) | Err(broadcast::error::TryRecvError::Lagged(_)) => {}
            Err(_) => return seen,
        }
    }
}

#[async_trait]
impl State for GoToInspectLocation {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![CLEANED, DIRTY, Outcome::ABORTED]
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
        let Some((x, y)) = dirt.get(id).map(|s| (s.x, s.y)) else {
            return Err(StateError::failed(format!(
                "current dirt spot {id} is not in the `dirt` ledger"
            )));
        };
        let map = self.mission.inflated().await?;
        let detector = &self.mission.robot().detector;
        let session_on = self.mission.detection().is_running();
        let mut rx = detector.subscribe();
        if !session_on && let Err(e) = detector.set_enabled(true).await {
            return Ok(abort(ctx, format!("cannot switch detection on: {e}")));
        }
        let snapshot = map.snapshot();
        let end = approach(
            &self.mission,
            ctx,
            &snapshot,
            (x, y),
            self.approach,
            GoalPurpose::Verify,
        )
        .await;
        drop(snapshot);
        if !session_on && let Err(e) = detector.set_enabled(false).await {
            tracing::warn!(path = %ctx.path(), "cannot switch detection off: {e}");
        }
        let seen = still_seen(&mut rx, &self.params.dirt_label, x, y, self.params.match_m);
        let Some(spot) = dirt.get_mut(id) else {
            return Err(StateError::failed(format!("dirt spot {id} vanished")));
        };
        let outcome = match end {
            ApproachEnd::Stopped(DriveEnd::Preempted) => return Ok(Outcome::PREEMPTED),
            ApproachEnd::Stopped(end) => {
                return Ok(abort(ctx, format!("navigation lost: {end}")));
            }
            ApproachEnd::Unreached(_) => {
                // Could not look: keep what cleaning said, unverified.
                spot.verified = false;
                if spot.status == DirtStatus::Cleaned {
                    emit(
                        ctx,
                        MissionEvent::DirtCleaned {
                            id,
                            verified: false,
                        },
                    );
                    CLEANED
                } else {
                    DIRTY
                }
            }
            ApproachEnd::Reached(_) if seen => {
                spot.verified = true;
                if spot.attempts < self.params.max_attempts {
                    spot.status = DirtStatus::Unprocessed;
                } else {
                    spot.status = DirtStatus::Failed;
                    emit(
                        ctx,
                        MissionEvent::DirtFailed {
                            id,
                            reason: format!("still seen after {} cleaning attempts", spot.attempts),
                        },
                    );
                }
                DIRTY
            }
            ApproachEnd::Reached(_) => {
                spot.status = DirtStatus::Cleaned;
                spot.verified = true;
                emit(ctx, MissionEvent::DirtCleaned { id, verified: true });
                CLEANED
            }
        };
        ctx.set(&keys::DIRT, dirt)?;
        Ok(outcome)
    }
}
