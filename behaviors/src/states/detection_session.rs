//! The detection session of a mission: the background collector `DetectionOn` starts and
//! `DetectionOff` merges (see `super::detection`), and its parameters. It transforms every
//! detection to the map frame and merges it at once (dirt by position, markers by label,
//! position and heading) while the mission goes on. It subscribes paced
//! (`Detector::subscribe_paced`): a simulator at full speed waits for it after every frame,
//! so it never loses detections to thread timing and a seed replays the same finds.
//!
//! `InspectRoom` merges what the running collector gathered so far when it finishes a room
//! ([`DetectionSession::checkpoint`]), so that a room is never recorded as inspected (and
//! journaled) while its detections still exist only in memory.

use std::sync::{Arc, Mutex};

use roomtour_core::StateError;
use roomtour_robot::{Detection, Pose2D, ReadProgress};
use schemars::JsonSchema;
use serde::Deserialize;
use tokio::sync::{broadcast, mpsc, oneshot};
use tokio::task::JoinHandle;
use tokio_util::sync::CancellationToken;

use roomtour_core::limits;

use super::ParamError;
use crate::detections::{DetectionMerger, LabelFilter, MergedDetection};
use crate::mission::{
    DirtLedger, DirtSpot, DirtStatus, Marker, MarkerList, MissionEvent, RoomLabels,
};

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
    pub(crate) fn check(&self) -> Result<(), ParamError> {
        ParamError::in_range(
            "dirt_merge_m",
            self.dirt_merge_m,
            &limits::MISSION_DISTANCE_M,
        )?;
        ParamError::in_range(
            "marker_merge_m",
            self.marker_merge_m,
            &limits::MISSION_DISTANCE_M,
        )?;
        if self.dirt_label.is_empty() {
            return Err(ParamError::new("dirt_label", "must not be empty"));
        }
        Ok(())
    }
}

/// What one detection session collected.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Collected {
    /// Dirt detections, merged within the session (map frame).
    pub dirt: Vec<MergedDetection>,
    /// Marker detections, merged within the session by label (map frame).
    pub markers: Vec<MergedDetection>,
    /// Detections received.
    pub received: u64,
    /// Detections lost because the collector fell behind the detector's channel.
    pub lost: u64,
    /// Detections with a label that is neither dirt nor a marker, or with a pose that is not
    /// finite in the map frame.
    pub ignored: u64,
}

impl Collected {
    /// The session's dirt as a ledger (every spot unprocessed), tagged with rooms by `labels`.
    pub fn dirt_ledger(&self, labels: Option<&RoomLabels>) -> DirtLedger {
        let spots = self
            .dirt
            .iter()
            .zip(1..)
            .map(|(m, id)| {
                let (x, y) = (m.pose.translation.x, m.pose.translation.y);
                DirtSpot {
                    id,
                    x,
                    y,
                    detections: m.count,
                    room: labels.map(|l| l.at(x, y)).filter(|r| *r != 0),
                    status: DirtStatus::Unprocessed,
                    attempts: 0,
                    verified: false,
                }
            })
            .collect();
        DirtLedger { spots }
    }

    /// The session's markers as a marker list.
    pub fn marker_list(&self) -> MarkerList {
        MarkerList {
            markers: self
                .markers
                .iter()
                .map(|m| Marker {
                    label: m.label.clone(),
                    pose: Pose2D::from_isometry3(&m.pose),
                    detections: m.count,
                })
                .collect(),
        }
    }
}

struct Running {
    stop: CancellationToken,
    task: JoinHandle<Collected>,
    /// Asks the collector for what it gathered so far (it starts afresh).
    checkpoints: mpsc::Sender<oneshot::Sender<Collected>>,
    params: DetectionOnParams,
    /// What an earlier collector gathered before it was cancelled (not yet merged by a
    /// `DetectionOff`).
    carried: Collected,
}

impl Collected {
    /// Appends what `other` collected (merging into the ledgers happens in `DetectionOff`).
    fn extend(&mut self, other: Collected) {
        self.dirt.extend(other.dirt);
        self.markers.extend(other.markers);
        self.received += other.received;
        self.lost += other.lost;
        self.ignored += other.ignored;
    }
}

