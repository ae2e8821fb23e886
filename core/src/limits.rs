//! The one validation layer for numeric inputs: every number a user gives (world file fields,
//! map YAML fields, command-line options, mission parameters) has a physically sensible
//! [`Range`], defined once here and checked at load. The ranges keep the work a value causes
//! bounded (a `step_m` of 1e-9 would take billions of steps, a camera range of 1e9 m
//! gigabytes of rays) while leaving every real robot and building well inside.

use thiserror::Error;

/// An inclusive range of accepted values with its unit, for messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// The unit, e.g. "m" or "m/s" (empty for plain numbers).
    pub unit: &'static str,
}

/// A value outside its [`Range`] (or not a number).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{} is outside {range}", show(*value))]
pub struct RangeError {
    /// The rejected value.
    pub value: f64,
    /// The range it had to be in.
    pub range: Range,
}

/// A number for a message: plain when it reads well, else in exponent form (`1e-300`, not
/// three hundred zeros).
pub fn show(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the accepted range [{}, {}]",
            show(self.min),
            show(self.max)
        )?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

impl Range {
    /// The range `[min, max]` in `unit`.
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Self { min, max, unit }
    }

    /// Whether `value` is a number inside the range (NaN never is).
    pub fn contains(&self, value: f64) -> bool {
        value >= self.min && value <= self.max
    }

    /// `value` if it is inside the range.
    pub fn check(&self, value: f64) -> Result<f64, RangeError> {
        if self.contains(value) {
            Ok(value)
        } else {
            Err(RangeError {
                value,
                range: *self,
            })
        }
    }
}

/// A map-frame coordinate (positions of the map origin, start, dirt, markers, wagon, blocked
/// areas, mission poses): ±100 km.
pub const COORDINATE_M: Range = Range::new(-100_000.0, 100_000.0, "m");
/// A heading or turn, rad (a few turns either way).
pub const ANGLE_RAD: Range = Range::new(-100.0, 100.0, "rad");
/// Metres per map cell: 1 mm to 1 m.
pub const RESOLUTION_M: Range = Range::new(0.001, 1.0, "m per cell");
/// A probability.
pub const PROBABILITY: Range = Range::new(0.0, 1.0, "");
/// A radius or size of the robot or a tool: 1 cm to 5 m.
pub const ROBOT_SIZE_M: Range = Range::new(0.01, 5.0, "m");
/// A reach or distance tolerance of the robot: 0 to 20 m.
pub const REACH_M: Range = Range::new(0.0, 20.0, "m");
/// A driving speed: 1 cm/s to 10 m/s.
pub const LINEAR_SPEED_M_S: Range = Range::new(0.01, 10.0, "m/s");
/// A turning speed: 0.01 to 20 rad/s.
pub const ANGULAR_SPEED_RAD_S: Range = Range::new(0.01, 20.0, "rad/s");
/// The longest straight move of one simulation step: 1 cm to 5 m.
pub const STEP_M: Range = Range::new(0.01, 5.0, "m");
/// The largest turn of one simulation step: 0.01 rad to half a turn.
pub const STEP_RAD: Range = Range::new(0.01, std::f64::consts::PI, "rad");
/// How long an action of the robot takes (tool change, cleaning): up to an hour.
pub const ACTION_S: Range = Range::new(0.0, 3600.0, "s");
/// A moment of simulated time (blocked areas): up to 10^7 s (116 days).
pub const SIM_TIME_S: Range = Range::new(0.0, 1.0e7, "s");
/// How far the camera sees: 5 cm to 20 m (the cells it covers are also limited by
/// [`MAX_CAMERA_RANGE_CELLS`]).
pub const CAMERA_RANGE_M: Range = Range::new(0.05, 20.0, "m");
/// The camera's horizontal field of view.
pub const FOV_DEG: Range = Range::new(0.1, 360.0, "degrees");
/// The camera's height, or a marker's, above the floor.
pub const HEIGHT_M: Range = Range::new(-10.0, 10.0, "m");
/// Where the camera sits on the robot (base_link), either axis.
pub const MOUNT_M: Range = Range::new(-5.0, 5.0, "m");
/// Standard deviation of the camera's position noise.
pub const NOISE_M: Range = Range::new(0.0, 1.0, "m");
/// Camera frames per simulated second.
pub const FRAME_RATE_HZ: Range = Range::new(0.01, 100.0, "Hz");
/// The radius of a dirt spot.
pub const DIRT_RADIUS_M: Range = Range::new(0.001, 10.0, "m");
/// `--speed K`: simulated seconds per wall second (10^-3 to 10^6 × real time).
pub const SPEED_FACTOR: Range = Range::new(1.0e-3, 1.0e6, "× real time");
/// A distance a mission behaviour works with (spacing, clearance, merge or match radius,
/// approach and look distance): 1 cm to 50 m.
pub const MISSION_DISTANCE_M: Range = Range::new(0.01, 50.0, "m");
/// An area a mission behaviour works with (e.g. the smallest patch worth a pose): 0 to
/// 10,000 m².
pub const MISSION_AREA_M2: Range = Range::new(0.0, 10_000.0, "m²");
/// A clearance a mission behaviour keeps from obstacles: 0 to 10 m.
pub const CLEARANCE_M: Range = Range::new(0.0, 10.0, "m");

/// The spacing of a grid of poses (`InspectRoom`'s `step_m`): 0.1 to 50 m (finer than
/// 0.1 m would plan a pose on nearly every cell).
pub const POSE_GRID_STEP_M: Range = Range::new(0.1, MISSION_DISTANCE_M.max, "m");

/// Most cells of a map a mission runs on (`roomtour run`, the simulator): checked from the
/// image header before anything is allocated. The largest real building map used in
/// testing has 4.74 million cells (2050 × 2314 at 0.05 m); the scale benchmark's building of
/// ten times its floor area has 12.6 million; the memory a mission takes per cell is
/// measured in the README's "Limits and guarantees".
pub const MAX_MISSION_CELLS: u64 = 14_000_000;

/// Most rooms one map's segmentation may hold: the room label grid stores a `u16` per cell
/// (0 is "no room"), half the memory of a `u32` on the largest maps. A building of ten times
/// office_g's floor has about 1300 rooms.
pub const MAX_ROOMS: u32 = u16::MAX as u32;

/// Most map cells the simulated camera's range may span (range_m / resolution): bounds the
/// rays it precomputes (about 2π·1.25·N rays of N cells, 8 bytes each: 10 MB at 400).
pub const MAX_CAMERA_RANGE_CELLS: f64 = 400.0;

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn ranges_refuse_nan_infinities_and_values_outside() {
        assert_eq!(STEP_M.check(0.25).unwrap(), 0.25);
        for bad in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-9,
            1e300,
            -1.0,
        ] {
            assert!(STEP_M.check(bad).is_err(), "{bad}");
        }
        let e = LINEAR_SPEED_M_S.check(1e-300).unwrap_err();
        assert_eq!(
            e.to_string(),
            "1e-300 is outside the accepted range [0.01, 10] m/s"
        );
        assert!(PROBABILITY.contains(0.0) && PROBABILITY.contains(1.0));
        assert!(!PROBABILITY.contains(2.0));
    }
}
