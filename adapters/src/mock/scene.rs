//! What the mock robot can see and use: objects (dirt spots, markers) that its detector reports
//! when the robot stops within sight of them, dirt that a successful clean removes, and a tool
//! wagon that tool changes need the robot to be at.
//!
//! There is no camera model: an object is "in view" when the robot has just reached a
//! navigation goal within [`MockScene::sight_m`] of it (whatever its heading, through walls).
//! That is enough to script missions; the simulator is the place for realistic perception.

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use roomtour_robot::{Clock, Detection, Pose2D, ToolError};

use super::{MockDetector, Reply};

/// Distance within which the mock robot sees an object, metres (the simulator camera's range).
pub const DEFAULT_SIGHT_M: f64 = 2.5;
/// Distance from a cleaning goal within which a dirt spot is removed, metres (as the simulator).
pub const DEFAULT_CLEAN_RADIUS_M: f64 = 0.3;
/// Distance from the wagon within which tools can be changed, metres (as the simulator).
pub const DEFAULT_WAGON_REACH_M: f64 = 1.0;

/// One thing the mock robot can detect.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Its detection label (`dirt`, `marker/wagon`, …).
    pub label: String,
    /// Where it is, map frame.
    pub pose: Pose2D,
    /// Height above the floor, metres.
    pub z: f64,
    /// Whether a successful clean close to it removes it (dirt).
    pub cleanable: bool,
}

impl SceneObject {
    /// A dirt spot at (`x`, `y`): seen until cleaned.
    pub fn dirt(label: &str, x: f64, y: f64) -> Self {
        Self {
            label: label.to_owned(),
            pose: Pose2D::new(x, y, 0.0),
            z: 0.0,
            cleanable: true,
        }
    }

    /// A marker at `pose`, `z` metres up.
    pub fn marker(label: &str, pose: Pose2D, z: f64) -> Self {
        Self {
            label: label.to_owned(),
            pose,
            z,
            cleanable: false,
        }
    }

    /// The detection of this object, in the map frame, stamped `stamp`.
    pub fn detection(&self, stamp: f64) -> Detection {
        map_detection(&self.label, self.pose, self.z, stamp)
    }
}

/// A detection of `label` at `pose` (`z` up) given directly in the map frame.
pub fn map_detection(label: &str, pose: Pose2D, z: f64, stamp: f64) -> Detection {
    Detection {
        label: label.to_owned(),
        pose: Isometry3::from_parts(
            Translation3::new(pose.x, pose.y, z),
            UnitQuaternion::from_euler_angles(0.0, 0.0, pose.yaw),
        ),
        frame_id: "map".into(),
        stamp,
        to_map: Vec::new(),
    }
}

/// A detection of `label` at `offset` in the robot's frame (`base_link`) while the robot is at
/// `robot`: the chain to the map is the robot's pose.
pub fn robot_detection(
    label: &str,
    offset: Pose2D,
    z: f64,
    robot: Pose2D,
    stamp: f64,
) -> Detection {
    let mut d = map_detection(label, offset, z, stamp);
    d.frame_id = "base_link".into();
    d.to_map = vec![Isometry3::from_parts(
        Translation3::new(robot.x, robot.y, 0.0),
        UnitQuaternion::from_euler_angles(0.0, 0.0, robot.yaw),
    )];
    d
}

/// The tool wagon: where tool changes work, and which tools it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct MockWagon {
    /// Its position, map frame, metres.
    pub x: f64,
    /// Its position, map frame, metres.
    pub y: f64,
    /// The tools it holds (empty: any tool).
    pub tools: Vec<String>,
    /// How close the robot must be to change tools, metres.
    pub reach_m: f64,
}

impl MockWagon {
    /// Why changing to `tool` with the robot at `robot` fails, if it does.
    pub fn refuse(&self, tool: &str, robot: Pose2D) -> Option<ToolError> {
        let distance_m = (robot.x - self.x).hypot(robot.y - self.y);
        if distance_m > self.reach_m {
            Some(ToolError::NotAtWagon { distance_m })
        } else if !self.tools.is_empty() && !self.tools.iter().any(|t| t == tool) {
            Some(ToolError::UnknownTool(tool.to_owned()))
        } else {
            None
        }
    }
}

/// The scene: objects, sight and cleaning distances, and the wagon.
#[derive(Debug)]
pub struct MockScene {
    objects: Mutex<Vec<SceneObject>>,
    /// Distance within which objects are seen, metres.
    pub sight_m: f64,
    /// Distance from a cleaning goal within which dirt is removed, metres.
    pub clean_radius_m: f64,
    /// The tool wagon, if there is one.
    pub wagon: Option<MockWagon>,
}

impl Default for MockScene {
    fn default() -> Self {
        Self::new(Vec::new())
    }
}

