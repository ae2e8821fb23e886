//! The userdata keys the behaviours read and write, under their default names (a mission file
//! may remap them per state).

use roomtour_core::Key;

use crate::mission::{DirtLedger, MarkerList, RoomLedger, RoomPlan};

/// The room plan ([`RoomPlan`]): written by `AnalyzeMap`, read by `GoToNextUnprocessedRoom` and
/// `InspectRoom`.
pub const ROOM_PLAN: Key<RoomPlan> = Key::new("room_plan");

/// What was done in each room ([`RoomLedger`]): written by `AnalyzeMap` (all pending, or
/// reconciled with an existing ledger on resume), `GoToNextUnprocessedRoom` and `InspectRoom`.
pub const ROOMS: Key<RoomLedger> = Key::new("rooms");

/// The id of the room the robot is in (`u32`): written by `GoToNextUnprocessedRoom`, read by
/// `InspectRoom`.
pub const CURRENT_ROOM: Key<u32> = Key::new("current_room");

/// Dirt spots and their status ([`DirtLedger`]): written by `DetectionOff`,
/// `GoToNextUnprocessedDirt`, `Clean` and `GoToInspectLocation`.
pub const DIRT: Key<DirtLedger> = Key::new("dirt");

/// Markers seen ([`MarkerList`]): written by `DetectionOff`, read by `ChangeTool` when it looks
/// for the wagon's marker.
pub const MARKERS: Key<MarkerList> = Key::new("markers");

/// The id of the dirt spot being handled (`u32`): written by `GoToNextUnprocessedDirt`, read by
/// `Clean` and `GoToInspectLocation`.
pub const CURRENT_DIRT: Key<u32> = Key::new("current_dirt");

/// The tool mounted (`String`): written by `ChangeTool`.
pub const TOOL: Key<String> = Key::new("tool");
