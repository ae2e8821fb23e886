//! The simulated camera as a [`Detector`]: while on, every simulation step (each move of the
//! robot, and every camera period while it stands still working) takes a frame and its
//! detections go to the subscribers. Frames happen only as simulated time passes, so switching
//! on and off again without any action in between sees nothing. A paced reader
//! ([`Detector::subscribe_paced`]) is waited for at full speed, so it loses nothing.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_robot::{Detection, Detector, ReadProgress, RobotError};
use tokio::sync::broadcast;

use super::Shared;

/// Switches the simulated camera and streams its detections.
pub struct SimDetector {
    shared: Arc<Shared>,
}

impl SimDetector {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }
}

#[async_trait]
impl Detector for SimDetector {
    async fn set_enabled(&self, on: bool) -> Result<(), RobotError> {
        self.shared.lock().detector_on = on;
        Ok(())
    }

    fn subscribe(&self) -> broadcast::Receiver<Detection> {
        self.shared.detections.subscribe()
    }

    /// At full speed the simulation waits for this reader after every frame (see
    /// `Shared::publish`): it never falls behind, whatever the threads do.
    fn subscribe_paced(&self) -> (broadcast::Receiver<Detection>, ReadProgress) {
        self.shared.subscribe_paced()
    }
}
