//! The parameters of `InspectRoom`, shared by its grid and coverage planners.

use schemars::JsonSchema;
use serde::Deserialize;

use crate::inspection::InspectionOptions;

/// How `InspectRoom` chooses where to look from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Planner {
    /// Viewpoints planned from the camera model and the map so that the camera sees the whole
    /// room (set cover of what candidate viewpoints see), then a revisit of unseen patches.
    #[default]
    Coverage,
    /// A grid of poses every `step_m`, visited cheapest next (the earlier method).
    Grid,
}

/// Parameters of `InspectRoom`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct InspectRoomParams {
    /// How the inspection poses are chosen: `coverage` (default) or `grid`.
    pub planner: Planner,
    /// Grid planner: spacing of the grid of inspection poses over the room, metres (default
    /// and range: [`InspectionOptions`]).
    pub step_m: f64,
    /// Grid planner: least distance from an inspection pose to the nearest static obstacle,
    /// metres (default and range: [`InspectionOptions`]).
    pub clearance_m: f64,
    /// How often a pose whose navigation failed is tried again before it is skipped.
    pub retries: u32,
    /// Most poses planned in one room (the rest is left out): a guard against runaway plans,
    /// set well above what real rooms need (a 4000 m² corridor system takes about 930 poses;
    /// 400 left 46 % of it unseen).
    pub max_poses: u32,
    /// Coverage planner: side of the blocks of the room that each hold one candidate
    /// viewpoint, metres.
    pub candidate_step_m: f64,
    /// Coverage planner: unseen floor patches at least this large (m²) are looked at again
    /// after the planned viewpoints; a viewpoint must newly see half of it.
    pub min_patch_m2: f64,
    /// Coverage planner: rounds of looking at unseen patches again (0: none).
    pub revisits: u32,
}

impl Default for InspectRoomParams {
    fn default() -> Self {
        let grid = InspectionOptions::default();
        Self {
            planner: Planner::Coverage,
            step_m: grid.step_m,
            clearance_m: grid.clearance_m,
            retries: 1,
            max_poses: 4000,
            candidate_step_m: 0.4,
            min_patch_m2: 0.1,
            revisits: 3,
        }
    }
}

impl InspectRoomParams {
    /// The grid planner's options.
    pub fn grid(&self) -> InspectionOptions {
        InspectionOptions {
            step_m: self.step_m,
            clearance_m: self.clearance_m,
        }
    }
}
