//! Conversions between ROS geometry messages and roomtour's poses.

use nalgebra::{Isometry3, Quaternion as NaQuaternion, Translation3, UnitQuaternion};
use roomtour_robot::Pose2D;

use super::messages::{Header, Point, Pose, PoseStamped, Quaternion};

/// The rotation of a message quaternion, or `None` when it is not a rotation (a non-finite
/// component or a norm far from 1 — e.g. the all-zero quaternion some publishers send).
pub fn rotation_of(q: &Quaternion) -> Option<UnitQuaternion<f64>> {
    let raw = NaQuaternion::new(q.w, q.x, q.y, q.z);
    let norm = raw.norm();
    // Publishers send float32-rounded or slightly denormalised quaternions; anything that far
    // from unit length is not one.
    (norm.is_finite() && (norm - 1.0).abs() < 0.1).then(|| UnitQuaternion::from_quaternion(raw))
}

/// Heading (rotation about z) of a message quaternion, or `None` when it is not a rotation.
pub fn yaw_of(q: &Quaternion) -> Option<f64> {
    rotation_of(q).map(|r| r.euler_angles().2)
}

/// The message quaternion of a heading about z.
pub fn quaternion_of_yaw(yaw: f64) -> Quaternion {
    let half = yaw / 2.0;
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: half.sin(),
        w: half.cos(),
    }
}

/// A pose in `frame` as a `PoseStamped` goal. The stamp is zero, which tf reads as "the latest
/// transform", so a server never waits for a transform at a future time.
pub fn stamped(pose: &Pose2D, frame: &str) -> PoseStamped {
    PoseStamped {
        header: Header {
            stamp: Default::default(),
            frame_id: frame.to_owned(),
        },
        pose: pose_of(pose),
    }
}

/// The planar part of a message pose, or `None` when a coordinate is not finite or the
/// orientation is not a rotation.
pub fn pose2d_of(pose: &Pose) -> Option<Pose2D> {
    let yaw = yaw_of(&pose.orientation)?;
    let p = &pose.position;
    (p.x.is_finite() && p.y.is_finite()).then(|| Pose2D::new(p.x, p.y, yaw))
}

/// A message pose in the z = 0 plane.
pub fn pose_of(pose: &Pose2D) -> Pose {
    Pose {
        position: Point {
            x: pose.x,
            y: pose.y,
            z: 0.0,
        },
        orientation: quaternion_of_yaw(pose.yaw),
    }
}

/// A message pose as an isometry; an orientation that is not a rotation (e.g. all zeros, which
/// detectors of orientation-less things send) counts as the identity. `None` when a coordinate is
/// not finite.
pub fn isometry_of(pose: &Pose) -> Option<Isometry3<f64>> {
    let p = &pose.position;
    if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
        return None;
    }
    let rotation = rotation_of(&pose.orientation).unwrap_or_else(UnitQuaternion::identity);
    Some(Isometry3::from_parts(
        Translation3::new(p.x, p.y, p.z),
        rotation,
    ))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn yaw_round_trips_through_quaternion() {
        for yaw in [-3.0, -1.2, 0.0, 0.4, 1.25, 3.1] {
            let got = yaw_of(&quaternion_of_yaw(yaw)).unwrap();
            assert!((got - yaw).abs() < 1e-9, "{yaw} -> {got}");
        }
    }

    #[test]
    fn degenerate_quaternions_are_not_rotations() {
        let zero = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        assert_eq!(yaw_of(&zero), None);
        let nan = Quaternion {
            w: f64::NAN,
            ..Quaternion::default()
        };
        assert_eq!(yaw_of(&nan), None);
        // ...but a detection with one is still placed, unrotated.
        let iso = isometry_of(&Pose {
            position: Point {
                x: 1.0,
                y: 2.0,
                z: 0.5,
            },
            orientation: zero,
        })
        .unwrap();
        assert_eq!(iso.rotation, UnitQuaternion::identity());
        assert_eq!(iso.translation.vector.z, 0.5);
    }

    #[test]
    fn pose2d_round_trips() {
        let p = Pose2D::new(1.5, -2.0, 0.7);
        let back = pose2d_of(&pose_of(&p)).unwrap();
        assert!((back.x - p.x).abs() < 1e-12 && (back.y - p.y).abs() < 1e-12);
        assert!((back.yaw - p.yaw).abs() < 1e-9);
        let mut bad = pose_of(&p);
        bad.position.x = f64::INFINITY;
        assert_eq!(pose2d_of(&bad), None);
    }
}
