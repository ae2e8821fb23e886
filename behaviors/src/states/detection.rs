//! `DetectionOn` / `DetectionOff`: switch the robot's detector and collect what it sees.
//!
//! `DetectionOn` subscribes to the detector *before* switching it on and starts a background
//! collector task, so no detection is lost between the two. The collector transforms every
//! detection to the map frame and merges it at once (dirt by position, markers by label,
//! position and heading), while the mission goes on (e.g. `InspectRoom`). `DetectionOff` switches
//! the detector off, lets the collector drain everything already sent, and merges the session
//! into the `dirt` and `markers` userdata. The collector also ends when the machine around
//! `DetectionOn` is preempted, or when the mission context is dropped.

use std::sync::{Arc, Mutex};

use async_trait::async_trait;
use nalgebra::Isometry3;
use roomtour_core::robot::{Detection, Pose2D};
use roomtour_core::{Context, Key, KeySpec, Outcome, State, StateError};
use schemars::JsonSchema;
use serde::Deserialize;
use tokio::sync::broadcast;
use tokio::task::JoinHandle;
use tokio_util::sync::CancellationToken;

use super::context::MissionContext;
use super::{ParamError, emit, keys};
use crate::mission::{DirtLedger, MarkerList, MissionEvent, RoomLabels};

/// Parameters of `DetectionOn`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DetectionOnParams {
    /// Detection label of dirt.
    pub dirt_label: String,
    /// Labels starting with this are fiducial markers (e.g. `marker/7`).
    pub marker_prefix: String,
    /// Dirt detections closer than this (metres) to a known spot are merged into it.
    pub dirt_merge_m: f64,
    /// Marker detections with the same label closer than this (metres) are merged.
    pub marker_merge_m: f64,
}

impl Default for DetectionOnParams {
    fn default() -> Self {
        Self {
            dirt_label: "dirt".into(),
            marker_prefix: "marker/".into(),
            dirt_merge_m: 0.4,
            marker_merge_m: 0.5,
        }
    }
}

impl DetectionOnParams {
    fn check(&self) -> Result<(), ParamError> {
        ParamError::positive("dirt_merge_m", self.dirt_merge_m)?;
        ParamError::positive("marker_merge_m", self.marker_merge_m)?;
        if self.dirt_label.is_empty() {
            return Err(ParamError::new("dirt_label", "must not be empty"));
        }
        Ok(())
    }
}

/// What one detection session collected.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Collected {
    /// Dirt spots, merged within the session.
    pub dirt: DirtLedger,
    /// Markers, merged within the session.
    pub markers: MarkerList,
    /// Detections received.
    pub received: u64,
    /// Detections lost because the collector fell behind the detector's channel.
    pub lost: u64,
    /// Detections with a label that is neither dirt nor a marker.
    pub ignored: u64,
}

struct Running {
    stop: CancellationToken,
    task: JoinHandle<Collected>,
    params: DetectionOnParams,
}

/// The detection session of a mission: at most one collector runs at a time.
#[derive(Default)]
pub struct DetectionSession {
    running: Mutex<Option<Running>>,
    /// Finds not yet announced on the event stream (the collector has no event handle; the
    /// running behaviours announce them).
    announcements: Arc<Mutex<Vec<MissionEvent>>>,
    /// The room labels, once map analysis has run, to tag dirt with its room.
    labels: Mutex<Option<RoomLabels>>,
}

impl DetectionSession {
    /// Whether a collector is running.
    pub fn is_running(&self) -> bool {
        lock(&self.running).is_some()
    }

    /// Lets the collector tag dirt with the room it lies in.
    pub fn set_labels(&self, labels: RoomLabels) {
        *lock(&self.labels) = Some(labels);
    }

    /// Takes the finds not yet announced.
    pub fn take_announcements(&self) -> Vec<MissionEvent> {
        std::mem::take(&mut *lock(&self.announcements))
    }

    /// Starts a collector on `rx`; `cancel` also ends it. Returns false (and leaves the running
    /// collector alone) when one already runs.
    fn start(
        &self,
        rx: broadcast::Receiver<Detection>,
        params: DetectionOnParams,
        cancel: CancellationToken,
    ) -> bool {
        let mut running = lock(&self.running);
        if running.is_some() {
            return false;
        }
        let stop = cancel;
        let labels = lock(&self.labels).clone();
        let task = tokio::spawn(collect(
            rx,
            stop.clone(),
            params.clone(),
            labels,
            Arc::clone(&self.announcements),
        ));
        *running = Some(Running { stop, task, params });
        true
    }

