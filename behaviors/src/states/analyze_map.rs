//! `AnalyzeMap`: segment the robot's map into rooms and plan the order to visit them.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::{Context, KeySpec, Outcome, State, StateError};
use schemars::JsonSchema;
use serde::Deserialize;

use super::context::MissionContext;
use super::detection::read_or_default;
use super::drive::robot_pose;
use roomtour_core::limits;

use super::{ParamError, abort, emit, keys};
use crate::mission::{
    BoxM, LabelsError, MissionEvent, PlannedRoom, RoomLabels, RoomLedger, RoomPlan,
};
use crate::segmentation::{Method, segment};
use crate::tour::{TourOptions, plan_tour_in_rooms};

/// Parameters of `AnalyzeMap`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct AnalyzeMapParams {
    /// Segmentation method (`voronoi`, the default, `distance-tree`, `distance` or `morphological`).
    pub method: String,
    /// Where the tour starts `[x, y]` (map frame, metres); the robot's pose when absent.
    pub start: Option<[f64; 2]>,
    /// Up to this many reachable rooms the sequence is exact (Held-Karp), above it heuristic.
    pub exact_limit: u32,
}

impl Default for AnalyzeMapParams {
    fn default() -> Self {
        Self {
            method: Method::default().name().to_owned(),
            start: None,
            exact_limit: 13,
        }
    }
}

/// Segments the robot's static map into rooms and plans the closed tour from the start through
/// every room centre on the inflated map. Rooms no path reaches stay in the plan, after the
/// others, and are listed as unreachable. An existing `rooms` ledger (a resumed mission) is
/// reconciled with the plan: finished rooms stay finished. With a room selection
/// ([`MissionContext::select_rooms`], a fleet robot's share) only the selected rooms are
/// planned, and the map's rooms checksum must be the selection's.
///
/// Writes `room_plan` and `rooms`.
///
/// Outcomes: `succeeded`, `aborted` (no map from the robot, the start is blocked, the map
/// holds no room, or the selection names rooms the map does not have or another map's
/// checksum).
pub struct AnalyzeMap {
    method: Method,
    params: AnalyzeMapParams,
    mission: Arc<MissionContext>,
}

impl AnalyzeMap {
    /// The behaviour with `params`.
    pub fn new(params: AnalyzeMapParams, mission: Arc<MissionContext>) -> Result<Self, ParamError> {
        let method: Method = params
            .method
            .parse()
            .map_err(|e: String| ParamError::new("method", e))?;
        if let Some([x, y]) = params.start
            && !(limits::COORDINATE_M.contains(x) && limits::COORDINATE_M.contains(y))
        {
            return Err(ParamError::new("start", "must be finite coordinates"));
        }
        if params.exact_limit > 16 {
            return Err(ParamError::new(
                "exact_limit",
                format!(
                    "{} rooms is more than the exact solver's 16",
                    params.exact_limit
                ),
            ));
        }
        Ok(Self {
            method,
            params,
            mission,
        })
    }
}

