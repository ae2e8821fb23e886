//! A pose in the plane.

use nalgebra::{Isometry2, Isometry3, Translation3, UnitQuaternion, Vector2};
use serde::{Deserialize, Serialize};

/// A position (metres) and heading (radians, counter-clockwise from +x) in a 2D frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2D {
    /// x in metres.
    pub x: f64,
    /// y in metres.
    pub y: f64,
    /// Heading in radians.
    pub yaw: f64,
}

impl Pose2D {
    /// A pose from its parts.
    pub const fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// Euclidean distance between the positions of two poses.
    pub fn distance(&self, other: &Pose2D) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// As a 2D isometry.
    pub fn to_isometry2(&self) -> Isometry2<f64> {
        Isometry2::new(Vector2::new(self.x, self.y), self.yaw)
    }

    /// As a 3D isometry in the z = 0 plane.
    pub fn to_isometry3(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, self.yaw),
        )
    }

    /// The planar part of a 3D isometry (x, y and yaw).
    pub fn from_isometry3(iso: &Isometry3<f64>) -> Self {
        let (_, _, yaw) = iso.rotation.euler_angles();
        Self::new(iso.translation.x, iso.translation.y, yaw)
    }
}