    /// Stops the collector and returns what it collected with the parameters it ran with;
    /// `None` when none was running.
    async fn stop(&self) -> Option<Result<(Collected, DetectionOnParams), StateError>> {
        let running = lock(&self.running).take()?;
        running.stop.cancel();
        Some(
            running
                .task
                .await
                .map(|c| (c, running.params))
                .map_err(|e| StateError::failed(format!("detection collector failed: {e}"))),
        )
    }
}

impl Drop for DetectionSession {
    fn drop(&mut self) {
        if let Some(running) = lock(&self.running).take() {
            running.stop.cancel();
        }
    }
}

/// Locks a mutex; a poisoned lock only means a holder panicked, the data is still whole
/// (every critical section here is a single assignment or push).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The detection's pose in the map frame: `to_map[0] * to_map[1] * … * pose`.
pub fn to_map_frame(d: &Detection) -> Pose2D {
    let chain = d
        .to_map
        .iter()
        .fold(Isometry3::identity(), |acc, t| acc * t);
    Pose2D::from_isometry3(&(chain * d.pose))
}

async fn collect(
    mut rx: broadcast::Receiver<Detection>,
    stop: CancellationToken,
    params: DetectionOnParams,
    labels: Option<RoomLabels>,
    announcements: Arc<Mutex<Vec<MissionEvent>>>,
) -> Collected {
    let mut c = Collected::default();
    let mut take = |d: Detection, c: &mut Collected| {
        c.received += 1;
        let p = to_map_frame(&d);
        if d.label == params.dirt_label {
            let room = labels.as_ref().map(|l| l.at(p.x, p.y)).filter(|r| *r != 0);
            if let crate::mission::Observation::New(id) =
                c.dirt.observe(p.x, p.y, room, params.dirt_merge_m)
            {
                lock(&announcements).push(MissionEvent::DirtFound { id, x: p.x, y: p.y });
            }
        } else if d.label.starts_with(&params.marker_prefix) {
            if c.markers.observe(&d.label, p, 1, params.marker_merge_m) {
                lock(&announcements).push(MissionEvent::MarkerFound {
                    label: d.label,
                    pose: p,
                });
            }
        } else {
            c.ignored += 1;
        }
    };
    loop {
        tokio::select! {
            biased;
            r = rx.recv() => match r {
                Ok(d) => take(d, &mut c),
                Err(broadcast::error::RecvError::Lagged(n)) => c.lost += n,
                Err(broadcast::error::RecvError::Closed) => return c,
            },
            _ = stop.cancelled() => break,
        }
    }
    // Everything sent before the stop is already in the channel: drain it.
    loop {
        match rx.try_recv() {
            Ok(d) => take(d, &mut c),
            Err(broadcast::error::TryRecvError::Lagged(n)) => c.lost += n,
            Err(_) => return c,
        }
    }
}

/// Switches detection on and starts collecting (see the module docs).
///
/// Outcomes: `succeeded`; `aborted` when the detector cannot be switched on.
pub struct DetectionOn {
    params: DetectionOnParams,
    mission: Arc<MissionContext>,
}

impl DetectionOn {
    /// The behaviour with `params`.
    pub fn new(params: DetectionOnParams, mission: Arc<MissionContext>) -> Result<Self, ParamError> {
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
        let rx = detector.subscribe();
        if let Err(e) = detector.set_enabled(true).await {
            tracing::warn!(path = %ctx.path(), "cannot switch detection on: {e}");
            return Ok(Outcome::ABORTED);
        }
        session.start(rx, self.params.clone(), ctx.cancel_token());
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
    pub fn new(_params: DetectionOffParams, mission: Arc<MissionContext>) -> Result<Self, ParamError> {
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
        for e in session.take_announcements() {
            emit(ctx, e);
        }
        let mut dirt = read_or_default(ctx, &keys::DIRT)?;
        let new = dirt.absorb(&collected.dirt, params.dirt_merge_m);
        let mut markers = read_or_default(ctx, &keys::MARKERS)?;
        markers.absorb(&collected.markers, params.marker_merge_m);
        ctx.set(&keys::DIRT, dirt)?;
        ctx.set(&keys::MARKERS, markers)?;
        if collected.lost > 0 {
            tracing::warn!(
                path = %ctx.path(),
                "detection collector fell behind and lost {} detections",
                collected.lost
            );
        }
        emit(
            ctx,
            MissionEvent::DetectionStopped {
                detections: collected.received,
                lost: collected.lost,
                new_dirt: new.len(),
            },
        );
        match switched_off {
            Ok(()) => Ok(Outcome::SUCCEEDED),
            Err(e) => {
                tracing::warn!(path = %ctx.path(), "cannot switch detection off: {e}");
                Ok(Outcome::ABORTED)
            }
        }
    }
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