#[async_trait]
impl State for AnalyzeMap {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        vec![keys::ROOM_PLAN.spec(), keys::ROOMS.spec()]
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let (grid, inflated) = match (self.mission.map().await, self.mission.inflated().await) {
            (Ok(g), Ok(i)) => (g, i),
            (Err(e), _) | (_, Err(e)) => {
                return Ok(abort(ctx, e.to_string()));
            }
        };
        let start = match self.params.start {
            Some([x, y]) => (x, y, 0.0),
            None => match robot_pose(&self.mission).await {
                Some(p) => (p.x, p.y, p.yaw),
                None => {
                    return Ok(abort(
                        ctx,
                        "the robot's pose is unknown and no `start` is given".to_string(),
                    ));
                }
            },
        };
        let method = self.method;
        let exact_limit = self.params.exact_limit as usize;
        // Segmentation and the distance matrix are CPU work: keep them off the async workers.
        let snapshot = inflated.snapshot();
        let selection = self.mission.room_selection();
        let work = move || {
            let mut seg = segment(&grid, method);
            // A fleet robot plans only its share, on the map the dispatcher segmented.
            let ids: Vec<u32> = seg.rooms.iter().map(|r| r.id).collect();
            let picked = selection
                .pick(&grid, method, &ids)
                .map_err(|e| e.to_string())?;
            // The labels narrow to the plan's two bytes a cell before the distance matrix's
            // searches run (the analysis' peak), and move rather than copy.
            let labels = std::mem::take(&mut seg.labels);
            // More rooms than the labels hold: no tour to plan (its matrix is rooms²).
            let labels = RoomLabels::new(seg.width, seg.height, *grid.transform(), labels)
                .map_err(|e: LabelsError| format!("map analysis: {e}"))?;
            let centres: Vec<(f64, f64)> = picked
                .iter()
                .map(|&i| (seg.rooms[i].centre[0], seg.rooms[i].centre[1]))
                .collect();
            let mut options = TourOptions::for_resolution(grid.resolution());
            options.exact_limit = exact_limit;
            // The tour's indices are into `picked`; they become indices into `seg.rooms`.
            let tour = plan_tour_in_rooms(
                &snapshot,
                labels.as_slice(),
                (start.0, start.1),
                &centres,
                options,
            )
            .map(|mut t| {
                for i in t.order.iter_mut().chain(t.unreachable.iter_mut()) {
                    *i = picked[*i];
                }
                t
            });
            Ok::<_, String>((seg, labels, tour))
        };
        let analysed = if self.mission.fleet().is_some() {
            // The robots of a simulated fleet share one thread and one clock: analysing in
            // place, in robot order, keeps their first steps (and so the run) independent of
            // which analysis a worker thread would finish first.
            work()
        } else {
            tokio::select! {
                r = tokio::task::spawn_blocking(work) => r.map_err(|e| StateError::failed(format!("map analysis failed: {e}")))?,
                _ = ctx.preempted() => return Ok(Outcome::PREEMPTED),
            }
        };
        let (seg, labels, tour) = match analysed {
            Ok(a) => a,
            Err(e) => return Ok(abort(ctx, e)),
        };
        if seg.rooms.is_empty() {
            return Ok(abort(ctx, "the map holds no room".to_string()));
        }
        let tour = match tour {
            Ok(t) => t,
            Err(e) => {
                return Ok(abort(ctx, format!("cannot plan the room sequence: {e}")));
            }
        };
        let planned = |i: usize| {
            let r = &seg.rooms[i];
            PlannedRoom {
                id: r.id,
                centre: (r.centre[0], r.centre[1]),
                area_m2: r.area_m2,
                bbox: BoxM {
                    min_x: r.bbox_m.min_x,
                    min_y: r.bbox_m.min_y,
                    max_x: r.bbox_m.max_x,
                    max_y: r.bbox_m.max_y,
                },
                neighbours: r.neighbours.clone(),
            }
        };
        let plan = RoomPlan {
            rooms: tour
                .order
                .iter()
                .chain(&tour.unreachable)
                .map(|&i| planned(i))
                .collect(),
            unreachable: tour.unreachable.iter().map(|&i| seg.rooms[i].id).collect(),
            tour_length_m: tour.length_m,
            start: roomtour_robot::Pose2D::new(start.0, start.1, start.2),
            method: method.name().to_owned(),
            labels,
        };
        let mut ledger: RoomLedger = read_or_default(ctx, &keys::ROOMS)?;
        if ledger.rooms.is_empty() {
            ledger = RoomLedger::from_plan(&plan);
        } else {
            ledger.reconcile(&plan);
        }
        self.mission.detection().set_labels(plan.labels.clone());
        emit(
            ctx,
            MissionEvent::RoomsPlanned {
                order: plan.rooms.iter().map(|r| r.id).collect(),
                unreachable: plan.unreachable.clone(),
                tour_length_m: plan.tour_length_m,
            },
        );
        ctx.set(&keys::ROOM_PLAN, plan)?;
        ctx.set(&keys::ROOMS, ledger)?;
        Ok(Outcome::SUCCEEDED)
    }
}
