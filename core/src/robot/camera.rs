//! The robot's camera as the mission sees it: how far and how wide it looks, and where it sits
//! on the robot. The simulator's camera is built from it, and inspection plans with it.

use serde::{Deserialize, Serialize};

use super::Pose2D;

/// A forward-looking camera on the robot (its optical axis horizontal).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraModel {
    /// How far it sees, m.
    pub range_m: f64,
    /// Horizontal field of view, degrees, in (0, 360].
    pub fov_deg: f64,
    /// Its pose on the robot (base_link frame): x, y, yaw.
    pub mount: Pose2D,
    /// Its height above the floor, m.
    pub height_m: f64,
}

impl Default for CameraModel {
    fn default() -> Self {
        Self {
            range_m: 2.5,
            fov_deg: 90.0,
            mount: Pose2D::new(0.15, 0.0, 0.0),
            height_m: 0.4,
        }
    }
}

impl CameraModel {
    /// The field of view in radians.
    pub fn fov_rad(&self) -> f64 {
        self.fov_deg.to_radians()
    }

    /// The camera's pose in the map frame when the robot stands at `robot`.
    pub fn pose_in_map(&self, robot: Pose2D) -> Pose2D {
        let m = self.mount;
        let (s, c) = robot.yaw.sin_cos();
        Pose2D::new(
            robot.x + c * m.x - s * m.y,
            robot.y + s * m.x + c * m.y,
            robot.yaw + m.yaw,
        )
    }

    /// What is wrong with the model: `(field, what was expected)` for every bad field (empty
    /// when it is usable). Field names are relative, e.g. `range_m` or `mount.x`.
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        if !(self.range_m.is_finite() && self.range_m > 0.0) {
            out.push((
                "range_m",
                format!("{} is not a positive number of metres", self.range_m),
            ));
        }
        if !(self.fov_deg > 0.0 && self.fov_deg <= 360.0) {
            out.push((
                "fov_deg",
                format!("{} is not an angle in (0, 360] degrees", self.fov_deg),
            ));
        }
        for (field, v) in [
            ("mount.x", self.mount.x),
            ("mount.y", self.mount.y),
            ("mount.yaw", self.mount.yaw),
            ("height_m", self.height_m),
        ] {
            if !v.is_finite() {
                out.push((field, format!("{v} is not a finite number")));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mount_moves_the_camera_with_the_robot() {
        let cam = CameraModel::default();
        let p = cam.pose_in_map(Pose2D::new(1.0, 2.0, std::f64::consts::FRAC_PI_2));
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 2.15).abs() < 1e-12);
        assert!(cam.problems().is_empty());
        let bad = CameraModel {
            range_m: 0.0,
            fov_deg: 400.0,
            ..cam
        };
        let fields: Vec<&str> = bad.problems().iter().map(|p| p.0).collect();
        assert_eq!(fields, ["range_m", "fov_deg"]);
    }
}