impl MockScene {
    /// A scene with `objects`, default distances and no wagon.
    pub fn new(objects: Vec<SceneObject>) -> Self {
        Self {
            objects: Mutex::new(objects),
            sight_m: DEFAULT_SIGHT_M,
            clean_radius_m: DEFAULT_CLEAN_RADIUS_M,
            wagon: None,
        }
    }

    fn lock(&self) -> MutexGuard<'_, Vec<SceneObject>> {
        // The object list stays consistent even if a test panicked while holding the lock.
        self.objects.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The objects still in the scene.
    pub fn objects(&self) -> Vec<SceneObject> {
        self.lock().clone()
    }

    /// The objects within sight of `pose`.
    pub fn visible_from(&self, pose: Pose2D) -> Vec<SceneObject> {
        self.lock()
            .iter()
            .filter(|o| (o.pose.x - pose.x).hypot(o.pose.y - pose.y) <= self.sight_m)
            .cloned()
            .collect()
    }

    /// Removes the cleanable objects within the cleaning radius of `goal`; returns how many.
    pub fn clean_at(&self, goal: Pose2D) -> usize {
        let mut objects = self.lock();
        let before = objects.len();
        objects.retain(|o| {
            !(o.cleanable && (o.pose.x - goal.x).hypot(o.pose.y - goal.y) <= self.clean_radius_m)
        });
        before - objects.len()
    }
}

impl super::MockRobot {
    /// Puts the robot in `scene`: reaching a goal reports every object within sight to the
    /// detector (if it is on), a successful clean removes the dirt it covers, and tool changes
    /// away from the wagon (or for a tool it lacks) fail. Rules scripted on the tool changer
    /// before this call are tried first.
    pub fn with_scene(self, scene: Arc<MockScene>) -> Self {
        self.add_scene(scene);
        self
    }

    /// [`Self::with_scene`] on a robot already shared.
    pub fn add_scene(&self, scene: Arc<MockScene>) {
        let seen = Arc::clone(&scene);
        let detector: Arc<MockDetector> = Arc::clone(&self.detector);
        let clock: Arc<dyn Clock> = self.clock.clone();
        self.navigator.add_on_success(move |_, reached: &Pose2D| {
            let now = clock.now();
            for object in seen.visible_from(*reached) {
                detector.emit(object.detection(now));
            }
        });
        let cleaned = Arc::clone(&scene);
        self.cleaner.add_on_success(move |goal, _| {
            cleaned.clean_at(*goal);
        });
        if let Some(wagon) = scene.wagon.clone() {
            let pose = Arc::clone(&self.pose);
            self.tools.on_call(move |tool, _| {
                let here = pose.current().unwrap_or_default();
                wagon.refuse(tool, here).map(Reply::fail)
            });
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn cleaning_removes_only_nearby_dirt() {
        let scene = MockScene::new(vec![
            SceneObject::dirt("dirt", 1.0, 1.0),
            SceneObject::dirt("dirt", 3.0, 1.0),
            SceneObject::marker("marker/1", Pose2D::new(1.1, 1.0, 0.0), 0.5),
        ]);
        assert_eq!(scene.visible_from(Pose2D::new(0.0, 0.0, 0.0)).len(), 2);
        assert_eq!(scene.clean_at(Pose2D::new(1.1, 1.1, 0.0)), 1);
        let left: Vec<String> = scene.objects().into_iter().map(|o| o.label).collect();
        assert_eq!(left, ["dirt", "marker/1"]);
    }

    #[test]
    fn wagon_needs_reach_and_the_tool() {
        let wagon = MockWagon {
            x: 0.0,
            y: 0.0,
            tools: vec!["vacuum".into()],
            reach_m: 1.0,
        };
        assert!(wagon.refuse("vacuum", Pose2D::new(0.5, 0.0, 0.0)).is_none());
        assert!(matches!(
            wagon.refuse("mop", Pose2D::new(0.5, 0.0, 0.0)),
            Some(ToolError::UnknownTool(_))
        ));
        assert!(matches!(
            wagon.refuse("vacuum", Pose2D::new(3.0, 0.0, 0.0)),
            Some(ToolError::NotAtWagon { .. })
        ));
    }

    #[test]
    fn robot_frame_detections_chain_to_the_map() {
        let d = robot_detection(
            "dirt",
            Pose2D::new(1.0, 0.0, 0.0),
            0.0,
            Pose2D::new(2.0, 3.0, std::f64::consts::FRAC_PI_2),
            0.0,
        );
        let p = d.to_map[0] * d.pose;
        assert!((p.translation.x - 2.0).abs() < 1e-9 && (p.translation.y - 4.0).abs() < 1e-9);
    }
}
