//! A detector that tests feed with detections.

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard, PoisonError};

use async_trait::async_trait;
use roomtour_robot::{Detection, Detector, RobotError};
use tokio::sync::broadcast;

/// Detections a receiver may fall behind by before it starts losing them.
const CHANNEL_CAPACITY: usize = 1024;

/// A toggle rule: given the requested state and the 0-based switch count, the error, if any.
type ToggleRule = Box<dyn Fn(bool, usize) -> Option<RobotError> + Send + Sync>;

#[derive(Default)]
struct DetectorState {
    enabled: bool,
    toggles: Vec<bool>,
    failures: VecDeque<RobotError>,
    rules: Vec<ToggleRule>,
    /// `set_enabled` calls so far, failed ones included.
    calls: usize,
}

impl std::fmt::Debug for DetectorState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DetectorState")
            .field("enabled", &self.enabled)
            .field("toggles", &self.toggles)
            .field("calls", &self.calls)
            .finish_non_exhaustive()
    }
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

    /// A rule for every `set_enabled(on)` call: given `on` and the 0-based index of the call
    /// (failed calls count), the error to fail with, or `None`. Queued failures come first.
    pub fn on_toggle(
        &self,
        rule: impl Fn(bool, usize) -> Option<RobotError> + Send + Sync + 'static,
    ) {
        self.lock().rules.push(Box::new(rule));
    }
}

#[async_trait]
impl Detector for MockDetector {
    async fn set_enabled(&self, on: bool) -> Result<(), RobotError> {
        let mut state = self.lock();
        let index = state.calls;
        state.calls += 1;
        if let Some(error) = state.failures.pop_front() {
            return Err(error);
        }
        if let Some(error) = state.rules.iter().find_map(|rule| rule(on, index)) {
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
