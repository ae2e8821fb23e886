//! A detector that tests feed with detections.

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard, PoisonError};

use async_trait::async_trait;
use roomtour_core::robot::{Detection, Detector, RobotError};
use tokio::sync::broadcast;

/// Detections a receiver may fall behind by before it starts losing them.
const CHANNEL_CAPACITY: usize = 1024;

#[derive(Debug, Default)]
struct DetectorState {
    enabled: bool,
    toggles: Vec<bool>,
    failures: VecDeque<RobotError>,
}

/// A detector whose detections come from [`MockDetector::emit`]; it records every switch.
#[derive(Debug)]
pub struct MockDetector {
    state: Mutex<DetectorState>,
    tx: broadcast::Sender<Detection>,
}

impl Default for MockDetector {
    fn default() -> Self {
        Self::new()
    }
}

impl MockDetector {
    /// A detector, switched off.
    pub fn new() -> Self {
        Self {
            state: Mutex::new(DetectorState::default()),
            tx: broadcast::channel(CHANNEL_CAPACITY).0,
        }
    }

    fn lock(&self) -> MutexGuard<'_, DetectorState> {
        // The state stays consistent even if a test panicked while holding the lock.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Sends `detection` to the subscribers if detection is on; returns whether it was sent.
    pub fn emit(&self, detection: Detection) -> bool {
        if !self.lock().enabled {
            return false;
        }
        let _ = self.tx.send(detection);
        true
    }

    /// Whether detection is on.
    pub fn is_enabled(&self) -> bool {
        self.lock().enabled
    }

    /// Every successful `set_enabled` call, in order.
    pub fn toggles(&self) -> Vec<bool> {
        self.lock().toggles.clone()
    }

    /// The next `set_enabled` call fails with `error` (queued, used once).
    pub fn fail_next_toggle(&self, error: RobotError) {
        self.lock().failures.push_back(error);
    }
}

#[async_trait]
impl Detector for MockDetector {
    async fn set_enabled(&self, on: bool) -> Result<(), RobotError> {
        let mut state = self.lock();
        if let Some(error) = state.failures.pop_front() {
            return Err(error);
        }
        state.enabled = on;
        state.toggles.push(on);
        Ok(())
    }

    fn subscribe(&self) -> broadcast::Receiver<Detection> {
        self.tx.subscribe()
    }
}
