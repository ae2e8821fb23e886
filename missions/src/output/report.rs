//! The mission report (`--report OUT.json`), exactly in the shape the project promises:
//!
//! ```json
//! {"outcome": "succeeded",
//!  "rooms": [{"id": 3, "status": "inspected", "poses_planned": 9, "poses_reached": 8,
//!             "coverage": 0.99}],
//!  "dirt": [{"x": 1.5, "y": 2.0, "status": "cleaned"}],
//!  "sim": {"dirt_total": 20, "dirt_found": 20, "dirt_cleaned": 19, "coverage": 0.93,
//!          "path_length_m": 410.2, "sim_time_s": 1802.5},
//!  "wall_time_s": 0.8}
//! ```

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Report {
    /// The mission's final outcome (`preempted` when stopped, `error` when a state failed).
    pub outcome: String,
    /// Why the mission ended other than `succeeded`: the state that aborted (or failed, or was
    /// preempted) and why, e.g. `CHANGE_TOOL: no tool wagon: ...`; `null` when it succeeded.
    pub outcome_reason: Option<String>,
    /// Every room of the segmentation, in plan order.
    pub rooms: Vec<RoomReport>,
    /// Every dirt spot the mission knows of (found by detection).
    pub dirt: Vec<DirtReport>,
    /// Ground truth from the simulator; `null` on other backends.
    pub sim: Option<SimReport>,
    /// Wall-clock seconds the mission ran.
    pub wall_time_s: f64,
    /// What each robot of a fleet did (`roomtour run --robots N`, `roomtour fleet`); absent
    /// for one robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fleet: Option<super::fleet_report::FleetReport>,
}

/// What became of one room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoomReport {
    /// The room's id in the segmentation.
    pub id: u32,
    /// `inspected`, `unreachable`, `incomplete` (entered, inspection cut short) or
    /// `not_attempted` (the mission ended before it tried the room).
    pub status: RoomStatus,
    /// Inspection poses planned in the room.
    pub poses_planned: u32,
    /// Inspection poses the robot reached.
    pub poses_reached: u32,
    /// Fraction of the room's reachable floor cells the camera saw (the mission's live
    /// coverage grid, from the robot poses observed while detection ran); `null` when the room
    /// was not inspected to the end or detection never ran.
    pub coverage: Option<f64>,
}

/// A room's final status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RoomStatus {
    /// All its reachable inspection poses were visited.
    Inspected,
    /// The robot tried and could not get into it (centre and random free spots failed).
    Unreachable,
    /// The robot got into it but the mission ended before its inspection finished.
    Incomplete,
    /// The mission ended (failed or preempted) before it tried to go there.
    NotAttempted,
}

impl RoomStatus {
    /// The report status of a room with ledger status `status`.
    pub fn of(status: roomtour_behaviors::mission::RoomStatus) -> Self {
        use roomtour_behaviors::mission::RoomStatus as L;
        match status {
            L::Inspected => RoomStatus::Inspected,
            L::Unreachable => RoomStatus::Unreachable,
            L::Visiting => RoomStatus::Incomplete,
            L::Pending => RoomStatus::NotAttempted,
        }
    }

    /// The status as written in the report.
    pub const fn as_str(self) -> &'static str {
        match self {
            RoomStatus::Inspected => "inspected",
            RoomStatus::Unreachable => "unreachable",
            RoomStatus::Incomplete => "incomplete",
            RoomStatus::NotAttempted => "not_attempted",
        }
    }
}

impl Report {
    /// The report of a mission that ended with `outcome` (for `reason`), from its final
    /// `userdata` (the `rooms` and `dirt` ledgers; missing ones are empty).
    pub fn from_userdata(
        outcome: &str,
        reason: Option<String>,
        userdata: &roomtour_core::Userdata,
        sim: Option<SimReport>,
        wall_time_s: f64,
    ) -> Self {
        use roomtour_behaviors::mission::{DirtLedger, DirtStatus as D, RoomLedger};
        let rooms: RoomLedger = userdata
            .get_ref::<RoomLedger>("rooms")
            .cloned()
            .unwrap_or_default();
        let dirt: DirtLedger = userdata
            .get_ref::<DirtLedger>("dirt")
            .cloned()
            .unwrap_or_default();
        Report {
            outcome: outcome.to_string(),
            outcome_reason: reason,
            rooms: rooms
                .rooms
                .iter()
                .map(|r| RoomReport {
                    id: r.id,
                    status: RoomStatus::of(r.status),
                    poses_planned: u32::try_from(r.poses_planned()).unwrap_or(u32::MAX),
                    poses_reached: u32::try_from(r.poses_reached()).unwrap_or(u32::MAX),
                    coverage: r.coverage.as_ref().map(|c| c.fraction()),
                })
                .collect(),
            dirt: dirt
                .spots
                .iter()
                .map(|s| DirtReport {
                    x: s.x,
                    y: s.y,
                    status: match s.status {
                        D::Cleaned => DirtStatus::Cleaned,
                        D::Failed => DirtStatus::Failed,
                        D::Unreached | D::Unprocessed => DirtStatus::Unreached,
                    },
                })
                .collect(),
            sim,
            wall_time_s,
            fleet: None,
        }
    }
}

