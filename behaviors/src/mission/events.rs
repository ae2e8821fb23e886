//! Domain events: what the behaviours tell the log, trace, journal and viewer while they run
//! (robot pose, goals, rooms, inspection poses, dirt, markers, tools).
//!
//! They travel on the executor's one event stream as its domain event, with
//! [`MissionEvent::name`] as the name and the JSON form (`{"kind": "...", ...}`) as the data.

use roomtour_robot::Pose2D;
use serde::{Deserialize, Serialize};

use super::rooms::PoseStatus;

/// Most runs a [`MissionEvent::RoomUnseen`] carries (about 15 bytes of JSON each): larger
/// blocks beyond.
pub const MAX_UNSEEN_RUNS: usize = 2000;

/// Why the robot drives somewhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GoalPurpose {
    /// Entering a room (its centre or a random free location in it).
    RoomEntry,
    /// An inspection pose.
    Inspection,
    /// The tool wagon.
    ToolWagon,
    /// Approaching a dirt spot to clean it.
    DirtApproach,
    /// Looking at a cleaned spot again.
    Verify,
    /// Returning to the start pose at the end of the mission.
    Return,
}

/// One domain event. Fields added after the first release default when absent, so older
/// traces still read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MissionEvent {
    /// The robot's pose (from navigation feedback, thinned out).
    RobotPose {
        /// The pose.
        pose: Pose2D,
    },
    /// A navigation goal was sent.
    Goal {
        /// The goal.
        pose: Pose2D,
        /// Why.
        purpose: GoalPurpose,
    },
    /// A navigation goal ended.
    GoalEnded {
        /// The goal.
        pose: Pose2D,
        /// Whether it was reached.
        reached: bool,
        /// Why not, when it was not.
        reason: Option<String>,
    },
    /// Map analysis finished.
    RoomsPlanned {
        /// Room ids in visiting order.
        order: Vec<u32>,
        /// Rooms the planner found no path to.
        #[serde(default)]
        unreachable: Vec<u32>,
        /// Tour length, metres.
        #[serde(default)]
        tour_length_m: f64,
    },
    /// The robot reached a room.
    RoomEntered {
        /// Room id.
        room: u32,
        /// Where it entered.
        pose: Pose2D,
    },
    /// A room could not be reached and is given up.
    RoomUnreachable {
        /// Room id.
        room: u32,
        /// Navigation attempts made.
        #[serde(default)]
        attempts: u32,
    },
    /// A room's inspection poses were planned.
    InspectionPlanned {
        /// Room id.
        room: u32,
        /// The poses, indexed by the following events.
        poses: Vec<Pose2D>,
    },
    /// An inspection pose is done: reached or skipped.
    InspectionPose {
        /// Room id.
        room: u32,
        /// Index into the planned poses.
        index: usize,
        /// What happened.
        status: PoseStatus,
    },
    /// A room's inspection finished.
    RoomInspected {
        /// Room id.
        room: u32,
        /// Poses planned.
        #[serde(default)]
        poses_planned: usize,
        /// Poses reached.
        #[serde(default)]
        poses_reached: usize,
        /// Fraction of the room's floor the camera saw (live coverage grid), if observed.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        coverage: Option<f64>,
    },
    /// The floor of the room being inspected that the camera has not seen yet (live coverage
    /// grid), sent when it changed. Rows of `scale` × `scale` map cells: a block is unseen when
    /// any of its floor cells is; `scale` grows so that there are at most [`MAX_UNSEEN_RUNS`].
    RoomUnseen {
        /// Room id.
        room: u32,
        /// Side of a block, map cells.
        scale: u32,
        /// Floor cells of the room.
        floor_cells: usize,
        /// Of them, not seen yet.
        unseen_cells: usize,
        /// The unseen blocks as runs along rows: `[block row, first block column, length]`
        /// (block (r, c) covers map rows r·scale … and columns c·scale …, image order).
        runs: Vec<[u32; 3]>,
    },
    /// Detection was switched on.
    DetectionStarted,
    /// Detection was switched off and its findings merged.
    DetectionStopped {
        /// Detections received while on.
        #[serde(default)]
        detections: u64,
        /// Detections lost because the collector fell behind.
        #[serde(default)]
        lost: u64,
        /// New dirt spots.
        #[serde(default)]
        new_dirt: usize,
    },
    /// A dirt spot was seen for the first time (position in the map frame).
    DirtFound {
        /// Spot id within the detection session (the ledger numbers spots when detection stops).
        #[serde(default)]
        id: u32,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
    },
    /// A marker was seen for the first time.
    MarkerFound {
        /// Its label.
        label: String,
        /// Its pose in the map frame.
        pose: Pose2D,
    },
    /// The tool was changed.
    ToolChanged {
        /// The tool now mounted.
        tool: String,
    },
    /// The robot chose a dirt spot to clean next.
    DirtTargeted {
        /// Spot id.
        id: u32,
    },
    /// A spot was cleaned.
    DirtCleaned {
        /// Spot id.
        id: u32,
        /// Whether looking again confirmed it.
        #[serde(default)]
        verified: bool,
    },
    /// Cleaning a spot failed.
    DirtFailed {
        /// Spot id.
        id: u32,
        /// Why.
        #[serde(default)]
        reason: String,
    },
    /// A spot could not be approached.
    DirtUnreached {
        /// Spot id.
        id: u32,
    },
    /// The robot is back at the start (or next to it).
    Returned {
        /// Where it stopped.
        pose: Pose2D,
        /// Goals sent.
        attempts: u32,
    },
    /// The robot could not return to the start.
    ReturnFailed {
        /// The start pose.
        pose: Pose2D,
        /// Goals sent.
        attempts: u32,
        /// The last navigation error.
        reason: String,
    },
}

