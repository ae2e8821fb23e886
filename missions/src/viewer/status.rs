//! The mission's status as the viewer shows it, folded from the run's events.
//!
//! The fold reads events in their JSON form (a line of a `--trace` file, or a live event
//! serialised), so a live run and a replayed trace go through the same code. It understands the
//! executor's events (enter, exit, outcome, userdata writes, preempt, pause, errors) and the
//! mission's domain events (robot pose, goals, rooms, inspection poses, dirt); unknown events
//! and fields are ignored, so traces of newer versions still replay.

use std::collections::BTreeMap;
use std::sync::Arc;

use roomtour_behaviors::mission::MissionEvent;
use roomtour_robot::Pose2D;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::labels::LabelRows;

/// Longest userdata value preview kept, in bytes.
const PREVIEW_BYTES: usize = 240;
/// Most robot path points kept (further points are counted, not stored).
pub const MAX_PATH_POINTS: usize = 200_000;
/// The robot must move this far (metres) before a new path point is stored.
const PATH_STEP_M: f64 = 0.05;

/// A planar pose in the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseView {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians.
    #[serde(default)]
    pub yaw: f64,
}

/// Where the whole run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RunPhase {
    /// No event seen yet.
    #[default]
    Waiting,
    /// Running.
    Running,
    /// Paused by a controller.
    Paused,
    /// Ended with an outcome.
    Finished,
    /// Ended with an error.
    Failed,
}

/// The last value written to a userdata key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyValue {
    /// The Rust type of the value.
    pub type_name: String,
    /// The value as compact JSON, cut to a few hundred bytes.
    pub preview: String,
    /// The state that wrote it.
    pub by: String,
    /// When (seconds since the run started).
    pub t: f64,
}

/// One inspection pose of a room and what happened to it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseMark {
    /// The pose.
    pub pose: PoseView,
    /// `todo`, `reached`, `skipped_blocked` or `skipped_unreachable`.
    pub status: String,
}

/// One room as the viewer shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoomView {
    /// Room id (its label in the segmentation).
    pub id: u32,
    /// A free point inside the room (map frame).
    pub centre: (f64, f64),
    /// Floor area, m².
    pub area_m2: f64,
    /// Position in the visiting order (0 first), if planned.
    pub order: Option<usize>,
    /// `pending`, `visiting`, `inspected` or `unreachable`.
    pub status: String,
    /// Whether the planner found no path to it.
    pub planned_unreachable: bool,
    /// Its inspection poses.
    pub poses: Vec<PoseMark>,
}

/// One dirt spot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DirtView {
    /// Spot id (0 until the dirt ledger numbers a spot found during detection).
    pub id: u32,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// `found` (not handled yet), `targeted`, `cleaned`, `failed` or `unreached`.
    pub status: String,
}

/// A marker seen by detection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarkerView {
    /// Its label.
    pub label: String,
    /// Its pose.
    pub pose: PoseView,
}

/// A navigation goal in flight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalView {
    /// Where to.
    pub pose: PoseView,
    /// Why (`room_entry`, `inspection`, `tool_wagon`, `dirt_approach`, `verify`).
    pub purpose: String,
}

/// The figures of the progress bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Progress {
    /// Rooms inspected or given up as unreachable.
    pub rooms_done: usize,
    /// Rooms in the plan.
    pub rooms_total: usize,
    /// Rooms given up.
    pub rooms_unreachable: usize,
    /// Dirt spots known.
    pub dirt_found: usize,
    /// Dirt spots cleaned.
    pub dirt_cleaned: usize,
    /// Dirt spots whose cleaning failed or that could not be reached.
    pub dirt_failed: usize,
}

/// One line of the event log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogEntry {
    /// The event's sequence number.
    pub seq: u64,
    /// Seconds since the run started.
    pub t: f64,
    /// The robot's (simulated) time, when known.
    pub sim_time: Option<f64>,
    /// `debug`, `info`, `warn` or `error`.
    pub level: &'static str,
    /// The event name (`enter`, `outcome`, `dirt_found`, ...).
    pub kind: String,
    /// The state it concerns.
    pub path: String,
    /// What happened, in words.
    pub text: String,
}

