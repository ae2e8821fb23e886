//! Settings of the ROS 2 adapter: node identity, DDS domain, names of the robot's endpoints
//! (Nav2's and roomtour's own actions), frames and the deadlines that turn a silent peer into a
//! typed error.

use std::time::Duration;

use nalgebra::Isometry3;
pub use ros2_client::ServiceMapping;

/// Everything the ROS 2 adapter needs to know about the robot's ROS graph.
#[derive(Debug, Clone)]
pub struct Ros2Config {
    /// Node name of the adapter (`roomtour`).
    pub node_name: String,
    /// Node namespace (`/`); relative names in [`Topics`] resolve inside it, like in Nav2.
    pub namespace: String,
    /// DDS domain id (0). ros2-client does not read `ROS_DOMAIN_ID`; set it here.
    pub domain_id: u16,
    /// How services are mapped onto DDS topics: `Enhanced` for rmw_fastrtps (ROS 2's default
    /// RMW), `Cyclone` for rmw_cyclonedds.
    pub service_mapping: ServiceMapping,
    /// The global frame of goals and the map (`map`).
    pub map_frame: String,
    /// The robot's base frame (`base_link`); detections in it are placed through tf, or with
    /// the AMCL pose when tf does not know the frame.
    pub base_frame: String,
    /// Fixed mounts of sensor frames on the base, for robots that do not publish them on tf:
    /// detections in such a frame (unknown to tf) are placed with the AMCL pose and this offset.
    pub sensor_frames: Vec<SensorFrame>,
    /// How many seconds of `/tf` history the tf buffer keeps per moving frame
    /// ([`DEFAULT_WINDOW_S`](super::tf::DEFAULT_WINDOW_S), as tf2).
    pub tf_window_s: f64,
    /// Take the robot's pose from tf (`map_frame ← base_frame`, the latest transforms) instead
    /// of `amcl_pose`, which is then not subscribed (false).
    pub pose_from_tf: bool,
    /// Behaviour tree for `NavigateToPose` goals; empty uses the server's default.
    pub behavior_tree: String,
    /// Radius of every `Clean` goal, metres; 0 (the default) lets the cleaner use its own.
    pub clean_radius_m: f64,
    /// Serve missions: create the `RunMission` action server ([`Topics::run_mission`]) on the
    /// node (false; `roomtour serve` sets it).
    pub serve_missions: bool,
    /// Topic and action names.
    pub topics: Topics,
    /// One `geometry_msgs/PoseArray` topic per detection label.
    pub detections: Vec<DetectionTopic>,
    /// Nav2 costmap topics (`nav_msgs/OccupancyGrid`) whose lethal and inscribed cells become
    /// live obstacles of the inflated map; each one's updates come on `TOPIC_updates`
    /// (`map_msgs/OccupancyGridUpdate`). Default: [`DEFAULT_COSTMAP`].
    pub costmaps: Vec<String>,
    /// Which costmap values block (see [`CostThresholds`]).
    pub cost_thresholds: CostThresholds,
    /// How long to wait for peers.
    pub deadlines: Deadlines,
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            node_name: "roomtour".into(),
            namespace: "/".into(),
            domain_id: 0,
            service_mapping: ServiceMapping::Enhanced,
            map_frame: "map".into(),
            base_frame: "base_link".into(),
            sensor_frames: Vec::new(),
            tf_window_s: super::tf::DEFAULT_WINDOW_S,
            pose_from_tf: false,
            behavior_tree: String::new(),
            clean_radius_m: 0.0,
            serve_missions: false,
            topics: Topics::default(),
            detections: Vec::new(),
            costmaps: vec![DEFAULT_COSTMAP.into()],
            cost_thresholds: CostThresholds::default(),
            deadlines: Deadlines::default(),
        }
    }
}

