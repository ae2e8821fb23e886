//! The mission's domain model: the typed userdata the behaviours share (the room plan, what was
//! done in each room, dirt spots, markers) and the domain events they emit.

pub mod dirt;
pub mod events;
pub mod labels;
pub mod markers;
pub mod rooms;

pub use dirt::{DirtLedger, DirtSpot, DirtStatus, Observation};
pub use events::{GoalPurpose, MAX_UNSEEN_RUNS, MissionEvent};
pub use labels::{LabelsError, RoomLabels};
pub use markers::{Marker, MarkerList};
pub use rooms::{
    BoxM, InspectionPose, PlannedRoom, PoseStatus, RoomCoverage, RoomLedger, RoomPlan, RoomRecord,
    RoomStatus,
};
