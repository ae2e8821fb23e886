//! `InspectRoom`: visit the current room's inspection poses, cheapest next.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use roomtour_robot::Pose2D;

use super::context::MissionContext;
use super::detection::merge_collected;
use super::drive::{DriveEnd, drive, heading, robot_pose};
use roomtour_core::limits;

use super::inspect_params::{InspectRoomParams, Planner};
use super::{ParamError, abort, announce_finds, emit, inspect_coverage as coverage, keys};
use crate::inflation::InflatedMap;
use crate::inspection::{inspection_points, order_cheapest_next, room_bbox};
use crate::mission::{
    GoalPurpose, InspectionPose, MissionEvent, PoseStatus, RoomLedger, RoomPlan, RoomStatus,
};

/// Visits the inspection poses of `current_room`: a grid every `step_m` over the room, kept
/// where the label is the room's and the clearance is at least `clearance_m`. The next pose is
/// always the one with the shortest path from where the robot is; a pose the live inflated map
/// shows blocked is skipped (`skipped_blocked`), one navigation cannot reach after `retries`
/// more tries is skipped (`skipped_unreachable`). The room is inspected when no pose is left.
/// A room whose inspection was interrupted (preempted, resumed from a journal) carries on with
/// the poses still to do.
///
/// Reads `room_plan` and `current_room`; reads and writes `rooms` (the room's poses and status).
///
/// Outcomes: `succeeded` (the room is inspected), `aborted` (the navigation server is gone).
pub struct InspectRoom {
    params: InspectRoomParams,
    mission: Arc<MissionContext>,
}

impl InspectRoom {
    /// The behaviour with `params`.
    pub fn new(
        params: InspectRoomParams,
        mission: Arc<MissionContext>,
    ) -> Result<Self, ParamError> {
        params
            .grid()
            .check()
            .map_err(|e| ParamError::new(e.field, e.source.to_string()))?;
        if params.retries > 100 {
            return Err(ParamError::new("retries", "at most 100 retries"));
        }
        ParamError::in_range(
            "candidate_step_m",
            params.candidate_step_m,
            &limits::MISSION_DISTANCE_M,
        )?;
        if params.candidate_step_m < 0.05 {
            return Err(ParamError::new(
                "candidate_step_m",
                format!(
                    "{} m is finer than the 0.05 m candidates may be apart",
                    params.candidate_step_m
                ),
            ));
        }
        ParamError::in_range(
            "min_patch_m2",
            params.min_patch_m2,
            &limits::MISSION_AREA_M2,
        )?;
        if params.revisits > 20 {
            return Err(ParamError::new("revisits", "at most 20 rounds"));
        }
        Ok(Self { params, mission })
    }

    /// The room's poses in planned (cheapest-next) order from `from`, and the points no path
    /// reaches.
    fn plan_poses(
        &self,
        map: &InflatedMap,
        plan: &RoomPlan,
        room: u32,
        from: Pose2D,
    ) -> Result<Vec<InspectionPose>, StateError> {
        let labels = plan.labels.as_slice();
        if plan.labels.width() != map.width() || plan.labels.height() != map.height() {
            return Err(StateError::failed(format!(
                "room labels are {}x{} but the map is {}x{}",
                plan.labels.width(),
                plan.labels.height(),
                map.width(),
                map.height()
            )));
        }
        // A room id the label grid cannot hold has no cell.
        let Ok(room) = u16::try_from(room) else {
            return Ok(Vec::new());
        };
        let Some(bbox) = room_bbox(labels, map.width(), room) else {
            return Ok(Vec::new());
        };
        let mut points = inspection_points(map, labels, room, bbox, self.params.grid())
            .map_err(|e| StateError::failed(e.to_string()))?;
        points.truncate(self.params.max_poses as usize);
        let Ok(route) = order_cheapest_next(map, from, &points) else {
            // The robot stands where the inflated map is blocked: keep the grid order; the
            // visiting order is decided pose by pose anyway.
            return Ok(points
                .into_iter()
                .map(|(x, y)| InspectionPose {
                    pose: Pose2D::new(x, y, from.yaw),
                    status: PoseStatus::Todo,
                })
                .collect());
        };
        let mut poses: Vec<InspectionPose> = route
            .poses
            .into_iter()
            .map(|pose| InspectionPose {
                pose,
                status: PoseStatus::Todo,
            })
            .collect();
        poses.extend(route.unreachable.into_iter().map(|(x, y)| InspectionPose {
            pose: Pose2D::new(x, y, from.yaw),
            status: PoseStatus::SkippedUnreachable,
        }));
        Ok(poses)
    }
}