/// The detection session of a mission: at most one collector runs at a time.
#[derive(Default)]
pub struct DetectionSession {
    running: Mutex<Option<Running>>,
    /// Finds not yet announced on the event stream (the collector has no event handle; the
    /// running behaviours announce them).
    announcements: Arc<Mutex<Vec<MissionEvent>>>,
    /// The room labels, once map analysis has run, to tag dirt with the room it lies in.
    labels: Mutex<Option<RoomLabels>>,
}

impl DetectionSession {
    /// Whether a collector is running (started by `DetectionOn`, not yet stopped by
    /// `DetectionOff` nor ended by the preemption of the machine around `DetectionOn`).
    pub fn is_running(&self) -> bool {
        lock(&self.running)
            .as_ref()
            .is_some_and(|r| !r.task.is_finished())
    }

    /// Lets `DetectionOff` tag dirt with the room it lies in.
    pub fn set_labels(&self, labels: RoomLabels) {
        *lock(&self.labels) = Some(labels);
    }

    pub(crate) fn labels(&self) -> Option<RoomLabels> {
        lock(&self.labels).clone()
    }

    /// Takes the finds not yet announced.
    pub fn take_announcements(&self) -> Vec<MissionEvent> {
        std::mem::take(&mut *lock(&self.announcements))
    }

    /// Starts a collector on `rx`; `cancel` also ends it. Does nothing when one runs already.
    /// What an ended, unmerged collector gathered is carried over to the new one.
    pub(crate) async fn start(
        &self,
        rx: broadcast::Receiver<Detection>,
        progress: ReadProgress,
        params: DetectionOnParams,
        cancel: CancellationToken,
    ) {
        let ended = {
            let mut running = lock(&self.running);
            if running.as_ref().is_some_and(|r| !r.task.is_finished()) {
                return;
            }
            running.take()
        };
        let mut carried = Collected::default();
        if let Some(old) = ended {
            carried.extend(old.carried);
            // A collector that panicked leaves nothing to carry.
            carried.extend(old.task.await.unwrap_or_default());
        }
        let (checkpoints, requests) = mpsc::channel(1);
        let task = tokio::spawn(collect(
            rx,
            progress,
            cancel.clone(),
            requests,
            params.clone(),
            Arc::clone(&self.announcements),
        ));
        *lock(&self.running) = Some(Running {
            stop: cancel,
            task,
            checkpoints,
            params,
            carried,
        });
    }

    /// Takes what the running collector gathered so far (it goes on collecting afresh), with
    /// the parameters it runs with; `None` when no collector runs.
    pub(crate) async fn checkpoint(&self) -> Option<(Collected, DetectionOnParams)> {
        let (sender, params, mut all) = {
            let mut running = lock(&self.running);
            let r = running.as_mut().filter(|r| !r.task.is_finished())?;
            (
                r.checkpoints.clone(),
                r.params.clone(),
                std::mem::take(&mut r.carried),
            )
        };
        let (reply, answer) = oneshot::channel();
        if sender.send(reply).await.is_ok()
            && let Ok(c) = answer.await
        {
            all.extend(c);
        }
        Some((all, params))
    }

