//! The mission behaviours: executor states that drive the robot through the adapter traits.
//!
//! | behaviour | does | outcomes |
//! | --- | --- | --- |
//! | [`AnalyzeMap`] | segments the map, plans the room sequence | `succeeded`, `aborted` |
//! | [`GoToNextUnprocessedRoom`] | drives into the next room not done (centre, then random free spots) | `succeeded`, `no_rooms_left`, `aborted` |
//! | [`InspectRoom`] | visits the room's inspection poses, cheapest next | `succeeded`, `aborted` |
//! | [`DetectionOn`] / [`DetectionOff`] | switch detection, collect dirt and markers | `succeeded`, `aborted` |
//! | [`ChangeTool`] | drives to the tool wagon, changes the tool | `succeeded`, `aborted` |
//! | [`GoToNextUnprocessedDirt`] | approaches the nearest dirt spot not done | `succeeded`, `no_dirt_left`, `aborted` |
//! | [`Clean`] | cleans the current spot | `succeeded`, `aborted` |
//! | [`GoToInspectLocation`] | looks at the spot again: cleaned or still dirty | `cleaned`, `dirty`, `aborted` |
//! | [`GoToStart`] | the return leg: back to the start pose (or next to it) | `succeeded`, `aborted` |
//!
//! Every behaviour is built from its `Params` (serde, `deny_unknown_fields`, JSON schema) and the
//! shared [`MissionContext`]; parameters are checked by the constructor ([`ParamError`]). All may
//! also end `preempted`: a preempt cancels the robot action in flight through its token. A pause
//! takes effect between robot goals (the goal in flight is finished first). The
//! userdata keys they use are in [`keys`]; what they tell the viewer and the log travels as
//! [`MissionEvent`]s on the executor's event stream.

mod analyze_map;
mod approach;
mod change_tool;
mod clean;
mod context;
mod detection;
mod detection_session;
mod drive;
mod go_to_inspect_location;
mod go_to_next_dirt;
mod go_to_next_room;
mod go_to_start;
mod inspect_coverage;
mod inspect_params;
mod inspect_room;
pub mod keys;

pub use analyze_map::{AnalyzeMap, AnalyzeMapParams};
pub use change_tool::{ChangeTool, ChangeToolParams};
pub use clean::{Clean, CleanParams};
pub use context::{ContextError, FleetSeat, MissionContext, MissionSettings};
pub use detection::{DetectionOff, DetectionOffParams, DetectionOn};
pub use detection_session::{Collected, DetectionOnParams, DetectionSession};
pub use go_to_inspect_location::{GoToInspectLocation, GoToInspectLocationParams};
pub use go_to_next_dirt::{GoToNextUnprocessedDirt, GoToNextUnprocessedDirtParams};
pub use go_to_next_room::{GoToNextUnprocessedRoom, GoToNextUnprocessedRoomParams};
pub use go_to_start::{GoToStart, GoToStartParams};
pub use inspect_params::{InspectRoomParams, Planner};
pub use inspect_room::InspectRoom;

use roomtour_core::limits::Range;
use roomtour_core::{Context, EventKind};
use thiserror::Error;

use crate::mission::MissionEvent;

/// A behaviour parameter with a value that makes no sense.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("parameter `{field}`: {message}")]
pub struct ParamError {
    /// The parameter's name.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl ParamError {
    /// An error for `field`.
    pub fn new(field: &str, message: impl Into<String>) -> Self {
        Self {
            field: field.to_owned(),
            message: message.into(),
        }
    }

    /// Checks `value` against its range (one of [`roomtour_core::limits`]).
    pub fn in_range(field: &str, value: f64, range: &Range) -> Result<(), Self> {
        range
            .check(value)
            .map(drop)
            .map_err(|e| Self::new(field, e.to_string()))
    }
}

/// Emits a domain event on the executor's event stream (only built when somebody listens).
pub(crate) fn emit(ctx: &Context<'_>, event: MissionEvent) {
    ctx.emit(|| EventKind::Domain {
        name: event.name().to_owned(),
        data: serde_json::to_value(&event).unwrap_or(serde_json::Value::Null),
    });
}

/// Ends a behaviour `aborted` because of `reason`: logs it and gives it to the executor, which
/// reports it as the mission's `outcome_reason` when the mission fails because of it.
pub(crate) fn abort(ctx: &mut Context<'_>, reason: String) -> roomtour_core::Outcome {
    tracing::warn!(path = %ctx.path(), "{reason}");
    ctx.explain(reason);
    roomtour_core::Outcome::ABORTED
}

/// Announces what the detection collector found since the last call.
pub(crate) fn announce_finds(ctx: &Context<'_>, mission: &MissionContext) {
    for event in mission.detection().take_announcements() {
        emit(ctx, event);
    }
}