/// The index (into `poses`) of the pose still to do nearest to `from` by path on `map`, with the
/// heading the robot arrives with. When no path leads to any (the robot may stand where the
/// inflated map is blocked, or the map may be wrong), the straight-line nearest, so that
/// navigation has the last word. `None` when no pose is left.
fn cheapest_next(
    map: &InflatedMap,
    from: Pose2D,
    poses: &[InspectionPose],
) -> Option<(usize, f64)> {
    let todo: Vec<usize> = poses
        .iter()
        .enumerate()
        .filter(|(_, p)| p.status == PoseStatus::Todo)
        .map(|(i, _)| i)
        .collect();
    let by_path = map
        .nearest_free_cell(from.x, from.y, 0.5)
        .and_then(|start| {
            let (idx, cells): (Vec<usize>, Vec<(usize, usize)>) = todo
                .iter()
                .filter_map(|&i| {
                    map.cell_at(poses[i].pose.x, poses[i].pose.y)
                        .map(|c| (i, c))
                })
                .unzip();
            let (k, path) = map
                .search_grid()
                .nearest_target(start, &cells)
                .ok()
                .flatten()?;
            let yaw = match path.cells.as_slice() {
                [.., a, b] => {
                    (a.1 as f64 - b.1 as f64).atan2(b.0 as f64 - a.0 as f64)
                        + map.transform().origin().yaw
                }
                _ => poses[idx[k]].pose.yaw,
            };
            Some((idx[k], yaw))
        });
    by_path.or_else(|| {
        let i = *todo.iter().min_by(|&&a, &&b| {
            poses[a]
                .pose
                .distance(&from)
                .total_cmp(&poses[b].pose.distance(&from))
        })?;
        let p = poses[i].pose;
        Some((i, heading(from.x, from.y, p.x, p.y)))
    })
}

#[async_trait]
impl State for InspectRoom {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }

    fn input_keys(&self) -> Vec<KeySpec> {
        vec![
            keys::ROOM_PLAN.spec(),
            keys::CURRENT_ROOM.spec(),
            keys::ROOMS.spec(),
        ]
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        // `dirt` and `markers`: what the running detection collected in the room is merged
        // when the room ends (see `execute`).
        vec![keys::ROOMS.spec(), keys::DIRT.spec(), keys::MARKERS.spec()]
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let result = self.inspect(ctx).await;
        // The room is recorded as inspected together with what was seen in it, never before
        // (a journal synced in between would lose those detections on a crash).
        let session = self.mission.detection();
        if let Some((collected, params)) = session.checkpoint().await {
            merge_collected(ctx, &self.mission, &collected, &params)?;
        }
        result
    }
}

impl InspectRoom {
    async fn inspect(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        match self.params.planner {
            Planner::Grid => self.inspect_grid(ctx).await,
            Planner::Coverage => coverage::inspect(&self.params, &self.mission, ctx).await,
        }
    }

