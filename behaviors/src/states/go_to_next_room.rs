//! `GoToNextUnprocessedRoom`: drive into the next room of the sequence the mission is not done
//! with.

use std::sync::Arc;

use async_trait::async_trait;
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use roomtour_robot::Pose2D;
use schemars::JsonSchema;
use serde::Deserialize;

use super::context::MissionContext;
use super::detection::read_or_default;
use super::drive::{DriveEnd, drive, heading, robot_pose};
use super::{ParamError, abort, emit, keys};
use crate::inflation::InflatedMap;
use crate::mission::{GoalPurpose, MissionEvent, PlannedRoom, RoomLabels, RoomLedger, RoomStatus};

/// The outcome when every room is done.
pub const NO_ROOMS_LEFT: Outcome = Outcome::from_static("no_rooms_left");

/// Parameters of `GoToNextUnprocessedRoom`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GoToNextUnprocessedRoomParams {
    /// When the room's centre cannot be reached: how many random free locations inside the
    /// room to try before the room is marked unreachable.
    pub random_attempts: u32,
}

impl Default for GoToNextUnprocessedRoomParams {
    fn default() -> Self {
        Self { random_attempts: 5 }
    }
}

/// Drives into the next room of the plan that is neither inspected nor unreachable: to its
/// centre first; if navigation fails, to up to `random_attempts` random free locations inside
/// it (drawn from the mission seed and the room id, so runs replay exactly); if none is
/// reached the room is marked unreachable and the next room is tried.
///
/// Reads `room_plan`; reads and writes `rooms` (made from the plan when absent; the reached
/// room becomes `visiting`); writes `current_room`.
///
/// Outcomes: `succeeded` (the robot is in `current_room`), `no_rooms_left`, `aborted` (the
/// navigation server is gone).
pub struct GoToNextUnprocessedRoom {
    params: GoToNextUnprocessedRoomParams,
    mission: Arc<MissionContext>,
}

impl GoToNextUnprocessedRoom {
    /// The behaviour with `params`.
    pub fn new(
        params: GoToNextUnprocessedRoomParams,
        mission: Arc<MissionContext>,
    ) -> Result<Self, ParamError> {
        if params.random_attempts > 1000 {
            return Err(ParamError::new(
                "random_attempts",
                format!("{} is more than 1000 attempts", params.random_attempts),
            ));
        }
        Ok(Self { params, mission })
    }
}

