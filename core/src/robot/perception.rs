//! Perception: detections of labelled things (dirt, fiducial markers) in a sensor frame.

use async_trait::async_trait;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};
use tokio::sync::broadcast;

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
}
