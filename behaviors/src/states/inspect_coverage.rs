//! `InspectRoom` with the coverage planner: drive to the planned viewpoints in order and turn
//! through their headings, skip a viewpoint once the live coverage grid shows its floor seen,
//! then look again at unseen patches of the room's floor (bounded rounds).

use std::sync::Arc;

use roomtour_core::{Context, Outcome, StateError};
use roomtour_robot::Pose2D;

use super::context::MissionContext;
use super::drive::{DriveEnd, drive, robot_pose};
use super::inspect_params::InspectRoomParams;
use super::{abort, announce_finds, emit, keys};
use crate::coverage::{CoverageOptions, RoomArea, RoomViews, Viewpoint, window_margin_m};
use crate::mission::{
    GoalPurpose, InspectionPose, MAX_UNSEEN_RUNS, MissionEvent, PoseStatus, RoomCoverage,
    RoomLedger, RoomPlan, RoomStatus,
};

/// About how many times the unseen floor of a room is sent while it is inspected (a change of
/// this fraction of its floor is sent).
const UNSEEN_UPDATES: usize = 50;
/// Most unseen patches looked at again in one round.
const PATCHES_PER_ROUND: usize = 10;

fn failed(e: impl std::fmt::Display) -> StateError {
    StateError::failed(e.to_string())
}

/// What the poses of one viewpoint are for.
#[derive(Debug, Clone)]
struct Group {
    /// Floor cells (target numbers) it is to see.
    cells: Vec<u32>,
    /// Its candidate viewpoint.
    candidate: usize,
}

/// The room's poses and what they belong to, as the inspection goes on.
struct Tour {
    poses: Vec<InspectionPose>,
    /// The group of each pose (`None` for poses of a resumed plan).
    group: Vec<Option<usize>>,
    groups: Vec<Group>,
    failures: Vec<u32>,
}

impl Tour {
    fn add(&mut self, v: &Viewpoint, max_poses: usize) -> usize {
        let g = self.groups.len();
        self.groups.push(Group {
            cells: v.cells.clone(),
            candidate: v.candidate,
        });
        let mut added = 0;
        for &yaw in &v.yaws {
            if self.poses.len() >= max_poses {
                break;
            }
            self.poses.push(InspectionPose {
                pose: Pose2D::new(v.x, v.y, yaw),
                status: PoseStatus::Todo,
            });
            self.group.push(Some(g));
            self.failures.push(0);
            added += 1;
        }
        added
    }

    /// Sets pose `i` and every pose still to do at the same spot to `status`, with events.
    fn skip_spot(&mut self, ctx: &Context<'_>, room: u32, i: usize, status: PoseStatus) {
        let at = self.poses[i].pose;
        for (index, p) in self.poses.iter_mut().enumerate() {
            let same = index == i || (p.status == PoseStatus::Todo && p.pose.distance(&at) < 1e-6);
            if same {
                p.status = status;
                emit(
                    ctx,
                    MissionEvent::InspectionPose {
                        room,
                        index,
                        status,
                    },
                );
            }
        }
    }
}