/// Up to `n` distinct random free cells (map frame, cell centres) of room `room`, drawn with
/// `seed`.
pub(crate) fn random_room_locations(
    labels: &RoomLabels,
    map: &InflatedMap,
    room: &PlannedRoom,
    n: usize,
    seed: u64,
) -> Vec<(f64, f64)> {
    if labels.width() != map.width()
        || labels.height() != map.height()
        || n == 0
        || map.width() == 0
        || map.height() == 0
    {
        return Vec::new();
    }
    // The room's bounding box in cells, clamped to the grid.
    let t = map.transform();
    let clamp = |(c, r): (i64, i64)| {
        (
            c.clamp(0, map.width() as i64 - 1) as usize,
            r.clamp(0, map.height() as i64 - 1) as usize,
        )
    };
    let (ca, ra) = clamp(t.world_to_cell(room.bbox.min_x, room.bbox.max_y));
    let (cb, rb) = clamp(t.world_to_cell(room.bbox.max_x, room.bbox.min_y));
    let (c0, c1) = (ca.min(cb), ca.max(cb));
    let (r0, r1) = (ra.min(rb), ra.max(rb));
    let mut free = Vec::new();
    for row in r0..=r1 {
        for col in c0..=c1 {
            if labels.at_cell(col, row) == room.id && map.is_free_cell(col, row) {
                free.push((col, row));
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (u64::from(room.id) << 32));
    let k = n.min(free.len());
    sample(&mut rng, free.len(), k)
        .into_iter()
        .map(|i| map.cell_center(free[i].0, free[i].1))
        .collect()
}

#[async_trait]
impl State for GoToNextUnprocessedRoom {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, NO_ROOMS_LEFT, Outcome::ABORTED]
    }

    fn input_keys(&self) -> Vec<KeySpec> {
        vec![keys::ROOM_PLAN.spec()]
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        vec![keys::ROOMS.spec(), keys::CURRENT_ROOM.spec()]
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let plan = ctx.get(&keys::ROOM_PLAN)?;
        let mut ledger: RoomLedger = read_or_default(ctx, &keys::ROOMS)?;
        if ledger.rooms.is_empty() {
            ledger = RoomLedger::from_plan(&plan);
        }
        self.mission.detection().set_labels(plan.labels.clone());
        let map = self.mission.inflated().await?;
        loop {
            ctx.pause_point().await;
            if ctx.preempt_requested() {
                ctx.set(&keys::ROOMS, ledger)?;
                return Ok(Outcome::PREEMPTED);
            }
            // In a fleet the next room of this robot's share (claimed for it), else the plan's.
            let next = match self.mission.fleet() {
                Some(seat) => seat.ledger.next_room(seat.robot, &plan, &map.snapshot()),
                None => ledger.next_unprocessed().map(|r| r.id),
            };
            let Some(id) = next else {
                ctx.set(&keys::ROOMS, ledger)?;
                return Ok(NO_ROOMS_LEFT);
            };
            let Some(room) = plan.room(id).cloned() else {
                return Err(StateError::failed(format!(
                    "room {id} of the `rooms` ledger is not in the `room_plan`"
                )));
            };
            let snapshot = map.snapshot();
            let mut targets = Vec::with_capacity(1 + self.params.random_attempts as usize);
            if snapshot.is_free(room.centre.0, room.centre.1) {
                targets.push(room.centre);
            }
            targets.extend(random_room_locations(
                &plan.labels,
                &snapshot,
                &room,
                self.params.random_attempts as usize,
                self.mission.settings().seed,
            ));
            drop(snapshot);
            let mut entered = None;
            for (x, y) in targets {
                ctx.pause_point().await;
                let yaw = match robot_pose(&self.mission).await {
                    Some(p) => heading(p.x, p.y, x, y),
                    None => 0.0,
                };
                if let Some(rec) = ledger.get_mut(id) {
                    rec.entry_attempts += 1;
                }
                match drive(
                    &self.mission,
                    ctx,
                    Pose2D::new(x, y, yaw),
                    GoalPurpose::RoomEntry,
                )
                .await
                {
                    DriveEnd::Reached(p) => {
                        entered = Some(p);
                        break;
                    }
                    DriveEnd::Preempted => {
                        ctx.set(&keys::ROOMS, ledger)?;
                        return Ok(Outcome::PREEMPTED);
                    }
                    end if end.is_fatal() => {
                        ctx.set(&keys::ROOMS, ledger)?;
                        return Ok(abort(ctx, format!("navigation lost: {end}")));
                    }
                    DriveEnd::Failed(_) => {}
                }
            }
            let Some(rec) = ledger.get_mut(id) else {
                continue;
            };
            match entered {
                Some(pose) => {
                    rec.status = RoomStatus::Visiting;
                    rec.entered_at = Some(pose);
                    emit(ctx, MissionEvent::RoomEntered { room: id, pose });
                    ctx.set(&keys::ROOMS, ledger)?;
                    ctx.set(&keys::CURRENT_ROOM, id)?;
                    return Ok(Outcome::SUCCEEDED);
                }
                None => {
                    rec.status = RoomStatus::Unreachable;
                    let attempts = rec.entry_attempts;
                    emit(ctx, MissionEvent::RoomUnreachable { room: id, attempts });
                    ctx.set(&keys::ROOMS, ledger.clone())?;
                }
            }
        }
    }
}