    async fn inspect_grid(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let room = ctx.get(&keys::CURRENT_ROOM)?;
        let mut ledger: RoomLedger = ctx.get(&keys::ROOMS)?;
        let map = self.mission.inflated().await?;
        let mut at = match robot_pose(&self.mission).await {
            Some(p) => p,
            None => ledger
                .get(room)
                .and_then(|r| r.entered_at)
                .unwrap_or_default(),
        };
        let Some(record) = ledger.get(room) else {
            return Err(StateError::failed(format!(
                "current room {room} is not in the `rooms` ledger"
            )));
        };
        if record.poses.is_empty() {
            // Planned on the static inflated map, so that what live obstacles cover now is
            // planned and reported as skipped rather than silently left out.
            let static_map = map.static_snapshot();
            let poses = {
                let plan = ctx.get_ref(&keys::ROOM_PLAN)?;
                self.plan_poses(&static_map, plan, room, at)?
            };
            drop(static_map);
            emit(
                ctx,
                MissionEvent::InspectionPlanned {
                    room,
                    poses: poses.iter().map(|p| p.pose).collect(),
                },
            );
            for (index, p) in poses.iter().enumerate() {
                if p.status != PoseStatus::Todo {
                    emit(
                        ctx,
                        MissionEvent::InspectionPose {
                            room,
                            index,
                            status: p.status,
                        },
                    );
                }
            }
            if let Some(r) = ledger.get_mut(room) {
                r.poses = poses;
                r.status = RoomStatus::Visiting;
            }
        }
        let mut poses = ledger
            .get(room)
            .map(|r| r.poses.clone())
            .unwrap_or_default();
        let finish = |ctx: &mut Context<'_>,
                      mut ledger: RoomLedger,
                      poses: Vec<InspectionPose>,
                      done: bool|
         -> Result<(), StateError> {
            if let Some(r) = ledger.get_mut(room) {
                r.poses = poses;
                if done {
                    r.status = RoomStatus::Inspected;
                }
            }
            ctx.set(&keys::ROOMS, ledger)?;
            Ok(())
        };
        let mut failures = vec![0u32; poses.len()];
        loop {
            ctx.pause_point().await;
            announce_finds(ctx, &self.mission);
            if ctx.preempt_requested() {
                finish(ctx, ledger, poses, false)?;
                return Ok(Outcome::PREEMPTED);
            }
            let snapshot = map.snapshot();
            // Poses the live map shows blocked now are skipped (a path search would only see
            // them as unreachable).
            for (index, p) in poses.iter_mut().enumerate() {
                if p.status == PoseStatus::Todo && !snapshot.is_free(p.pose.x, p.pose.y) {
                    p.status = PoseStatus::SkippedBlocked;
                    emit(
                        ctx,
                        MissionEvent::InspectionPose {
                            room,
                            index,
                            status: p.status,
                        },
                    );
                }
            }
            let Some((i, yaw)) = cheapest_next(&snapshot, at, &poses) else {
                break;
            };
            drop(snapshot);
            let target = Pose2D::new(poses[i].pose.x, poses[i].pose.y, yaw);
            let status = match drive(&self.mission, ctx, target, GoalPurpose::Inspection).await {
                DriveEnd::Reached(p) => {
                    at = p;
                    Some(PoseStatus::Reached)
                }
                DriveEnd::Preempted => {
                    finish(ctx, ledger, poses, false)?;
                    return Ok(Outcome::PREEMPTED);
                }
                end if end.is_fatal() => {
                    finish(ctx, ledger, poses, false)?;
                    return Ok(abort(ctx, format!("navigation lost: {end}")));
                }
                DriveEnd::Failed(_) => {
                    if let Some(p) = robot_pose(&self.mission).await {
                        at = p;
                    }
                    failures[i] += 1;
                    (failures[i] > self.params.retries).then_some(PoseStatus::SkippedUnreachable)
                }
            };
            if let Some(status) = status {
                poses[i].status = status;
                poses[i].pose.yaw = yaw;
                emit(
                    ctx,
                    MissionEvent::InspectionPose {
                        room,
                        index: i,
                        status,
                    },
                );
            }
        }
        let reached = poses
            .iter()
            .filter(|p| p.status == PoseStatus::Reached)
            .count();
        let planned = poses.len();
        let seen = coverage::measure(&self.mission, ctx, room, at).await?;
        if let Some(r) = ledger.get_mut(room) {
            r.coverage.clone_from(&seen);
        }
        finish(ctx, ledger, poses, true)?;
        emit(
            ctx,
            MissionEvent::RoomInspected {
                room,
                poses_planned: planned,
                poses_reached: reached,
                coverage: seen.map(|c| c.fraction()),
            },
        );
        Ok(Outcome::SUCCEEDED)
    }
}