    /// Stops the collector and returns what it collected with the parameters it ran with;
    /// `None` when none was started.
    pub(crate) async fn stop(&self) -> Option<Result<(Collected, DetectionOnParams), StateError>> {
        let running = lock(&self.running).take()?;
        running.stop.cancel();
        let mut all = running.carried;
        Some(match running.task.await {
            Ok(c) => {
                all.extend(c);
                Ok((all, running.params))
            }
            Err(e) => Err(StateError::failed(format!(
                "detection collector failed: {e}"
            ))),
        })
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

/// The merger of one label filter, announcing every new object.
struct Gatherer {
    merger: DetectionMerger,
}

impl Gatherer {
    fn new(filter: LabelFilter, merge_m: f64) -> Option<Self> {
        DetectionMerger::new(filter, merge_m)
            .ok()
            .map(|merger| Self { merger })
    }

    /// Adds `d`; `Some(Ok(index))` when it is the first detection of a new object,
    /// `Some(Err(()))` when its pose is unusable, `None` otherwise.
    fn add(&mut self, d: &Detection) -> Option<Result<usize, ()>> {
        match self.merger.add(d) {
            Ok(Some(i)) if self.merger.merged()[i].count == 1 => Some(Ok(i)),
            Ok(_) => None,
            Err(_) => Some(Err(())),
        }
    }
}

async fn collect(
    mut rx: broadcast::Receiver<Detection>,
    progress: ReadProgress,
    stop: CancellationToken,
    mut checkpoints: mpsc::Receiver<oneshot::Sender<Collected>>,
    params: DetectionOnParams,
    announcements: Arc<Mutex<Vec<MissionEvent>>>,
) -> Collected {
    // Both distances were checked when the behaviour was built, so the mergers exist.
    let Some(mut g) = Gatherers::new(&params) else {
        return Collected::default();
    };
    let mut c = Collected::default();
    loop {
        tokio::select! {
            biased;
            r = rx.recv() => match r {
                Ok(d) => {
                    g.take(d, &mut c, &params, &announcements);
                    progress.advance(1);
                }
                Err(broadcast::error::RecvError::Lagged(n)) => {
                    c.lost += n;
                    progress.advance(n);
                }
                Err(broadcast::error::RecvError::Closed) => break,
            },
            Some(reply) = checkpoints.recv() => {
                g.drain(&mut rx, &progress, &mut c, &params, &announcements);
                let Some(fresh) = Gatherers::new(&params) else { break };
                let done = std::mem::replace(&mut g, fresh);
                let _ = reply.send(done.finish(std::mem::take(&mut c)));
            }
            _ = stop.cancelled() => {
                g.drain(&mut rx, &progress, &mut c, &params, &announcements);
                break;
            }
        }
    }
    g.finish(c)
}

/// The dirt and marker mergers of one collector.
struct Gatherers {
    dirt: Gatherer,
    markers: Gatherer,
}

impl Gatherers {
    fn new(params: &DetectionOnParams) -> Option<Self> {
        Some(Self {
            dirt: Gatherer::new(
                LabelFilter::Exact(vec![params.dirt_label.clone()]),
                params.dirt_merge_m,
            )?,
            markers: Gatherer::new(
                LabelFilter::Prefix(params.marker_prefix.clone()),
                params.marker_merge_m,
            )?,
        })
    }

    /// Merges `d`, announcing a new object.
    fn take(
        &mut self,
        d: Detection,
        c: &mut Collected,
        params: &DetectionOnParams,
        announcements: &Mutex<Vec<MissionEvent>>,
    ) {
        c.received += 1;
        let (gatherer, is_dirt) = if d.label == params.dirt_label {
            (&mut self.dirt, true)
        } else if d.label.starts_with(&params.marker_prefix) {
            (&mut self.markers, false)
        } else {
            c.ignored += 1;
            return;
        };
        match gatherer.add(&d) {
            Some(Ok(i)) => {
                let m = &gatherer.merger.merged()[i];
                let event = if is_dirt {
                    MissionEvent::DirtFound {
                        id: i as u32 + 1,
                        x: m.pose.translation.x,
                        y: m.pose.translation.y,
                    }
                } else {
                    MissionEvent::MarkerFound {
                        label: m.label.clone(),
                        pose: Pose2D::from_isometry3(&m.pose),
                    }
                };
                lock(announcements).push(event);
            }
            Some(Err(())) => c.ignored += 1,
            None => {}
        }
    }

    /// Takes everything already in the channel.
    fn drain(
        &mut self,
        rx: &mut broadcast::Receiver<Detection>,
        progress: &ReadProgress,
        c: &mut Collected,
        params: &DetectionOnParams,
        announcements: &Mutex<Vec<MissionEvent>>,
    ) {
        loop {
            match rx.try_recv() {
                Ok(d) => {
                    self.take(d, c, params, announcements);
                    progress.advance(1);
                }
                Err(broadcast::error::TryRecvError::Lagged(n)) => {
                    c.lost += n;
                    progress.advance(n);
                }
                Err(_) => break,
            }
        }
    }

    fn finish(self, mut c: Collected) -> Collected {
        c.dirt = self.dirt.merger.into_merged();
        c.markers = self.markers.merger.into_merged();
        c
    }
}
