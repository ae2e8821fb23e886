//! The robot's camera as the mission sees it: how far and how wide it looks, and where it sits
//! on the robot. The simulator's camera is built from it, and inspection plans with it.

use serde::{Deserialize, Serialize};
use thiserror::Error;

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
        use roomtour_core::limits::{ANGLE_RAD, CAMERA_RANGE_M, FOV_DEG, HEIGHT_M, MOUNT_M, Range};
        let checks: [(&'static str, f64, &Range); 6] = [
            ("range_m", self.range_m, &CAMERA_RANGE_M),
            ("fov_deg", self.fov_deg, &FOV_DEG),
            ("mount.x", self.mount.x, &MOUNT_M),
            ("mount.y", self.mount.y, &MOUNT_M),
            ("mount.yaw", self.mount.yaw, &ANGLE_RAD),
            ("height_m", self.height_m, &HEIGHT_M),
        ];
        checks
            .into_iter()
            .filter_map(|(field, v, range)| range.check(v).err().map(|e| (field, e.to_string())))
            .collect()
    }
}

/// A camera given as text (`--camera`) that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("camera `{field}`: {message}")]
pub struct CameraSpecError {
    /// The field (e.g. `range_m`, `mount.x`), or the text that is not `FIELD=VALUE`.
    pub field: String,
    /// What was expected.
    pub message: String,
}

impl CameraModel {
    /// The fields [`CameraModel::parse`] takes, in the names [`CameraModel::problems`] uses.
    pub const FIELDS: [&'static str; 6] = [
        "range_m",
        "fov_deg",
        "mount.x",
        "mount.y",
        "mount.yaw",
        "height_m",
    ];

    /// A camera from comma-separated `FIELD=VALUE` pairs, e.g. `range_m=4,fov_deg=70`: the
    /// default model with those fields changed ([`CameraModel::FIELDS`]; `mount.yaw` in
    /// radians). Every value is checked against its range in [`roomtour_core::limits`].
    pub fn parse(spec: &str) -> Result<Self, CameraSpecError> {
        let bad = |field: &str, message: String| CameraSpecError {
            field: field.to_string(),
            message,
        };
        let mut camera = Self::default();
        let mut given: Vec<&str> = Vec::new();
        for pair in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((field, value)) = pair.split_once('=').map(|(f, v)| (f.trim(), v.trim()))
            else {
                return Err(bad(pair, "expected FIELD=VALUE, e.g. range_m=4".into()));
            };
            let v: f64 = value
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| bad(field, format!("{value:?} is not a number")))?;
            let slot = match field {
                "range_m" => &mut camera.range_m,
                "fov_deg" => &mut camera.fov_deg,
                "mount.x" => &mut camera.mount.x,
                "mount.y" => &mut camera.mount.y,
                "mount.yaw" => &mut camera.mount.yaw,
                "height_m" => &mut camera.height_m,
                _ => {
                    return Err(bad(
                        field,
                        format!("unknown field; expected one of {}", Self::FIELDS.join(", ")),
                    ));
                }
            };
            if given.contains(&field) {
                return Err(bad(field, "given twice".into()));
            }
            given.push(field);
            *slot = v;
        }
        match camera.problems().into_iter().next() {
            Some((field, message)) => Err(bad(field, message)),
            None => Ok(camera),
        }
    }

    /// Why the range spans too many cells of a map with cells `resolution` m wide (its rays
    /// are precomputed in cells, [`roomtour_core::limits::MAX_CAMERA_RANGE_CELLS`] at most); `None`
    /// when it does not.
    pub fn range_cells_problem(&self, resolution: f64) -> Option<String> {
        use roomtour_core::limits::{MAX_CAMERA_RANGE_CELLS, show};
        let cells = self.range_m / resolution;
        (cells > MAX_CAMERA_RANGE_CELLS).then(|| {
            format!(
                "{} m is {} cells of this map ({} m per cell), more than the {MAX_CAMERA_RANGE_CELLS} cells the camera may span",
                show(self.range_m),
                show(cells.round()),
                show(resolution)
            )
        })
    }
}

impl std::str::FromStr for CameraModel {
    type Err = CameraSpecError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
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

    #[test]
    fn parses_field_value_pairs_and_names_the_bad_field() {
        let cam = CameraModel::parse("range_m=4, fov_deg=70,mount.x=0.1,mount.yaw=0.5").unwrap();
        assert_eq!((cam.range_m, cam.fov_deg), (4.0, 70.0));
        assert_eq!((cam.mount.x, cam.mount.y, cam.mount.yaw), (0.1, 0.0, 0.5));
        assert_eq!(cam.height_m, CameraModel::default().height_m);
        assert_eq!(CameraModel::parse("").unwrap(), CameraModel::default());
        let field = |spec: &str| CameraModel::parse(spec).unwrap_err().field;
        assert_eq!(field("range_m=30"), "range_m");
        assert_eq!(field("fov_deg=abc"), "fov_deg");
        assert_eq!(field("height_m=NaN"), "height_m");
        assert_eq!(field("zoom=2"), "zoom");
        assert_eq!(field("range_m"), "range_m");
        assert_eq!(field("range_m=3,range_m=4"), "range_m");
        let e = CameraModel::parse("range_m=30").unwrap_err().to_string();
        assert!(e.contains("range_m") && e.contains("20"), "{e}");
        assert!(cam.range_cells_problem(0.05).is_none());
        assert!(
            cam.range_cells_problem(0.005)
                .unwrap()
                .contains("800 cells")
        );
    }
}
