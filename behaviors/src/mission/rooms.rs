//! Rooms: the plan made by map analysis (which rooms, in which order) and the ledger of what
//! the mission did in each (inspected or unreachable, poses planned and reached).

use roomtour_robot::Pose2D;
use serde::{Deserialize, Serialize};

use super::labels::RoomLabels;

/// An axis-aligned box in the map frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxM {
    /// Smallest x.
    pub min_x: f64,
    /// Smallest y.
    pub min_y: f64,
    /// Largest x.
    pub max_x: f64,
    /// Largest y.
    pub max_y: f64,
}

impl BoxM {
    /// Whether (`x`, `y`) lies inside (borders included).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.min_x && x <= self.max_x && y >= self.min_y && y <= self.max_y
    }
}

/// One room as map analysis found it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedRoom {
    /// Room id (the label in the segmentation, 1..N).
    pub id: u32,
    /// A free point deep inside the room (map frame, metres): where the robot goes first.
    pub centre: (f64, f64),
    /// Floor area, m².
    pub area_m2: f64,
    /// Bounding box in the map frame.
    pub bbox: BoxM,
    /// Ids of the rooms sharing a border with this one.
    pub neighbours: Vec<u32>,
}

/// The result of map analysis: every room, in the order the mission visits them.
///
/// Rooms that no path reached from the start when planning are not dropped: they come last in
/// [`RoomPlan::rooms`] and are listed in [`RoomPlan::unreachable`], so the mission still tries
/// them (the live robot may know better than the static map) and reports them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct RoomPlan {
    /// Rooms in visiting order.
    pub rooms: Vec<PlannedRoom>,
    /// Ids of the rooms the planner found no path to.
    pub unreachable: Vec<u32>,
    /// Length of the closed tour from the start through all reachable rooms, metres.
    pub tour_length_m: f64,
    /// Where the tour starts (the robot's pose at analysis time).
    pub start: Pose2D,
    /// The segmentation method used.
    pub method: String,
    /// Which room each map cell belongs to.
    pub labels: RoomLabels,
}

impl RoomPlan {
    /// The room with id `id`.
    pub fn room(&self, id: u32) -> Option<&PlannedRoom> {
        self.rooms.iter().find(|r| r.id == id)
    }
}

/// What the mission has done with a room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RoomStatus {
    /// Not visited yet.
    #[default]
    Pending,
    /// The robot reached the room; inspection has not finished.
    Visiting,
    /// Inspection finished (every pose reached or skipped).
    Inspected,
    /// Neither the centre nor any random location inside could be reached.
    Unreachable,
}

impl RoomStatus {
    /// Whether the mission is finished with the room.
    pub fn is_done(self) -> bool {
        matches!(self, RoomStatus::Inspected | RoomStatus::Unreachable)
    }
}

/// What happened to one inspection pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PoseStatus {
    /// Still to do.
    #[default]
    Todo,
    /// The robot reached it.
    Reached,
    /// Left out: the live inflated map shows it blocked.
    SkippedBlocked,
    /// Left out: navigation to it failed.
    SkippedUnreachable,
    /// Left out: the live coverage grid shows that what it would see was seen already.
    SkippedSeen,
}

/// One inspection pose of a room.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InspectionPose {
    /// The pose in the map frame.
    pub pose: Pose2D,
    /// What happened to it.
    pub status: PoseStatus,
}

/// The mission's record of one room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomRecord {
    /// Room id.
    pub id: u32,
    /// Where the mission stands with it.
    pub status: RoomStatus,
    /// Where the robot entered the room (the centre or a random free location), if it did.
    pub entered_at: Option<Pose2D>,
    /// Navigation attempts made to enter it.
    pub entry_attempts: u32,
    /// Its inspection poses, in the order they were planned (empty until inspection starts).
    pub poses: Vec<InspectionPose>,
    /// What the camera saw of its floor by the end of its inspection (`None` before, or when
    /// nothing was observed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<RoomCoverage>,
}

/// How much of a room's floor the camera saw (the live coverage grid).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RoomCoverage {
    /// Floor cells seen.
    pub seen: u32,
    /// Floor cells the robot's footprint can reach in the room.
    pub total: u32,
    /// The unseen floor cells as row runs `[row, first column, length]` (map cells).
    pub unseen: Vec<[u32; 3]>,
}

impl RoomCoverage {
    /// The fraction of the floor seen (1 for a room without floor).
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            1.0
        } else {
            f64::from(self.seen) / f64::from(self.total)
        }
    }
}

impl RoomRecord {
    /// A pending room.
    pub fn new(id: u32) -> Self {
        Self {
            id,
            status: RoomStatus::Pending,
            entered_at: None,
            entry_attempts: 0,
            poses: Vec::new(),
            coverage: None,
        }
    }

    /// Number of inspection poses planned.
    pub fn poses_planned(&self) -> usize {
        self.poses.len()
    }

    /// Number of inspection poses reached.
    pub fn poses_reached(&self) -> usize {
        self.count(PoseStatus::Reached)
    }

    /// Number of inspection poses with `status`.
    pub fn count(&self, status: PoseStatus) -> usize {
        self.poses.iter().filter(|p| p.status == status).count()
    }
}

/// The mission's record of every room, in visiting order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct RoomLedger {
    /// One record per room.
    pub rooms: Vec<RoomRecord>,
}