/// Inspects `current_room` with the coverage planner; see [`super::InspectRoom`].
pub(super) async fn inspect(
    params: &InspectRoomParams,
    mission: &Arc<MissionContext>,
    ctx: &mut Context<'_>,
) -> Result<Outcome, StateError> {
    let room = ctx.get(&keys::CURRENT_ROOM)?;
    let mut ledger: RoomLedger = ctx.get(&keys::ROOMS)?;
    let live = mission.inflated().await.map_err(failed)?;
    let grid = mission.map().await.map_err(failed)?;
    let mut at = match robot_pose(mission).await {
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
    let resumed = !record.poses.is_empty();
    let options = CoverageOptions {
        candidate_step_m: params.candidate_step_m,
        min_gain_m2: params.min_patch_m2 / 2.0,
        ..CoverageOptions::default()
    };
    let views = {
        let plan: &RoomPlan = ctx.get_ref(&keys::ROOM_PLAN)?;
        if plan.labels.width() != grid.width() || plan.labels.height() != grid.height() {
            return Err(StateError::failed(format!(
                "room labels are {}x{} but the map is {}x{}",
                plan.labels.width(),
                plan.labels.height(),
                grid.width(),
                grid.height()
            )));
        }
        let rays = mission.rays(&grid);
        RoomViews::new(
            grid.clone(),
            &live.static_snapshot(),
            plan.labels.as_slice(),
            room,
            at,
            rays,
            options,
        )
        .map_err(failed)?
    };
    let max_poses = params.max_poses as usize;
    let mut tour = Tour {
        poses: Vec::new(),
        group: Vec::new(),
        groups: Vec::new(),
        failures: Vec::new(),
    };
    if resumed {
        tour.poses = record.poses.clone();
        tour.group = vec![None; tour.poses.len()];
        tour.failures = vec![0; tour.poses.len()];
    } else {
        if let Some(views) = &views {
            let plan = mission.with_seen(|g| views.plan(at, |i| g.is_some_and(|g| g.is_seen(i))));
            tracing::debug!(
                room,
                viewpoints = plan.viewpoints.len(),
                floor = plan.floor_cells,
                predicted = plan.predicted_cells,
                views_cast = plan.views_cast,
                "coverage plan"
            );
            for v in &plan.viewpoints {
                tour.add(v, max_poses);
            }
        }
        emit(
            ctx,
            MissionEvent::InspectionPlanned {
                room,
                poses: tour.poses.iter().map(|p| p.pose).collect(),
            },
        );
        if let Some(r) = ledger.get_mut(room) {
            r.poses.clone_from(&tour.poses);
            r.status = RoomStatus::Visiting;
        }
    }
    let finish = |ctx: &mut Context<'_>,
                  mut ledger: RoomLedger,
                  poses: Vec<InspectionPose>,
                  coverage: Option<Option<RoomCoverage>>|
     -> Result<(), StateError> {
        if let Some(r) = ledger.get_mut(room) {
            r.poses = poses;
            if let Some(c) = coverage {
                r.status = RoomStatus::Inspected;
                r.coverage = c;
            }
        }
        ctx.set(&keys::ROOMS, ledger)?;
        Ok(())
    };
    let res = grid.resolution();
    let min_patch_cells = ((params.min_patch_m2 / (res * res)).ceil() as usize).max(1);
    let min_gain_cells = min_patch_cells.div_ceil(2);
    let mut excluded: Vec<usize> = Vec::new();
    let mut rounds = 0;
    let mut i = 0;
    let mut unseen_sent = None;
    loop {
        if let Some(views) = &views {
            // At most about `UNSEEN_UPDATES` updates a room.
            let step = min_gain_cells.max(views.area().len() / UNSEEN_UPDATES);
            send_unseen(ctx, mission, room, views.area(), &mut unseen_sent, step);
        }
        while i < tour.poses.len() && tour.poses[i].status != PoseStatus::Todo {
            i += 1;
        }
        if i == tour.poses.len() {
            // The planned poses are done: look again where the floor is still unseen.
            let Some(views) = &views else { break };
            if rounds >= params.revisits || tour.poses.len() >= max_poses {
                break;
            }
            rounds += 1;
            let again = mission.with_seen(|g| {
                let g = g?;
                let seen = |k: usize| g.is_seen(k);
                let patches = views.area().unseen_patches(seen, min_patch_cells);
                let mut out: Vec<Viewpoint> = Vec::new();
                for patch in patches.iter().take(PATCHES_PER_ROUND) {
                    let taken: Vec<usize> = excluded
                        .iter()
                        .copied()
                        .chain(out.iter().map(|v| v.candidate))
                        .collect();
                    if let Some(v) = views.view_of(patch, at, &taken) {
                        out.push(v);
                    }
                }
                Some(out)
            });
            let Some(mut again) = again.filter(|a| !a.is_empty()) else {
                break;
            };
            // Nearest first from where the robot is.
            let mut from = at;
            let mut ordered = Vec::with_capacity(again.len());
            while !again.is_empty() {
                let k = (0..again.len())
                    .min_by(|&a, &b| {
                        let d = |v: &Viewpoint| (v.x - from.x).hypot(v.y - from.y);
                        d(&again[a]).total_cmp(&d(&again[b]))
                    })
                    .unwrap_or(0);
                let v = again.swap_remove(k);
                from = Pose2D::new(v.x, v.y, 0.0);
                ordered.push(v);
            }
            for v in &ordered {
                excluded.push(v.candidate);
                tour.add(v, max_poses);
            }
            tracing::debug!(
                room,
                round = rounds,
                viewpoints = ordered.len(),
                "coverage revisit"
            );
            emit(
                ctx,
                MissionEvent::InspectionPlanned {
                    room,
                    poses: tour.poses.iter().map(|p| p.pose).collect(),
                },
            );
            continue;
        }
        ctx.pause_point().await;
        announce_finds(ctx, mission);
        if ctx.preempt_requested() {
            finish(ctx, ledger, tour.poses, None)?;
            return Ok(Outcome::PREEMPTED);
        }
        let snapshot = live.snapshot();
        for (index, p) in tour.poses.iter_mut().enumerate() {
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
        drop(snapshot);
        if tour.poses[i].status != PoseStatus::Todo {
            continue;
        }
        // A viewpoint whose floor the camera has seen meanwhile is not needed any more.
        if let (Some(g), Some(views)) = (tour.group[i], &views) {
            let area = views.area();
            let unseen = mission.with_seen(|seen| {
                seen.map(|s| {
                    tour.groups[g]
                        .cells
                        .iter()
                        .filter(|&&t| !s.is_seen(area.target_index(t)))
                        .count()
                })
            });
            if unseen.is_some_and(|u| u < min_gain_cells) {
                for k in i..tour.poses.len() {
                    if tour.group[k] == Some(g) && tour.poses[k].status == PoseStatus::Todo {
                        tour.poses[k].status = PoseStatus::SkippedSeen;
                        emit(
                            ctx,
                            MissionEvent::InspectionPose {
                                room,
                                index: k,
                                status: PoseStatus::SkippedSeen,
                            },
                        );
                    }
                }
                continue;
            }
        }
        let target = tour.poses[i].pose;
        match drive(mission, ctx, target, GoalPurpose::Inspection).await {
            DriveEnd::Reached(p) => {
                at = p;
                tour.poses[i].status = PoseStatus::Reached;
                emit(
                    ctx,
                    MissionEvent::InspectionPose {
                        room,
                        index: i,
                        status: PoseStatus::Reached,
                    },
                );
            }
            DriveEnd::Preempted => {
                finish(ctx, ledger, tour.poses, None)?;
                return Ok(Outcome::PREEMPTED);
            }
            end if end.is_fatal() => {
                finish(ctx, ledger, tour.poses, None)?;
                return Ok(abort(ctx, format!("navigation lost: {end}")));
            }
            DriveEnd::Failed(_) => {
                if let Some(p) = robot_pose(mission).await {
                    at = p;
                }
                tour.failures[i] += 1;
                if tour.failures[i] > params.retries {
                    if let Some(g) = tour.group[i] {
                        excluded.push(tour.groups[g].candidate);
                    }
                    tour.skip_spot(ctx, room, i, PoseStatus::SkippedUnreachable);
                }
            }
        }
    }
    if let Some(views) = &views {
        send_unseen(ctx, mission, room, views.area(), &mut unseen_sent, 1);
    }
    let coverage = views.as_ref().and_then(|v| coverage_of(v.area(), mission));
    let planned = tour.poses.len();
    let reached = tour
        .poses
        .iter()
        .filter(|p| p.status == PoseStatus::Reached)
        .count();
    let fraction = coverage.as_ref().map(RoomCoverage::fraction);
    finish(ctx, ledger, tour.poses, Some(coverage))?;
    emit(
        ctx,
        MissionEvent::RoomInspected {
            room,
            poses_planned: planned,
            poses_reached: reached,
            coverage: fraction,
        },
    );
    Ok(Outcome::SUCCEEDED)
}

/// Sends [`MissionEvent::RoomUnseen`] for `area` when the live coverage grid shows at least
/// `min_change` cells more (or fewer) of its floor unseen than `sent` says was last sent
/// (with the grid's [`SeenGrid::marked`](crate::coverage::SeenGrid::marked) then: while fewer
/// cells than `min_change` were marked since, the room's count cannot have moved that much,
/// and is not counted again).
fn send_unseen(
    ctx: &Context<'_>,
    mission: &MissionContext,
    room: u32,
    area: &RoomArea,
    sent: &mut Option<(usize, usize)>,
    min_change: usize,
) {
    let event = mission.with_seen(|g| {
        let g = g?;
        let min_change = min_change.max(1);
        if sent.is_some_and(|(_, marked)| g.marked() - marked < min_change) {
            return None;
        }
        let seen = |i: usize| g.is_seen(i);
        let unseen = area.len() - area.count_seen(seen);
        if sent.is_some_and(|(s, _)| s.abs_diff(unseen) < min_change) {
            return None;
        }
        *sent = Some((unseen, g.marked()));
        let (scale, runs) = area.unseen_blocks(seen, MAX_UNSEEN_RUNS);
        Some(MissionEvent::RoomUnseen {
            room,
            scale,
            floor_cells: area.len(),
            unseen_cells: unseen,
            runs,
        })
    });
    if let Some(event) = event {
        emit(ctx, event);
    }
}

/// What the live coverage grid shows of `area`'s floor (`None` when the camera saw nothing in
/// the whole mission yet: detection never ran).
fn coverage_of(area: &RoomArea, mission: &MissionContext) -> Option<RoomCoverage> {
    mission.with_seen(|g| {
        let g = g?;
        let seen = |i: usize| g.is_seen(i);
        Some(RoomCoverage {
            seen: u32::try_from(area.count_seen(seen)).unwrap_or(u32::MAX),
            total: u32::try_from(area.len()).unwrap_or(u32::MAX),
            unseen: area.unseen_runs(seen),
        })
    })
}

/// The live coverage of room `room` for a robot at `at` (the grid planner's end of room).
pub(super) async fn measure(
    mission: &MissionContext,
    ctx: &Context<'_>,
    room: u32,
    at: Pose2D,
) -> Result<Option<RoomCoverage>, StateError> {
    if mission.with_seen(|g| g.is_none()) {
        return Ok(None);
    }
    let live = mission.inflated().await.map_err(failed)?;
    let grid = mission.map().await.map_err(failed)?;
    let plan: &RoomPlan = ctx.get_ref(&keys::ROOM_PLAN)?;
    let margin = window_margin_m(&mission.settings().camera);
    let area = RoomArea::new(
        &grid,
        &live.static_snapshot(),
        plan.labels.as_slice(),
        room,
        (at.x, at.y),
        margin,
    )
    .map_err(failed)?;
    Ok(area.and_then(|a| coverage_of(&a, mission)))
}
