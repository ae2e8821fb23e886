//! Perception: detections of labelled things (dirt, fiducial markers) in a sensor frame.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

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
        (self.subscribe(), ReadProgress::new())
    }
}

/// The paced reader's side of [`Detector::subscribe_paced`]: it reports how many detections
/// it has dealt with. Dropping it tells the detector that the reader is gone (it then no
/// longer waits for it).
#[derive(Debug)]
pub struct ReadProgress(Arc<Progress>);

/// The detector's side of a [`ReadProgress`]: how far the reader is, and whether it is gone.
#[derive(Debug, Clone)]
pub struct ProgressWatch(Arc<Progress>);

#[derive(Debug, Default)]
struct Progress {
    done: AtomicU64,
    gone: AtomicBool,
    moved: Notify,
}

impl Default for ReadProgress {
    fn default() -> Self {
        Self::new()
    }
}

impl ReadProgress {
    /// A fresh count (nothing dealt with yet).
    pub fn new() -> Self {
        ReadProgress(Arc::new(Progress::default()))
    }

    /// Records that `n` more detections were dealt with (taken and handled, or lost).
    pub fn advance(&self, n: u64) {
        self.0.done.fetch_add(n, Ordering::SeqCst);
        self.0.moved.notify_waiters();
    }

    /// Detections dealt with so far.
    pub fn done(&self) -> u64 {
        self.0.done.load(Ordering::SeqCst)
    }

    /// The detector's view of this count.
    pub fn watch(&self) -> ProgressWatch {
        ProgressWatch(Arc::clone(&self.0))
    }
}

impl Drop for ReadProgress {
    fn drop(&mut self) {
        self.0.gone.store(true, Ordering::SeqCst);
        self.0.moved.notify_waiters();
    }
}

impl ProgressWatch {
    /// Detections the reader has dealt with so far.
    pub fn done(&self) -> u64 {
        self.0.done.load(Ordering::SeqCst)
    }

    /// Whether the reader dropped its [`ReadProgress`].
    pub fn is_gone(&self) -> bool {
        self.0.gone.load(Ordering::SeqCst)
    }

    /// Waits until the reader has dealt with at least `n` detections, or is gone.
    pub async fn reached(&self, n: u64) {
        loop {
            // Registered before the checks, so an advance in between is not missed.
            let moved = self.0.moved.notified();
            tokio::pin!(moved);
            moved.as_mut().enable();
            if self.is_gone() || self.done() >= n {
                return;
            }
            moved.await;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use std::time::Duration;

    #[tokio::test]
    async fn the_watch_waits_for_the_reader_or_its_going() {
        let progress = ReadProgress::new();
        let watch = progress.watch();
        let waiting = tokio::spawn({
            let watch = watch.clone();
            async move { watch.reached(3).await }
        });
        progress.advance(2);
        tokio::time::sleep(Duration::from_millis(20)).await;
        assert!(!waiting.is_finished(), "2 of 3 is not there yet");
        progress.advance(1);
        tokio::time::timeout(Duration::from_secs(5), waiting)
            .await
            .unwrap()
            .unwrap();
        assert_eq!(watch.done(), 3);
        // A reader that goes away is not waited for.
        let stuck = tokio::spawn({
            let watch = watch.clone();
            async move { watch.reached(100).await }
        });
        tokio::time::sleep(Duration::from_millis(20)).await;
        drop(progress);
        tokio::time::timeout(Duration::from_secs(5), stuck)
            .await
            .unwrap()
            .unwrap();
        assert!(watch.is_gone());
    }
}
