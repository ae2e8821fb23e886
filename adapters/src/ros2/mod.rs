//! The ROS 2 adapter (cargo feature `ros2`): Nav2 navigation, tool changing and cleaning, map,
//! localisation and detections over DDS with
//! [ros2-client](https://crates.io/crates/ros2-client), no ROS installation needed.
//!
//! | part | ROS endpoint (relative to the namespace) | type | QoS |
//! | --- | --- | --- | --- |
//! | [`Ros2Navigator`] | action `navigate_to_pose` | `nav2_msgs/action/NavigateToPose` (Jazzy/Kilted) | rclcpp action defaults ([`qos::action_client`]) |
//! | [`Ros2ToolChanger`] | action `change_tool` | `roomtour_interfaces/action/ChangeTool` | rclcpp action defaults |
//! | [`Ros2Cleaner`] | action `clean` | `roomtour_interfaces/action/Clean` | rclcpp action defaults |
//! | [`Ros2MapSource`] | `map` | `nav_msgs/OccupancyGrid` | reliable, transient local |
//! | [`Ros2PoseSource`] | `amcl_pose` (or tf's `map ← base_link`, [`Ros2Config::pose_from_tf`]) | `geometry_msgs/PoseWithCovarianceStamped` | reliable, transient local |
//! | [`Ros2Detector`] | one topic per label | `geometry_msgs/PoseArray` | best effort, volatile |
//! | [`tf::TfBuffer`] (placing detections) | `/tf` | `tf2_msgs/TFMessage` | reliable, volatile, depth 100 ([`qos::tf`]) |
//! | [`tf::TfBuffer`] | `/tf_static` | `tf2_msgs/TFMessage` | reliable, transient local ([`qos::tf_static`]) |
//! | [`StatusPublisher`] | `roomtour/status` | `std_msgs/String` (JSON) | reliable, transient local |
//! | [`MissionServer`] (with [`Ros2Config::serve_missions`]) | action server `roomtour/run_mission` | `roomtour_interfaces/action/RunMission` | rclcpp action defaults ([`qos::action_server`]) |
//! | [`MissionClient`] (`roomtour fleet`) | action client of each robot's `roomtour/run_mission` | `roomtour_interfaces/action/RunMission` | rclcpp action defaults |
//! | [`Costmaps`] | `global_costmap/costmap` ([`Ros2Config::costmaps`]) | `nav_msgs/OccupancyGrid` | reliable, transient local |
//! | [`Costmaps`] | `global_costmap/costmap_updates` | `map_msgs/OccupancyGridUpdate` | reliable, volatile ([`qos::costmap_updates`]) |
//! | [`inflated_map`] | service `roomtour/get_inflated_map` | `nav_msgs/srv/GetMap` | rmw services default ([`qos::services`]) |
//! | [`inflated_map`] | service `roomtour/check_points` | `roomtour_interfaces/srv/CheckPoints` | rmw services default |
//! | [`inflated_map`] | `roomtour/inflated_map` (published on change, at most 1 Hz) | `nav_msgs/OccupancyGrid` | reliable, transient local |
//!
//! Start with [`Ros2Robot::connect`] and a [`Ros2Config`].

/// `Debug` for a ROS 2 handle: its type and the one field that tells handles apart (the topic
/// or action it talks to, or its labels: `$label`, read from `self.$field`); the node and
/// channels inside are left out.
macro_rules! debug_by_name {
    ($ty:ident, $label:literal => $($field:tt)+) => {
        impl std::fmt::Debug for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($ty))
                    .field($label, &self.$($field)+)
                    .finish_non_exhaustive()
            }
        }
    };
}

mod activity;
mod config;
pub mod costmap;
mod detector;
mod drops;
mod error;
pub mod geometry;
mod goal_client;
pub mod inflated_map;
mod map;
pub mod messages;
mod mission_client;
mod mission_robot;
mod mission_server;
mod navigator;
mod node;
mod pose;
pub mod qos;
mod robot;
mod status;
pub mod tf;
mod tools;

pub use activity::{ActivityBoard, RobotActivity};
pub use config::{
    CostThresholds, DEFAULT_COSTMAP, Deadlines, DetectionTopic, Ros2Config, SensorFrame,
    ServiceMapping, Topics,
};
pub use costmap::Costmaps;
pub use detector::{KnownFrames, Ros2Detector, detections_from_msg};
pub use error::Ros2Error;
pub use map::{FREE_MAX, MAX_MAP_CELLS, OCCUPIED_MIN, Ros2MapSource, grid_from_msg};
pub use mission_client::{MissionClient, MissionEnd, RobotEndpoints};
pub use mission_robot::LostServer;
pub use mission_server::{CancelRequest, GoalEnd, MissionServer, NewGoal, RunningGoal};
pub use navigator::{Ros2Navigator, feedback_from_msg, goal_msg};
pub use node::NodeHandle;
pub use pose::{Ros2PoseSource, StampedPose, pose_from_msg};
pub use robot::{Ros2Robot, resolve_name};
pub use status::StatusPublisher;
pub use tools::{Ros2Cleaner, Ros2ToolChanger};