/// Everything the page shows except the robot path and the log (sent incrementally) and the
/// map grids (sent once, see [`MissionStatus::map_version`]).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct MissionStatus {
    /// Where the run stands.
    pub phase: RunPhase,
    /// The final outcome, once finished.
    pub outcome: Option<String>,
    /// The last error message, if any.
    pub error: Option<String>,
    /// Sequence number of the last event folded in.
    pub seq: u64,
    /// Events folded in.
    pub events: u64,
    /// Seconds since the run started, from the last event.
    pub t: f64,
    /// Simulated time in seconds, when the robot's clock is known.
    pub sim_time: Option<f64>,
    /// Active states in the order they were entered (outer before inner).
    pub active: Vec<String>,
    /// The innermost, most recently entered active state.
    pub active_leaf: Option<String>,
    /// The last outcome of each state, by path.
    pub last_outcomes: BTreeMap<String, String>,
    /// States whose preemption was requested and has not finished.
    pub preempting: Vec<String>,
    /// The last value of each userdata key written.
    pub userdata: BTreeMap<String, KeyValue>,
    /// Rooms in plan order.
    pub rooms: Vec<RoomView>,
    /// The room being visited.
    pub current_room: Option<u32>,
    /// The robot's last known pose.
    pub robot: Option<PoseView>,
    /// The navigation goal in flight.
    pub goal: Option<GoalView>,
    /// Dirt spots.
    pub dirt: Vec<DirtView>,
    /// Markers.
    pub markers: Vec<MarkerView>,
    /// The mounted tool.
    pub tool: Option<String>,
    /// Whether detection is on.
    pub detecting: bool,
    /// Progress figures.
    pub progress: Progress,
    /// The latest unseen floor of a room being (or last) inspected, as the live coverage grid
    /// showed it (bounded: see `MAX_UNSEEN_RUNS` of the behaviours).
    pub unseen: Option<UnseenView>,
    /// Bumped whenever the room label grid changes (the page then reloads `/api/map`).
    pub map_version: u64,
    /// Robot path points so far (the page fetches the ones it lacks).
    pub path_len: usize,
    /// Path points not stored because the path was too long.
    pub path_truncated: u64,
}

/// A room's floor the camera has not seen yet: runs of `scale` × `scale` blocks of map cells
/// along rows (image order), `[block row, first block column, length]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnseenView {
    /// The room.
    pub room: u32,
    /// Side of a block, map cells.
    pub scale: u32,
    /// Floor cells of the room.
    pub floor_cells: usize,
    /// Of them, not seen yet.
    pub unseen_cells: usize,
    /// The unseen blocks.
    pub runs: Vec<[u32; 3]>,
}

/// The fold: the status plus the parts kept outside it (path, labels, log).
#[derive(Debug, Clone, Default)]
pub struct StatusFold {
    /// The status.
    pub status: MissionStatus,
    /// The robot path, in the map frame.
    pub path: Vec<(f64, f64)>,
    /// The room label grid of the latest room plan (shared: a replay's snapshots all hold it).
    pub labels: Option<Arc<LabelRows>>,
    /// Entry order of the active states.
    entered: u64,
    active_order: BTreeMap<String, u64>,
}

/// The JSON form of an event, read leniently; the other fields are read from the event's
/// object in place (a flattened copy of them would copy every big userdata value once more).
#[derive(Debug, Deserialize)]
struct RawEvent {
    #[serde(default)]
    seq: u64,
    #[serde(default)]
    t: f64,
    #[serde(default)]
    path: String,
    event: String,
}

/// What a missing field reads as.
static NULL: Value = Value::Null;

impl StatusFold {
    /// An empty fold.
    pub fn new() -> Self {
        Self::default()
    }