/// Names of the ROS endpoints; relative names resolve in [`Ros2Config::namespace`].
#[derive(Debug, Clone, PartialEq)]
pub struct Topics {
    /// The `nav2_msgs/action/NavigateToPose` action (`navigate_to_pose`).
    pub navigate_to_pose: String,
    /// The `roomtour_interfaces/action/ChangeTool` action (`change_tool`).
    pub change_tool: String,
    /// The `roomtour_interfaces/action/Clean` action (`clean`).
    pub clean: String,
    /// The `roomtour_interfaces/action/RunMission` action roomtour serves, with
    /// [`Ros2Config::serve_missions`] (`roomtour/run_mission`).
    pub run_mission: String,
    /// The static map, `nav_msgs/OccupancyGrid` (`map`).
    pub map: String,
    /// The localised pose, `geometry_msgs/PoseWithCovarianceStamped` (`amcl_pose`).
    pub amcl_pose: String,
    /// roomtour's mission status, `std_msgs/String` holding JSON (`roomtour/status`).
    pub status: String,
    /// Moving transforms, `tf2_msgs/TFMessage` (`/tf`, absolute like tf2's default).
    pub tf: String,
    /// Fixed transforms, `tf2_msgs/TFMessage` (`/tf_static`).
    pub tf_static: String,
    /// The inflated map on request, `nav_msgs/srv/GetMap` (`roomtour/get_inflated_map`).
    pub get_inflated_map: String,
    /// Free-or-not of points, `roomtour_interfaces/srv/CheckPoints` (`roomtour/check_points`).
    pub check_points: String,
    /// The inflated map, published on change, `nav_msgs/OccupancyGrid`
    /// (`roomtour/inflated_map`).
    pub inflated_map: String,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            navigate_to_pose: "navigate_to_pose".into(),
            change_tool: "change_tool".into(),
            clean: "clean".into(),
            run_mission: "roomtour/run_mission".into(),
            map: "map".into(),
            amcl_pose: "amcl_pose".into(),
            status: "roomtour/status".into(),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
            get_inflated_map: "roomtour/get_inflated_map".into(),
            check_points: "roomtour/check_points".into(),
            inflated_map: "roomtour/inflated_map".into(),
        }
    }
}

/// The costmap subscribed when none is configured: Nav2's global costmap.
pub const DEFAULT_COSTMAP: &str = "global_costmap/costmap";

/// The costmap values (as Nav2 publishes them in a `nav_msgs/OccupancyGrid`: its costs 0..=254
/// scaled to 0..=100, lethal 254 → 100, inscribed 253 → 99, unknown 255 → -1) that block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CostThresholds {
    /// From this value on a cell holds an obstacle, inflated by the robot radius (100).
    pub lethal: i8,
    /// From this value on (below `lethal`) the robot's centre may not be in the cell; Nav2 has
    /// inflated it already, so it blocks as it is (99).
    pub inscribed: i8,
}

impl CostThresholds {
    /// Nav2's `LETHAL_OBSTACLE` (254) as published in an occupancy grid.
    pub const NAV2_LETHAL: i8 = 100;
    /// Nav2's `INSCRIBED_INFLATED_OBSTACLE` (253) as published in an occupancy grid.
    pub const NAV2_INSCRIBED: i8 = 99;
}

impl Default for CostThresholds {
    fn default() -> Self {
        Self {
            lethal: Self::NAV2_LETHAL,
            inscribed: Self::NAV2_INSCRIBED,
        }
    }
}

/// A detection topic: every pose of each `geometry_msgs/PoseArray` on `topic` is one detection
/// labelled `label`, in the message header's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionTopic {
    /// Label of the detections (`dirt`, `marker/7`, …).
    pub label: String,
    /// The PoseArray topic (e.g. `roomtour/detections/dirt`).
    pub topic: String,
}

impl DetectionTopic {
    /// A label and its topic.
    pub fn new(label: impl Into<String>, topic: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            topic: topic.into(),
        }
    }
}

/// A sensor frame rigidly mounted on the robot's base.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorFrame {
    /// The frame id detections carry in their header (e.g. `camera`).
    pub frame_id: String,
    /// The sensor's pose in the base frame (base ← sensor).
    pub base_from_sensor: Isometry3<f64>,
}

/// Deadlines that bound every wait on a peer.
#[derive(Debug, Clone, PartialEq)]
pub struct Deadlines {
    /// Wait for an action server (`navigate_to_pose`, `change_tool`, `clean`) to be discovered
    /// before a goal (10 s).
    pub discovery: Duration,
    /// Wait for the server's answer to a goal or cancel request (5 s).
    pub response: Duration,
    /// A running goal whose server sends neither feedback nor status for this long is given up
    /// as lost ([`NavError::ServerLost`](roomtour_robot::NavError::ServerLost) and the
    /// tool changer's and cleaner's `ServerLost`) (5 s). Nav2 publishes feedback on every
    /// behaviour-tree tick, many times a second; a tool changer or cleaner must publish
    /// feedback at least this often.
    pub server_silence: Duration,
    /// After a cancel request, wait this long for the server to confirm the end (5 s).
    pub cancel: Duration,
    /// Wait for the first map (10 s).
    pub map: Duration,
    /// Wait for the first pose (5 s).
    pub pose: Duration,
    /// A costmap silent for this long (none yet, or none since the last) is reported once;
    /// nothing ever waits for one (30 s).
    pub costmap_silence: Duration,
}

impl Default for Deadlines {
    fn default() -> Self {
        Self {
            discovery: Duration::from_secs(10),
            response: Duration::from_secs(5),
            server_silence: Duration::from_secs(5),
            cancel: Duration::from_secs(5),
            map: Duration::from_secs(10),
            pose: Duration::from_secs(5),
            costmap_silence: Duration::from_secs(30),
        }
    }
}