impl MissionEvent {
    /// The event's name (the `kind` of its JSON form).
    pub fn name(&self) -> &'static str {
        match self {
            MissionEvent::RobotPose { .. } => "robot_pose",
            MissionEvent::Goal { .. } => "goal",
            MissionEvent::GoalEnded { .. } => "goal_ended",
            MissionEvent::RoomsPlanned { .. } => "rooms_planned",
            MissionEvent::RoomEntered { .. } => "room_entered",
            MissionEvent::RoomUnreachable { .. } => "room_unreachable",
            MissionEvent::InspectionPlanned { .. } => "inspection_planned",
            MissionEvent::InspectionPose { .. } => "inspection_pose",
            MissionEvent::RoomInspected { .. } => "room_inspected",
            MissionEvent::RoomUnseen { .. } => "room_unseen",
            MissionEvent::DetectionStarted => "detection_started",
            MissionEvent::DetectionStopped { .. } => "detection_stopped",
            MissionEvent::DirtFound { .. } => "dirt_found",
            MissionEvent::MarkerFound { .. } => "marker_found",
            MissionEvent::ToolChanged { .. } => "tool_changed",
            MissionEvent::DirtTargeted { .. } => "dirt_targeted",
            MissionEvent::DirtCleaned { .. } => "dirt_cleaned",
            MissionEvent::DirtFailed { .. } => "dirt_failed",
            MissionEvent::DirtUnreached { .. } => "dirt_unreached",
            MissionEvent::Returned { .. } => "returned",
            MissionEvent::ReturnFailed { .. } => "return_failed",
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn name_matches_the_json_kind() {
        let events = [
            MissionEvent::RobotPose {
                pose: Pose2D::default(),
            },
            MissionEvent::DetectionStarted,
            MissionEvent::InspectionPose {
                room: 1,
                index: 0,
                status: PoseStatus::SkippedBlocked,
            },
            MissionEvent::DirtUnreached { id: 3 },
            MissionEvent::RoomUnseen {
                room: 2,
                scale: 1,
                floor_cells: 10,
                unseen_cells: 3,
                runs: vec![[4, 5, 3]],
            },
        ];
        for e in events {
            let json = serde_json::to_value(&e).unwrap();
            assert_eq!(json["kind"], e.name());
            let back: MissionEvent = serde_json::from_value(json).unwrap();
            assert_eq!(back, e);
        }
    }
}