    /// Folds one event (its JSON form) in. Returns the log line it makes, if any. Values that
    /// are not events (no `event` field) are ignored.
    pub fn apply(&mut self, event: &Value) -> Option<LogEntry> {
        let raw = RawEvent::deserialize(event).ok()?;
        let rest = event.as_object()?;
        let s = &mut self.status;
        s.seq = raw.seq;
        s.events += 1;
        s.t = raw.t;
        if let Some(sim) = rest.get("sim_time").and_then(Value::as_f64) {
            s.sim_time = Some(sim);
        }
        let str_field = |name: &str| -> String {
            match rest.get(name) {
                Some(Value::String(v)) => v.clone(),
                Some(Value::Null) | None => String::new(),
                Some(other) => other.to_string(),
            }
        };
        let bool_field = |name: &str| rest.get(name).and_then(Value::as_bool).unwrap_or(false);
        let sim_time = s.sim_time;
        let log = |level: &'static str, text: String| {
            Some(LogEntry {
                seq: raw.seq,
                t: raw.t,
                sim_time,
                level,
                kind: raw.event.clone(),
                path: raw.path.clone(),
                text,
            })
        };
        match raw.event.as_str() {
            "started" => {
                s.phase = RunPhase::Running;
                log("info", "mission started".into())
            }
            "enter" => {
                if s.phase == RunPhase::Waiting {
                    s.phase = RunPhase::Running;
                }
                self.entered += 1;
                self.active_order.insert(raw.path.clone(), self.entered);
                self.refresh_active();
                log("info", "enter".into())
            }
            "exit" => {
                let prefix = format!("{}/", raw.path);
                self.active_order
                    .retain(|p, _| p != &raw.path && !p.starts_with(&prefix));
                self.refresh_active();
                if bool_field("dropped") {
                    log(
                        "warn",
                        "exit (future dropped at the preempt deadline)".into(),
                    )
                } else {
                    None
                }
            }
            "outcome" => {
                let outcome = str_field("outcome");
                s.last_outcomes.insert(raw.path.clone(), outcome.clone());
                log("info", format!("→ {outcome}"))
            }
            "write" => {
                let key = str_field("key");
                let value = rest.get("value").unwrap_or(&NULL);
                s.userdata.insert(
                    key.clone(),
                    KeyValue {
                        type_name: str_field("type_name"),
                        preview: preview(value),
                        by: raw.path.clone(),
                        t: raw.t,
                    },
                );
                self.read_domain_value(value);
                log("debug", format!("write {key}"))
            }
            "preempt_requested" => {
                s.preempting.push(raw.path.clone());
                log("warn", "preempt requested".into())
            }
            "preempt_done" => {
                s.preempting.retain(|p| p != &raw.path);
                if bool_field("dropped") {
                    log("warn", "preempted (dropped at the deadline)".into())
                } else {
                    log("warn", "preempted".into())
                }
            }
            "paused" => {
                s.phase = RunPhase::Paused;
                log("warn", "paused".into())
            }
            "resumed" => {
                s.phase = RunPhase::Running;
                log("info", "resumed".into())
            }
            "goal_status" => log("debug", format!("goal {}", str_field("status"))),
            "error" => {
                let message = str_field("message");
                s.error = Some(message.clone());
                log("error", message)
            }
            "finished" => {
                let outcome = str_field("outcome");
                self.active_order.clear();
                self.refresh_active();
                let s = &mut self.status;
                s.preempting.clear();
                s.goal = None;
                if outcome.is_empty() {
                    s.phase = RunPhase::Failed;
                    log("error", "mission failed".into())
                } else {
                    s.phase = RunPhase::Finished;
                    s.outcome = Some(outcome.clone());
                    log("info", format!("mission finished: {outcome}"))
                }
            }
            "domain" | "mission" | "custom" => {
                let data = rest
                    .get("data")
                    .or_else(|| rest.get("payload"))
                    .unwrap_or(&NULL);
                let text = self.apply_domain(data)?;
                let kind = data
                    .get("kind")
                    .and_then(Value::as_str)
                    .unwrap_or("domain")
                    .to_string();
                let level = if kind.contains("unreach") || kind.contains("failed") {
                    "warn"
                } else {
                    "info"
                };
                Some(LogEntry {
                    seq: raw.seq,
                    t: raw.t,
                    sim_time: self.status.sim_time,
                    level,
                    kind,
                    path: raw.path,
                    text,
                })
            }
            _ => None,
        }
    }

    /// Recomputes the active leaf and the ordered active list.
    fn refresh_active(&mut self) {
        let mut active: Vec<(&String, &u64)> = self.active_order.iter().collect();
        active.sort_by_key(|(_, n)| **n);
        let leaf = active
            .iter()
            .filter(|(p, _)| {
                let prefix = format!("{p}/");
                !self.active_order.keys().any(|q| q.starts_with(&prefix))
            })
            .max_by_key(|(_, n)| **n)
            .map(|(p, _)| (*p).clone());
        self.status.active = active.into_iter().map(|(p, _)| p.clone()).collect();
        self.status.active_leaf = leaf;
    }

    /// Adds a robot position to the path.
    fn push_path(&mut self, x: f64, y: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        if let Some(&(lx, ly)) = self.path.last()
            && (lx - x).hypot(ly - y) < PATH_STEP_M
        {
            return;
        }
        if self.path.len() >= MAX_PATH_POINTS {
            self.status.path_truncated += 1;
            return;
        }
        self.path.push((x, y));
        self.status.path_len = self.path.len();
    }

    fn room_mut(&mut self, id: u32) -> &mut RoomView {
        let rooms = &mut self.status.rooms;
        let index = match rooms.iter().position(|r| r.id == id) {
            Some(i) => i,
            None => {
                rooms.push(RoomView {
                    id,
                    centre: (f64::NAN, f64::NAN),
                    area_m2: 0.0,
                    order: None,
                    status: "pending".into(),
                    planned_unreachable: false,
                    poses: Vec::new(),
                });
                rooms.len() - 1
            }
        };
        &mut rooms[index]
    }

    fn dirt_mut(&mut self, id: u32) -> Option<&mut DirtView> {
        self.status.dirt.iter_mut().find(|d| d.id == id)
    }

    /// Recomputes the progress figures.
    fn refresh_progress(&mut self) {
        let s = &mut self.status;
        let p = &mut s.progress;
        p.rooms_total = s.rooms.len();
        p.rooms_done = s
            .rooms
            .iter()
            .filter(|r| r.status == "inspected" || r.status == "unreachable")
            .count();
        p.rooms_unreachable = s.rooms.iter().filter(|r| r.status == "unreachable").count();
        p.dirt_found = s.dirt.len();
        p.dirt_cleaned = s.dirt.iter().filter(|d| d.status == "cleaned").count();
        p.dirt_failed = s
            .dirt
            .iter()
            .filter(|d| d.status == "failed" || d.status == "unreached")
            .count();
    }

    /// Reads a userdata value that is one of the mission's domain records (room plan, room
    /// ledger, dirt ledger), recognised by its shape.
    fn read_domain_value(&mut self, value: &Value) {
        if let Ok(plan) = PlanJson::deserialize(value) {
            self.read_plan(plan);
        } else if let Ok(ledger) = RoomLedgerJson::deserialize(value) {
            for record in ledger.rooms {
                let room = self.room_mut(record.id);
                room.status = record.status;
                room.poses = record
                    .poses
                    .into_iter()
                    .map(|p| PoseMark {
                        pose: p.pose,
                        status: p.status,
                    })
                    .collect();
            }
        } else if let Ok(ledger) = DirtLedgerJson::deserialize(value) {
            self.status.dirt = ledger
                .spots
                .into_iter()
                .map(|d| DirtView {
                    id: d.id,
                    x: d.x,
                    y: d.y,
                    status: if d.status == "unprocessed" {
                        "found".into()
                    } else {
                        d.status
                    },
                })
                .collect();
        } else {
            return;
        }
        self.refresh_progress();
    }

    fn read_plan(&mut self, plan: PlanJson) {
        let old = std::mem::take(&mut self.status.rooms);
        self.status.rooms = plan
            .rooms
            .iter()
            .enumerate()
            .map(|(order, r)| {
                let kept = old.iter().find(|o| o.id == r.id);
                RoomView {
                    id: r.id,
                    centre: r.centre,
                    area_m2: r.area_m2,
                    order: Some(order),
                    status: kept.map_or_else(|| "pending".into(), |k| k.status.clone()),
                    planned_unreachable: plan.unreachable.contains(&r.id),
                    poses: kept.map(|k| k.poses.clone()).unwrap_or_default(),
                }
            })
            .collect();
        if let Some(labels) = plan.labels
            && self.labels.as_deref() != Some(&labels)
        {
            self.labels = Some(Arc::new(labels));
            self.status.map_version += 1;
        }
    }

    /// Folds one domain event (`{"kind": ..., ...}`); returns its log text.
    fn apply_domain(&mut self, data: &Value) -> Option<String> {
        let event = MissionEvent::deserialize(data).ok()?;
        let text = match event {
            MissionEvent::RobotPose { pose } => {
                self.status.robot = Some(pose.into());
                self.push_path(pose.x, pose.y);
                return None;
            }
            MissionEvent::Goal { pose, purpose } => {
                let purpose = serde_name(&purpose);
                let text = format!("goal ({:.2}, {:.2}) for {purpose}", pose.x, pose.y);
                self.status.goal = Some(GoalView {
                    pose: pose.into(),
                    purpose,
                });
                text
            }
            MissionEvent::GoalEnded {
                pose,
                reached,
                reason,
            } => {
                self.status.goal = None;
                if reached {
                    format!("reached ({:.2}, {:.2})", pose.x, pose.y)
                } else {
                    format!(
                        "did not reach ({:.2}, {:.2}): {}",
                        pose.x,
                        pose.y,
                        reason.unwrap_or_default()
                    )
                }
            }
            MissionEvent::RoomsPlanned {
                order,
                unreachable,
                tour_length_m,
            } => {
                for (i, id) in order.iter().enumerate() {
                    let room = self.room_mut(*id);
                    room.order = Some(i);
                    room.planned_unreachable = unreachable.contains(id);
                }
                self.status
                    .rooms
                    .sort_by_key(|r| r.order.unwrap_or(usize::MAX));
                format!(
                    "{} rooms planned, tour {tour_length_m:.1} m, {} unreachable",
                    order.len(),
                    unreachable.len()
                )
            }
            MissionEvent::RoomEntered { room, pose } => {
                self.status.current_room = Some(room);
                let r = self.room_mut(room);
                if r.status == "pending" {
                    r.status = "visiting".into();
                }
                format!("entered room {room} at ({:.2}, {:.2})", pose.x, pose.y)
            }
            MissionEvent::RoomUnreachable { room, attempts } => {
                self.room_mut(room).status = "unreachable".into();
                if self.status.current_room == Some(room) {
                    self.status.current_room = None;
                }
                format!("room {room} unreachable after {attempts} attempts")
            }
            MissionEvent::InspectionPlanned { room, poses } => {
                let n = poses.len();
                self.room_mut(room).poses = poses
                    .into_iter()
                    .map(|pose| PoseMark {
                        pose: pose.into(),
                        status: "todo".into(),
                    })
                    .collect();
                format!("room {room}: {n} inspection poses")
            }
            MissionEvent::InspectionPose {
                room,
                index,
                status,
            } => {
                let status = serde_name(&status);
                let text = format!("room {room} pose {index}: {}", status.replace('_', " "));
                if let Some(p) = self.room_mut(room).poses.get_mut(index) {
                    p.status = status;
                }
                text
            }
            MissionEvent::RoomInspected {
                room,
                poses_planned,
                poses_reached,
                ..
            } => {
                self.room_mut(room).status = "inspected".into();
                if self.status.current_room == Some(room) {
                    self.status.current_room = None;
                }
                format!("room {room} inspected: {poses_reached}/{poses_planned} poses reached")
            }
            MissionEvent::RoomUnseen {
                room,
                scale,
                floor_cells,
                unseen_cells,
                runs,
            } => {
                self.status.unseen = Some(UnseenView {
                    room,
                    scale,
                    floor_cells,
                    unseen_cells,
                    runs,
                });
                return None;
            }
            MissionEvent::DetectionStarted => {
                self.status.detecting = true;
                "detection on".into()
            }
            MissionEvent::DetectionStopped {
                detections,
                new_dirt,
                ..
            } => {
                self.status.detecting = false;
                format!("detection off: {detections} detections, {new_dirt} new dirt spots")
            }
            MissionEvent::DirtFound { x, y, .. } => {
                // Ids of spots found during a detection session are the session's own; the
                // ledger written when detection stops numbers them for good. Until then they
                // are shown with id 0, which no later dirt event names.
                self.status.dirt.push(DirtView {
                    id: 0,
                    x,
                    y,
                    status: "found".into(),
                });
                format!("dirt at ({x:.2}, {y:.2})")
            }
            MissionEvent::MarkerFound { label, pose } => {
                let text = format!("marker {label} at ({:.2}, {:.2})", pose.x, pose.y);
                self.status.markers.push(MarkerView {
                    label,
                    pose: pose.into(),
                });
                text
            }
            MissionEvent::ToolChanged { tool } => {
                let text = format!("tool {tool} mounted");
                self.status.tool = Some(tool);
                text
            }
            MissionEvent::DirtTargeted { id } => {
                if let Some(d) = self.dirt_mut(id) {
                    d.status = "targeted".into();
                }
                format!("next dirt spot {id}")
            }
            MissionEvent::DirtCleaned { id, verified } => {
                if let Some(d) = self.dirt_mut(id) {
                    d.status = "cleaned".into();
                }
                format!(
                    "dirt {id} cleaned{}",
                    if verified { " (verified)" } else { "" }
                )
            }
            MissionEvent::DirtFailed { id, reason } => {
                if let Some(d) = self.dirt_mut(id) {
                    d.status = "failed".into();
                }
                format!("cleaning dirt {id} failed: {reason}")
            }
            MissionEvent::DirtUnreached { id } => {
                if let Some(d) = self.dirt_mut(id) {
                    d.status = "unreached".into();
                }
                format!("dirt {id} unreachable")
            }
            MissionEvent::Returned { pose, attempts } => {
                self.status.goal = None;
                format!(
                    "back at the start ({:.2}, {:.2}) after {attempts} goals",
                    pose.x, pose.y
                )
            }
            MissionEvent::ReturnFailed {
                attempts, reason, ..
            } => {
                self.status.goal = None;
                format!("could not return to the start after {attempts} goals: {reason}")
            }
        };
        self.refresh_progress();
        Some(text)
    }
}

