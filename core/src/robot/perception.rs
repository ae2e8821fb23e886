//! Perception: detections of labelled things (dirt, fiducial markers) in a sensor frame.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Weak};

use async_trait::async_trait;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};
use tokio::sync::{Notify, broadcast};

use super::RobotError;

/// One detection, as the sensor saw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// What was seen (`"dirt"`, `"marker/7"`, …).
    pub label: String,
    /// The detection's pose in the sensor frame `frame_id`.
    pub pose: Isometry3<f64>,
    /// The frame `pose` is expressed in (e.g. `"camera"`).
    pub frame_id: String,
    /// When it was seen, in the robot clock's seconds.
    pub stamp: f64,
    /// The chain of transforms from the sensor frame to the map frame, innermost first:
    /// e.g. `[map←base_link at stamp, base_link←camera]` composes as `chain[0] * chain[1] * pose`.
    pub to_map: Vec<Isometry3<f64>>,
}

/// A switchable detector with a stream of detections.
#[async_trait]
pub trait Detector: Send + Sync {
    /// Switches detection on or off.
    async fn set_enabled(&self, on: bool) -> Result<(), RobotError>;
    /// A receiver of all detections made from now on while enabled.
    fn subscribe(&self) -> broadcast::Receiver<Detection>;
    /// A receiver like [`Detector::subscribe`] whose reader reports on the returned
    /// [`ReadProgress`] every detection it has dealt with (taken, or lost as lagged). A
    /// detector that can wait for its readers — a simulator running faster than real time —
    /// does not run ahead of such a reader, so it loses nothing and what it sees does not
    /// depend on thread timing. Real sensors cannot wait: by default this is `subscribe` and
    /// the progress is not looked at.
    fn subscribe_paced(&self) -> (broadcast::Receiver<Detection>, ReadProgress) {
        (self.subscribe(), ReadProgress::default())
    }
}

/// How many detections a paced reader has dealt with (see [`Detector::subscribe_paced`]).
/// Clones share the count; the detector waits for it only while the reader holds it.
#[derive(Debug, Clone, Default)]
pub struct ReadProgress(Arc<Progress>);

#[derive(Debug, Default)]
struct Progress {
    done: AtomicU64,
    moved: Notify,
}

impl ReadProgress {
    /// Records that `n` more detections were dealt with (taken and handled, or lost).
    pub fn advance(&self, n: u64) {
        self.0.done.fetch_add(n, Ordering::SeqCst);
        self.0.moved.notify_one();
    }

    /// Detections dealt with so far.
    pub fn done(&self) -> u64 {
        self.0.done.load(Ordering::SeqCst)
    }

    /// Waits until at least `n` detections were dealt with.
    pub async fn reached(&self, n: u64) {
        while self.done() < n {
            self.0.moved.notified().await;
        }
    }

    /// A handle that does not keep the reader alive: it upgrades only while the reader (or
    /// another clone) holds the progress.
    pub fn downgrade(&self) -> WeakReadProgress {
        WeakReadProgress(Arc::downgrade(&self.0))
    }
}

/// A [`ReadProgress`] seen from the detector's side, without keeping the reader alive.
#[derive(Debug, Clone)]
pub struct WeakReadProgress(Weak<Progress>);

impl WeakReadProgress {
    /// The progress, while its reader holds it.
    pub fn upgrade(&self) -> Option<ReadProgress> {
        self.0.upgrade().map(ReadProgress)
    }
}
