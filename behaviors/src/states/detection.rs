//! `DetectionOn` / `DetectionOff`: switch the robot's detector and collect what it sees.
//!
//! `DetectionOn` subscribes to the detector *before* switching it on and starts a background
//! collector task, so no detection is lost between the two. The collector transforms every
//! detection to the map frame and merges it at once (dirt by position, markers by label,
//! position and heading), while the mission goes on (e.g. `InspectRoom`). `DetectionOff` switches
//! the detector off, lets the collector drain everything already sent, and merges the session
//! into the `dirt` and `markers` userdata. The collector also ends when the machine around
//! `DetectionOn` is preempted, or when the mission context is dropped. It subscribes paced
//! (`Detector::subscribe_paced`): a simulator at full speed waits for it after every frame,
//! so it never loses detections to thread timing and a seed replays the same finds.
//!
//! `InspectRoom` merges what the running collector gathered so far when it finishes a room
//! ([`DetectionSession::checkpoint`]), so that a room is never recorded as inspected (and
//! journaled) while its detections still exist only in memory.
use std::sync::Arc;

use async_trait::async_trait;
use roomtour_core::{Context, Key, KeySpec, Outcome, State, StateError};
use schemars::JsonSchema;
use serde::Deserialize;

use super::context::MissionContext;
use super::detection_session::{Collected, DetectionOnParams};
use super::{ParamError, abort, emit, keys};
use crate::mission::{DirtLedger, MarkerList, MissionEvent};

/// Switches detection on and starts collecting (see the module docs).
///
/// Outcomes: `succeeded`; `aborted` when the detector cannot be switched on.
pub struct DetectionOn {
    params: DetectionOnParams,
    mission: Arc<MissionContext>,
}

impl DetectionOn {
    /// The behaviour with `params`.
    pub fn new(
        params: DetectionOnParams,
        mission: Arc<MissionContext>,
    ) -> Result<Self, ParamError> {
        params.check()?;
        Ok(Self { params, mission })
    }
}

#[async_trait]
impl State for DetectionOn {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let session = self.mission.detection();
        if session.is_running() {
            return Ok(Outcome::SUCCEEDED);
        }
        let detector = &self.mission.robot().detector;
        // Subscribe first: nothing detected after switching on can be missed.
        // Paced: a simulator at full speed waits for the collector, which then loses nothing
        // and finds the same spots on every run of a seed.
        let (rx, progress) = detector.subscribe_paced();
        if let Err(e) = detector.set_enabled(true).await {
            return Ok(abort(ctx, format!("cannot switch detection on: {e}")));
        }
        session
            .start(rx, progress, self.params.clone(), ctx.cancel_token())
            .await;
        emit(ctx, MissionEvent::DetectionStarted);
        Ok(Outcome::SUCCEEDED)
    }
}

/// Parameters of `DetectionOff` (none).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DetectionOffParams {}

/// Switches detection off and merges what the session collected into the `dirt` and `markers`
/// userdata (created when absent).
///
/// Outcomes: `succeeded`; `aborted` when the detector cannot be switched off (what was collected
/// is merged all the same).
pub struct DetectionOff {
    mission: Arc<MissionContext>,
}

impl DetectionOff {
    /// The behaviour.
    pub fn new(
        _params: DetectionOffParams,
        mission: Arc<MissionContext>,
    ) -> Result<Self, ParamError> {
        Ok(Self { mission })
    }
}

#[async_trait]
impl State for DetectionOff {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED, Outcome::ABORTED]
    }

    fn output_keys(&self) -> Vec<KeySpec> {
        vec![keys::DIRT.spec(), keys::MARKERS.spec()]
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let switched_off = self.mission.robot().detector.set_enabled(false).await;
        let session = self.mission.detection();
        let Some(stopped) = session.stop().await else {
            return Ok(if switched_off.is_ok() {
                Outcome::SUCCEEDED
            } else {
                Outcome::ABORTED
            });
        };
        let (collected, params) = stopped?;
        let new = merge_collected(ctx, &self.mission, &collected, &params)?;
        emit(
            ctx,
            MissionEvent::DetectionStopped {
                detections: collected.received,
                lost: collected.lost,
                new_dirt: new,
            },
        );
        match switched_off {
            Ok(()) => Ok(Outcome::SUCCEEDED),
            Err(e) => Ok(abort(ctx, format!("cannot switch detection off: {e}"))),
        }
    }
}

/// Merges what a collector gathered into the `dirt` and `markers` userdata; the number of
/// new dirt spots. A robot of a fleet merges into the fleet's finds instead, and its userdata
/// then mirrors them (every marker and spot any robot found, with the fleet's ids).
pub(crate) fn merge_collected(
    ctx: &mut Context<'_>,
    mission: &MissionContext,
    collected: &Collected,
    params: &DetectionOnParams,
) -> Result<usize, StateError> {
    let session = mission.detection();
    for e in session.take_announcements() {
        emit(ctx, e);
    }
    let mut dirt: DirtLedger = read_or_default(ctx, &keys::DIRT)?;
    let session_dirt = collected.dirt_ledger(session.labels().as_ref());
    let session_markers = collected.marker_list();
    let new = match mission.fleet() {
        Some(seat) => {
            let finds = seat.ledger.finds();
            let new = finds.absorb(
                &session_dirt,
                params.dirt_merge_m,
                &session_markers,
                params.marker_merge_m,
            );
            dirt = finds.mirror(seat.robot, &dirt);
            ctx.set(&keys::MARKERS, finds.markers())?;
            new
        }
        None => {
            let new = dirt.absorb(&session_dirt, params.dirt_merge_m);
            let mut markers: MarkerList = read_or_default(ctx, &keys::MARKERS)?;
            markers.absorb(&session_markers, params.marker_merge_m);
            ctx.set(&keys::MARKERS, markers)?;
            new
        }
    };
    ctx.set(&keys::DIRT, dirt)?;
    if collected.lost > 0 {
        tracing::warn!(
            path = %ctx.path(),
            "detection collector fell behind and lost {} detections",
            collected.lost
        );
    }
    Ok(new.len())
}

/// The value of an output key, or the default when nothing has written it yet.
pub(crate) fn read_or_default<T>(ctx: &Context<'_>, key: &Key<T>) -> Result<T, StateError>
where
    T: roomtour_core::Value + Default,
{
    if ctx.contains(key.name())? {
        Ok(ctx.get(key)?)
    } else {
        Ok(T::default())
    }
}