/// Compact JSON of `value`, cut at [`PREVIEW_BYTES`] on a character boundary. Serialising
/// stops soon after the cut: a ledger of thousands of entries is not written out to show its
/// first few hundred bytes.
fn preview(value: &Value) -> String {
    /// Takes bytes until it holds a little more than a preview, then refuses the rest.
    struct Head(Vec<u8>);
    impl std::io::Write for Head {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.0.len() > PREVIEW_BYTES + 4 {
                return Err(std::io::ErrorKind::WriteZero.into());
            }
            self.0.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut head = Head(Vec::with_capacity(PREVIEW_BYTES + 64));
    // Stopping early is the point; what was written so far is the preview.
    let _ = serde_json::to_writer(&mut head, value);
    let mut text = String::from_utf8_lossy(&head.0).into_owned();
    if text.len() > PREVIEW_BYTES {
        let mut cut = PREVIEW_BYTES;
        while !text.is_char_boundary(cut) {
            cut -= 1;
        }
        text.truncate(cut);
        text.push('…');
    }
    text
}

/// The room plan's JSON shape (the parts the viewer uses).
#[derive(Deserialize)]
struct PlanJson {
    rooms: Vec<PlanRoomJson>,
    #[serde(default)]
    unreachable: Vec<u32>,
    labels: Option<LabelRows>,
}

#[derive(Deserialize)]
struct PlanRoomJson {
    id: u32,
    centre: (f64, f64),
    #[serde(default)]
    area_m2: f64,
}

/// The room ledger's JSON shape.
#[derive(Deserialize)]
struct RoomLedgerJson {
    rooms: Vec<RoomRecordJson>,
}

#[derive(Deserialize)]
struct RoomRecordJson {
    id: u32,
    status: String,
    #[serde(default)]
    poses: Vec<PoseRecordJson>,
}

#[derive(Deserialize)]
struct PoseRecordJson {
    pose: PoseView,
    status: String,
}

/// The dirt ledger's JSON shape.
#[derive(Deserialize)]
struct DirtLedgerJson {
    spots: Vec<DirtSpotJson>,
}

#[derive(Deserialize)]
struct DirtSpotJson {
    id: u32,
    x: f64,
    y: f64,
    status: String,
}

/// The serde name of a unit enum value (a goal's purpose, a pose's status), as the trace
/// spells it.
fn serde_name<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(Value::String(name)) => name,
        _ => String::new(),
    }
}

