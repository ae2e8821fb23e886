//! The test file format (`roomtour test`): a mission, a default scenario and the cases, each a
//! scenario plus expectations.

use std::collections::BTreeMap;
use std::fmt;

use schemars::JsonSchema;
use serde::Deserialize;
use serde::de::{self, Deserializer, IgnoredAny, MapAccess, Visitor};

use crate::output::report::{DirtStatus, RoomStatus};
use crate::scenario::ScenarioFile;

/// A test file.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TestFile {
    /// Format version: 1.
    pub version: u32,
    /// The mission file under test, relative to this file.
    pub mission: String,
    /// What the tests are for.
    #[serde(default)]
    pub description: Option<String>,
    /// The scenario of cases that give none (a file relative to this one, or inline).
    #[serde(default)]
    pub scenario: Option<ScenarioRef>,
    /// The cases, run in order.
    pub cases: Vec<Case>,
}

/// One case.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Its name (unique in the file).
    pub name: String,
    /// What it checks.
    #[serde(default)]
    pub description: Option<String>,
    /// Its scenario: a file relative to the test file, or inline (an inline scenario may
    /// `extends:` a file). Default: the file's `scenario`.
    #[serde(default)]
    pub scenario: Option<ScenarioRef>,
    /// What must hold at the end.
    #[serde(default)]
    pub expect: Expect,
}

/// A scenario given by file or inline. Only its shape is read here; the loader reads the
/// scenario itself from the located tree.
#[derive(Debug, Clone, JsonSchema)]
#[serde(untagged)]
pub enum ScenarioRef {
    /// A scenario file, relative to the test file.
    File(String),
    /// An inline scenario.
    Inline(Box<ScenarioFile>),
}

impl<'de> Deserialize<'de> for ScenarioRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Shape;
        impl<'de> Visitor<'de> for Shape {
            type Value = ScenarioRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a scenario file name or an inline scenario (a mapping)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ScenarioRef, E> {
                Ok(ScenarioRef::File(v.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ScenarioRef, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(ScenarioRef::Inline(Box::default()))
            }
        }
        d.deserialize_any(Shape)
    }
}

/// What must hold when a case's run has ended. Every field is optional; an empty `expect`
/// only checks that the run ends.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// The mission's final outcome (`succeeded`, `failed`, `preempted`, …; `error` when a
    /// state failed).
    #[serde(default)]
    pub outcome: Option<String>,
    /// Text that the outcome reason (which state ended the mission, and why) must contain.
    #[serde(default)]
    pub outcome_reason: Option<String>,
    /// States that must be entered, in this order (other states may come between). A state
    /// is named by its path below the mission, or by the end of it (`CLEAN` for
    /// `CLEAN_DIRT/CLEAN`).
    #[serde(default)]
    pub entered: Option<Vec<String>>,
    /// States that must be entered, in any order.
    #[serde(default)]
    pub entered_any_order: Option<Vec<String>>,
    /// States that must never be entered.
    #[serde(default)]
    pub not_entered: Option<Vec<String>>,
    /// Userdata values at the end (JSON; mappings match when every key given matches,
    /// sequences element by element).
    #[serde(default)]
    pub userdata: Option<BTreeMap<String, serde_json::Value>>,
    /// Fields of the run report.
    #[serde(default)]
    pub report: Option<ReportExpect>,
    /// The run ends within this many simulated seconds.
    #[serde(default)]
    pub max_sim_time_s: Option<f64>,
}

/// Expected fields of the run report.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReportExpect {
    /// The number of rooms.
    #[serde(default)]
    pub room_count: Option<usize>,
    /// The status of these rooms, by id.
    #[serde(default)]
    pub rooms: Option<BTreeMap<u32, RoomStatus>>,
    /// The status of every room not named in `rooms`.
    #[serde(default)]
    pub other_rooms: Option<RoomStatus>,
    /// How many rooms have each status (statuses not given are not checked); unlike
    /// `rooms`, this does not depend on how the segmentation numbers the rooms.
    #[serde(default)]
    pub room_counts: Option<RoomCounts>,
    /// The statuses of the dirt spots, in any order (one per spot).
    #[serde(default)]
    pub dirt: Option<Vec<DirtStatus>>,
}

/// Numbers of rooms by status.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoomCounts {
    /// Rooms inspected.
    #[serde(default)]
    pub inspected: Option<usize>,
    /// Rooms found unreachable.
    #[serde(default)]
    pub unreachable: Option<usize>,
    /// Rooms entered whose inspection was cut short.
    #[serde(default)]
    pub incomplete: Option<usize>,
    /// Rooms never tried.
    #[serde(default)]
    pub not_attempted: Option<usize>,
}
