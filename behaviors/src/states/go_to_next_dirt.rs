//! `GoToNextUnprocessedDirt`: approach the nearest dirt spot not handled yet.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use roomtour_robot::Pose2D;
use schemars::JsonSchema;
use serde::Deserialize;

use super::approach::{Approach, ApproachEnd, approach};
use super::context::MissionContext;
use super::detection::read_or_default;
use super::drive::robot_pose;
use roomtour_core::limits;

use super::{ParamError, abort, emit, keys};
use crate::inflation::InflatedMap;
use crate::mission::{DirtLedger, DirtStatus, GoalPurpose, MissionEvent};

/// The outcome when no dirt spot is left.
pub const NO_DIRT_LEFT: Outcome = Outcome::from_static("no_dirt_left");

/// Parameters of `GoToNextUnprocessedDirt`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GoToNextUnprocessedDirtParams {
    /// Distance from the spot at which the robot stops, facing it, metres (within the cleaner's
    /// reach).
    pub approach_radius_m: f64,
    /// Candidate poses on the circle around the spot.
    pub candidates: u32,
    /// Free candidates tried before the spot is marked unreached.
    pub attempts: u32,
}

impl Default for GoToNextUnprocessedDirtParams {
    fn default() -> Self {
        Self {
            approach_radius_m: 0.6,
            candidates: 16,
            attempts: 3,
        }
    }
}

pub(crate) fn check_approach(
    radius: f64,
    candidates: u32,
    attempts: u32,
) -> Result<Approach, ParamError> {
    ParamError::in_range("approach_radius_m", radius, &limits::MISSION_DISTANCE_M)?;
    if !(1..=360).contains(&candidates) {
        return Err(ParamError::new(
            "candidates",
            format!("{candidates} is not between 1 and 360"),
        ));
    }
    if attempts == 0 || attempts > 360 {
        return Err(ParamError::new(
            "attempts",
            format!("{attempts} is not between 1 and 360"),
        ));
    }
    Ok(Approach {
        radius_m: radius,
        candidates: candidates as usize,
        attempts: attempts as usize,
    })
}

/// Approaches the unprocessed dirt spot nearest to the robot (by path on the inflated map;
/// straight-line distance for spots no path reaches) on a pose facing it at
/// `approach_radius_m`. A spot no candidate pose can be reached for is marked `unreached` and
/// the next one is tried. A robot of a fleet first settles the spot it went for last in the
/// fleet's finds, then picks among every spot the fleet found that no other robot holds, and
/// holds the one it goes for (see [`crate::fleet::finds`]).
///
/// Reads and writes `dirt`; writes `current_dirt`.
///
/// Outcomes: `succeeded` (the robot faces `current_dirt`), `no_dirt_left`, `aborted` (the
/// navigation server is gone).
pub struct GoToNextUnprocessedDirt {
    approach: Approach,
    mission: Arc<MissionContext>,
}

impl GoToNextUnprocessedDirt {
    /// The behaviour with `params`.
    pub fn new(
        params: GoToNextUnprocessedDirtParams,
        mission: Arc<MissionContext>,
    ) -> Result<Self, ParamError> {
        let approach =
            check_approach(params.approach_radius_m, params.candidates, params.attempts)?;
        Ok(Self { approach, mission })
    }
}

/// The id of the unprocessed spot nearest to `from`, except the spots in `skip`.
fn nearest_spot(
    map: &InflatedMap,
    from: Option<Pose2D>,
    dirt: &DirtLedger,
    skip: &[u32],
    reach: f64,
) -> Option<u32> {
    let spots: Vec<_> = dirt
        .unprocessed()
        .filter(|s| !skip.contains(&s.id))
        .collect();
    let from = from?;
    // Spots lie on the floor, often closer to furniture than the robot may come: search for the
    // free cell nearest each within the approach radius.
    let cells: Vec<(usize, (usize, usize))> = spots
        .iter()
        .enumerate()
        .filter_map(|(i, s)| map.nearest_free_cell(s.x, s.y, reach).map(|c| (i, c)))
        .collect();
    let by_path = map
        .nearest_free_cell(from.x, from.y, 0.5)
        .and_then(|start| {
            let targets: Vec<(usize, usize)> = cells.iter().map(|(_, c)| *c).collect();
            map.search_grid()
                .nearest_target(start, &targets)
                .ok()
                .flatten()
        });
    match by_path {
        Some((k, _)) => Some(spots[cells[k].0].id),
        None => spots
            .iter()
            .min_by(|a, b| {
                let da = (a.x - from.x).hypot(a.y - from.y);
                let db = (b.x - from.x).hypot(b.y - from.y);
                da.total_cmp(&db)
            })
            .map(|s| s.id),
    }
}

#[async_trait]
impl State for GoToNextUnprocessedDirt {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, NO_DIRT_LEFT, Outcome::ABORTED]
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        vec![keys::DIRT.spec(), keys::CURRENT_DIRT.spec()]
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let mut dirt: DirtLedger = read_or_default(ctx, &keys::DIRT)?;
        let seat = self.mission.fleet();
        let map = self.mission.inflated().await?;
        loop {
            let mut skip = Vec::new();
            if let Some(seat) = seat {
                let finds = seat.ledger.finds();
                finds.settle(seat.robot, &dirt);
                dirt = finds.mirror(seat.robot, &dirt);
                skip = finds.held_by_others(seat.robot);
            }
            ctx.pause_point().await;
            if ctx.preempt_requested() {
                return Ok(Outcome::PREEMPTED);
            }
            let from = robot_pose(&self.mission).await;
            let snapshot = map.snapshot();
            let reach = self.approach.radius_m;
            let next = nearest_spot(&snapshot, from, &dirt, &skip, reach).or_else(|| {
                dirt.unprocessed()
                    .find(|s| !skip.contains(&s.id))
                    .map(|s| s.id)
            });
            let Some(id) = next else {
                ctx.set(&keys::DIRT, dirt)?;
                return Ok(NO_DIRT_LEFT);
            };
            if let Some(seat) = seat
                && !seat.ledger.finds().claim(seat.robot, id)
            {
                // Taken or settled by another robot since the mirror: look again.
                continue;
            }
            let Some(spot) = dirt.get(id).cloned() else {
                continue;
            };
            emit(ctx, MissionEvent::DirtTargeted { id });
            let end = approach(
                &self.mission,
                ctx,
                &snapshot,
                (spot.x, spot.y),
                self.approach,
                GoalPurpose::DirtApproach,
            )
            .await;
            drop(snapshot);
            match end {
                ApproachEnd::Reached(_) => {
                    ctx.set(&keys::DIRT, dirt)?;
                    ctx.set(&keys::CURRENT_DIRT, id)?;
                    return Ok(Outcome::SUCCEEDED);
                }
                ApproachEnd::Unreached(_) => {
                    if let Some(s) = dirt.get_mut(id) {
                        s.status = DirtStatus::Unreached;
                    }
                    emit(ctx, MissionEvent::DirtUnreached { id });
                    ctx.set(&keys::DIRT, dirt.clone())?;
                }
                ApproachEnd::Stopped(end) => {
                    if let Some(seat) = seat {
                        seat.ledger.finds().release(seat.robot);
                    }
                    ctx.set(&keys::DIRT, dirt)?;
                    if end == super::drive::DriveEnd::Preempted {
                        return Ok(Outcome::PREEMPTED);
                    }
                    return Ok(abort(ctx, format!("navigation lost: {end}")));
                }
            }
        }
    }
}