/// Why a mission ended other than `succeeded` (`None` when it succeeded): the latest state
/// that aborted, failed or was preempted, and its reason.
pub fn outcome_reason(
    finished: &roomtour_core::Finished<roomtour_core::StateMachine>,
) -> Option<String> {
    match &finished.outcome {
        Ok(o) if o.as_str() == "succeeded" => None,
        Ok(o) => Some(match &finished.failure {
            Some(f) => f.to_string(),
            None => format!("the mission's machine ended `{o}`"),
        }),
        Err(e) => Some(
            finished
                .failure
                .as_ref()
                .map_or_else(|| e.to_string(), ToString::to_string),
        ),
    }
}

/// The JSON Schema of the report (`roomtour schema --report`).
pub fn report_schema() -> schemars::Schema {
    schemars::schema_for!(Report)
}

/// What became of one dirt spot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DirtReport {
    /// Map-frame x, metres.
    pub x: f64,
    /// Map-frame y, metres.
    pub y: f64,
    /// `cleaned`, `failed` or `unreached`.
    pub status: DirtStatus,
}

/// A dirt spot's final status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DirtStatus {
    /// Cleaned and verified clean.
    Cleaned,
    /// Cleaning was tried but the spot is still dirty (or cleaning failed).
    Failed,
    /// The robot never got to clean it.
    Unreached,
}

/// Simulator ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimReport {
    /// Dirt spots in the simulated world at the start.
    pub dirt_total: u32,
    /// Of those, how many have a merged detection within 0.3 m.
    pub dirt_found: u32,
    /// Of those, how many the robot removed.
    pub dirt_cleaned: u32,
    /// Fraction of the free cells reachable by the robot that the camera saw.
    pub coverage: f64,
    /// Distance driven, metres.
    pub path_length_m: f64,
    /// Simulated seconds.
    pub sim_time_s: f64,
}

/// How close a merged detection must be to a true dirt spot for the spot to count as found.
pub const FOUND_RADIUS_M: f64 = 0.3;

/// How many of `truth` have one of `detections` within [`FOUND_RADIUS_M`].
pub fn count_found(truth: &[(f64, f64)], detections: &[(f64, f64)]) -> u32 {
    let found = truth
        .iter()
        .filter(|(tx, ty)| {
            detections
                .iter()
                .any(|(dx, dy)| (tx - dx).hypot(ty - dy) <= FOUND_RADIUS_M)
        })
        .count();
    u32::try_from(found).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn json_shape_matches_the_promise() {
        let r = Report {
            outcome: "succeeded".into(),
            outcome_reason: None,
            rooms: vec![RoomReport {
                id: 1,
                status: RoomStatus::Inspected,
                poses_planned: 4,
                poses_reached: 3,
                coverage: Some(0.98),
            }],
            dirt: vec![DirtReport {
                x: 1.0,
                y: 2.0,
                status: DirtStatus::Unreached,
            }],
            sim: Some(SimReport {
                dirt_total: 1,
                dirt_found: 1,
                dirt_cleaned: 0,
                coverage: 0.5,
                path_length_m: 3.0,
                sim_time_s: 10.0,
            }),
            wall_time_s: 0.1,
            fleet: None,
        };
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["rooms"][0]["status"], "inspected");
        assert_eq!(v["dirt"][0]["status"], "unreached");
        assert_eq!(v["sim"]["dirt_total"], 1);
        let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 6);
        let back: Report = serde_json::from_value(v).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn room_statuses_say_what_happened() {
        use roomtour_behaviors::mission::RoomStatus as L;
        for (ledger, report) in [
            (L::Inspected, "inspected"),
            (L::Unreachable, "unreachable"),
            (L::Visiting, "incomplete"),
            (L::Pending, "not_attempted"),
        ] {
            let s = RoomStatus::of(ledger);
            assert_eq!(s.as_str(), report);
            assert_eq!(serde_json::to_value(s).unwrap(), report);
        }
        let schema = serde_json::to_string(&report_schema()).unwrap();
        for word in ["not_attempted", "incomplete", "unreached", "sim_time_s"] {
            assert!(schema.contains(word), "{word} missing from the schema");
        }
    }

    #[test]
    fn found_means_within_a_third_of_a_metre() {
        let truth = [(0.0, 0.0), (5.0, 5.0)];
        assert_eq!(count_found(&truth, &[(0.2, 0.2)]), 1);
        assert_eq!(count_found(&truth, &[(0.3, 0.3)]), 0);
        assert_eq!(count_found(&truth, &[(0.1, 0.0), (5.0, 4.8)]), 2);
    }
}