impl RoomLedger {
    /// A ledger with every room of `plan` pending, in the plan's order.
    pub fn from_plan(plan: &RoomPlan) -> Self {
        Self {
            rooms: plan.rooms.iter().map(|r| RoomRecord::new(r.id)).collect(),
        }
    }

    /// Brings the ledger in line with `plan` and keeps what is known: records of rooms in the
    /// plan keep their state (a resumed mission does not redo finished rooms), records of rooms
    /// no longer in the plan are dropped, new rooms are added as pending; the plan's order wins.
    ///
    /// A room whose inspection was cut short (`visiting`) starts over as pending with no poses:
    /// what the camera saw there was still in memory (detections are merged into the dirt list
    /// when the room's detection stops), so looking again is the only way not to lose it.
    pub fn reconcile(&mut self, plan: &RoomPlan) {
        let mut old = std::mem::take(&mut self.rooms);
        self.rooms = plan
            .rooms
            .iter()
            .map(|r| match old.iter().position(|rec| rec.id == r.id) {
                Some(i) => {
                    let mut rec = old.swap_remove(i);
                    if rec.status == RoomStatus::Visiting {
                        rec.status = RoomStatus::Pending;
                        rec.poses.clear();
                    }
                    rec
                }
                None => RoomRecord::new(r.id),
            })
            .collect();
    }

    /// The record of room `id`.
    pub fn get(&self, id: u32) -> Option<&RoomRecord> {
        self.rooms.iter().find(|r| r.id == id)
    }

    /// The record of room `id`, to change it.
    pub fn get_mut(&mut self, id: u32) -> Option<&mut RoomRecord> {
        self.rooms.iter_mut().find(|r| r.id == id)
    }

    /// The first room (in visiting order) the mission is not finished with.
    pub fn next_unprocessed(&self) -> Option<&RoomRecord> {
        self.rooms.iter().find(|r| !r.status.is_done())
    }

    /// Number of rooms the mission is finished with (inspected or unreachable).
    pub fn done_count(&self) -> usize {
        self.rooms.iter().filter(|r| r.status.is_done()).count()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn plan(ids: &[u32]) -> RoomPlan {
        RoomPlan {
            rooms: ids
                .iter()
                .map(|&id| PlannedRoom {
                    id,
                    centre: (id as f64, 0.0),
                    area_m2: 10.0,
                    bbox: BoxM {
                        min_x: 0.0,
                        min_y: 0.0,
                        max_x: 1.0,
                        max_y: 1.0,
                    },
                    neighbours: vec![],
                })
                .collect(),
            ..RoomPlan::default()
        }
    }

    #[test]
    fn next_unprocessed_skips_done_rooms_in_order() {
        let mut ledger = RoomLedger::from_plan(&plan(&[3, 1, 2]));
        assert_eq!(ledger.next_unprocessed().unwrap().id, 3);
        ledger.get_mut(3).unwrap().status = RoomStatus::Inspected;
        ledger.get_mut(1).unwrap().status = RoomStatus::Unreachable;
        assert_eq!(ledger.next_unprocessed().unwrap().id, 2);
        assert_eq!(ledger.done_count(), 2);
        ledger.get_mut(2).unwrap().status = RoomStatus::Visiting;
        assert_eq!(ledger.next_unprocessed().unwrap().id, 2);
        ledger.get_mut(2).unwrap().status = RoomStatus::Inspected;
        assert!(ledger.next_unprocessed().is_none());
    }

    #[test]
    fn reconcile_keeps_finished_rooms_and_takes_the_plan_order() {
        let mut ledger = RoomLedger::from_plan(&plan(&[1, 2, 3]));
        ledger.get_mut(2).unwrap().status = RoomStatus::Inspected;
        ledger.reconcile(&plan(&[4, 2, 1]));
        let ids: Vec<u32> = ledger.rooms.iter().map(|r| r.id).collect();
        assert_eq!(ids, [4, 2, 1]);
        assert_eq!(ledger.get(2).unwrap().status, RoomStatus::Inspected);
        assert_eq!(ledger.get(4).unwrap().status, RoomStatus::Pending);
        assert!(ledger.get(3).is_none());
    }

    #[test]
    fn reconcile_starts_a_half_inspected_room_over() {
        let mut ledger = RoomLedger::from_plan(&plan(&[1, 2]));
        let rec = ledger.get_mut(1).unwrap();
        rec.status = RoomStatus::Visiting;
        rec.entry_attempts = 2;
        rec.poses.push(InspectionPose {
            pose: Pose2D::default(),
            status: PoseStatus::Reached,
        });
        ledger.reconcile(&plan(&[1, 2]));
        let rec = ledger.get(1).unwrap();
        assert_eq!(rec.status, RoomStatus::Pending);
        assert!(rec.poses.is_empty());
        assert_eq!(rec.entry_attempts, 2, "the attempts made are kept");
    }

    #[test]
    fn statuses_serialise_in_snake_case() {
        assert_eq!(
            serde_json::to_string(&RoomStatus::Unreachable).unwrap(),
            "\"unreachable\""
        );
        assert_eq!(
            serde_json::to_string(&PoseStatus::SkippedBlocked).unwrap(),
            "\"skipped_blocked\""
        );
    }
}