impl From<Pose2D> for PoseView {
    fn from(p: Pose2D) -> Self {
        PoseView {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use serde_json::json;

    fn ev(seq: u64, path: &str, event: &str, extra: Value) -> Value {
        let mut v =
            json!({"seq": seq, "t": seq as f64 * 0.1, "wall_ms": 0, "path": path, "event": event});
        if let (Some(map), Value::Object(extra)) = (v.as_object_mut(), extra) {
            map.extend(extra);
        }
        v
    }

    #[test]
    fn the_latest_unseen_floor_is_in_the_status() {
        let mut f = StatusFold::new();
        let unseen = |seq, cells: u64, runs: Value| {
            let data = json!({"kind": "room_unseen", "room": 3, "scale": 2, "floor_cells": 40,
                "unseen_cells": cells, "runs": runs});
            ev(
                seq,
                "M/GO",
                "domain",
                json!({"name": "room_unseen", "data": data}),
            )
        };
        assert_eq!(
            f.apply(&unseen(0, 12, json!([[1, 2, 3]]))),
            None,
            "no log line"
        );
        f.apply(&unseen(1, 4, json!([[1, 3, 1]])));
        let u = f.status.unseen.clone().unwrap();
        assert_eq!(
            (u.room, u.scale, u.floor_cells, u.unseen_cells),
            (3, 2, 40, 4)
        );
        assert_eq!(u.runs, vec![[1, 3, 1]]);
    }

    #[test]
    fn active_leaf_follows_enter_and_exit() {
        let mut f = StatusFold::new();
        f.apply(&ev(0, "M", "started", json!({})));
        f.apply(&ev(1, "M", "enter", json!({})));
        f.apply(&ev(2, "M/A", "enter", json!({})));
        assert_eq!(f.status.active_leaf.as_deref(), Some("M/A"));
        f.apply(&ev(3, "M/A", "outcome", json!({"outcome": "done"})));
        f.apply(&ev(4, "M/A", "exit", json!({"dropped": false})));
        assert_eq!(f.status.active_leaf.as_deref(), Some("M"));
        f.apply(&ev(5, "M/B", "enter", json!({})));
        f.apply(&ev(6, "M/B/C", "enter", json!({})));
        assert_eq!(f.status.active, vec!["M", "M/B", "M/B/C"]);
        assert_eq!(f.status.active_leaf.as_deref(), Some("M/B/C"));
        assert_eq!(f.status.last_outcomes["M/A"], "done");
        // Exiting a container clears what is below it even without their own exits.
        f.apply(&ev(7, "M/B", "exit", json!({"dropped": true})));
        assert_eq!(f.status.active, vec!["M"]);
        f.apply(&ev(8, "M", "finished", json!({"outcome": "succeeded"})));
        assert_eq!(f.status.phase, RunPhase::Finished);
        assert!(f.status.active.is_empty());
        assert_eq!(f.status.seq, 8);
    }

    #[test]
    fn rooms_and_dirt_from_domain_events_and_ledgers() {
        let mut f = StatusFold::new();
        let plan = json!({
            "rooms": [
                {"id": 2, "centre": [1.0, 1.0], "area_m2": 4.0, "bbox": {}, "neighbours": []},
                {"id": 1, "centre": [3.0, 1.0], "area_m2": 5.0, "bbox": {}, "neighbours": []}
            ],
            "unreachable": [1],
            "labels": {"width": 2, "height": 1, "transform": null, "rows": [[[2, 1], [1, 1]]]}
        });
        f.apply(&ev(
            0,
            "M/ANALYZE",
            "write",
            json!({"key": "plan", "type_name": "RoomPlan", "value": plan}),
        ));
        assert_eq!(f.status.rooms.len(), 2);
        assert_eq!(f.status.progress.rooms_total, 2);
        assert_eq!(f.status.map_version, 1);
        assert!(f.status.rooms[1].planned_unreachable);
        assert!(f.status.userdata["plan"].preview.starts_with('{'));

        let dom = |seq, data: Value| ev(seq, "M/GO", "domain", json!({"name": "x", "data": data}));
        f.apply(&dom(
            1,
            json!({"kind": "room_entered", "room": 2, "pose": {"x": 1.0, "y": 1.0, "yaw": 0.0}}),
        ));
        assert_eq!(f.status.current_room, Some(2));
        f.apply(&dom(2, json!({"kind": "inspection_planned", "room": 2, "poses": [{"x": 1.0, "y": 1.0, "yaw": 0.0}]})));
        f.apply(&dom(
            3,
            json!({"kind": "inspection_pose", "room": 2, "index": 0, "status": "reached"}),
        ));
        assert_eq!(f.status.rooms[0].poses[0].status, "reached");
        f.apply(&dom(
            4,
            json!({"kind": "room_inspected", "room": 2, "poses_planned": 1, "poses_reached": 1}),
        ));
        f.apply(&dom(
            5,
            json!({"kind": "room_unreachable", "room": 1, "attempts": 6}),
        ));
        assert_eq!(f.status.progress.rooms_done, 2);
        assert_eq!(f.status.progress.rooms_unreachable, 1);

        f.apply(&dom(
            6,
            json!({"kind": "robot_pose", "pose": {"x": 0.0, "y": 0.0, "yaw": 0.0}}),
        ));
        f.apply(&dom(
            7,
            json!({"kind": "robot_pose", "pose": {"x": 0.01, "y": 0.0, "yaw": 0.0}}),
        ));
        f.apply(&dom(
            8,
            json!({"kind": "robot_pose", "pose": {"x": 1.0, "y": 0.0, "yaw": 0.0}}),
        ));
        assert_eq!(
            f.path.len(),
            2,
            "points closer than the step are thinned out"
        );

        f.apply(&dom(
            9,
            json!({"kind": "dirt_found", "id": 1, "x": 1.0, "y": 2.0}),
        ));
        assert_eq!(f.status.dirt[0].id, 0, "not numbered before the ledger");
        let ledger = json!({"spots": [
            {"id": 1, "x": 1.0, "y": 2.0, "detections": 3, "room": 2, "status": "unprocessed", "attempts": 0, "verified": false},
            {"id": 2, "x": 2.0, "y": 2.0, "detections": 1, "room": 2, "status": "unprocessed", "attempts": 0, "verified": false}
        ]});
        f.apply(&ev(
            9,
            "M/OFF",
            "write",
            json!({"key": "dirt", "type_name": "DirtLedger", "value": ledger}),
        ));
        assert_eq!(f.status.progress.dirt_found, 2);
        f.apply(&dom(
            10,
            json!({"kind": "dirt_cleaned", "id": 1, "verified": true}),
        ));
        f.apply(&dom(
            11,
            json!({"kind": "dirt_failed", "id": 2, "reason": "still dirty"}),
        ));
        assert_eq!(f.status.progress.dirt_cleaned, 1);
        assert_eq!(f.status.progress.dirt_failed, 1);
    }

    #[test]
    fn junk_is_ignored_and_previews_are_bounded() {
        let mut f = StatusFold::new();
        assert!(f.apply(&json!({"no": "event"})).is_none());
        assert!(f.apply(&json!([1, 2, 3])).is_none());
        assert!(f.apply(&ev(0, "M", "something_new", json!({}))).is_none());
        let big = "é".repeat(1000);
        f.apply(&ev(
            1,
            "M",
            "write",
            json!({"key": "k", "type_name": "String", "value": big}),
        ));
        assert!(f.status.userdata["k"].preview.len() <= PREVIEW_BYTES + '…'.len_utf8());
        f.apply(&ev(
            2,
            "M",
            "domain",
            json!({"data": {"kind": "room_entered"}}),
        ));
        assert_eq!(f.status.events, 3);
    }

    #[test]
    fn the_return_is_folded_from_the_behaviours_own_events() {
        let mut f = StatusFold::new();
        for (i, event) in [
            MissionEvent::Returned {
                pose: Pose2D::new(1.0, 2.0, 0.0),
                attempts: 1,
            },
            MissionEvent::ReturnFailed {
                pose: Pose2D::new(1.0, 2.0, 0.0),
                attempts: 3,
                reason: "door closed".into(),
            },
        ]
        .into_iter()
        .enumerate()
        {
            let data = serde_json::to_value(&event).unwrap();
            let name = event.name();
            let entry = f
                .apply(&ev(
                    i as u64,
                    "M/RETURN",
                    "domain",
                    json!({"name": name, "data": data}),
                ))
                .unwrap();
            assert_eq!(entry.kind, name);
            assert!(entry.text.contains("start"), "{}", entry.text);
        }
    }
}
