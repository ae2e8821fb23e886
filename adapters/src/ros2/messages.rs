//! Hand-written ROS 2 message types, laid out field by field like their `.msg` / `.action`
//! definitions. CDR is positional and not self-describing, so the field order and widths here are
//! the wire format: change them only together with the ROS distro they target (Jazzy/Kilted).

use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// The time in seconds.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `builtin_interfaces/msg/Duration` (same layout as [`Time`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Seconds (may be negative).
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Duration {
    /// The duration in seconds.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The frame the data is expressed in.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Point`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity rotation (as in the `.msg` default `w = 1`).
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Frame and time.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6×6 covariance of (x, y, z, roll, pitch, yaw).
    pub covariance: Covariance,
}

/// A `float64[36]` fixed-size array: serde derives arrays only up to 32 elements, and CDR writes
/// a fixed-size array as its elements without a length, which is what a serde tuple is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut tuple = serializer.serialize_tuple(36)?;
        for v in &self.0 {
            tuple.serialize_element(v)?;
        }
        tuple.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("36 float64 covariance values")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Covariance, A::Error> {
                let mut out = [0.0; 36];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(out))
            }
        }
        deserializer.deserialize_tuple(36, Visit)
    }
}

/// `geometry_msgs/msg/PoseWithCovarianceStamped` (what AMCL publishes on `amcl_pose`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovarianceStamped {
    /// Frame and time.
    pub header: Header,
    /// The pose and its covariance.
    pub pose: PoseWithCovariance,
}

/// `geometry_msgs/msg/PoseArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseArray {
    /// Frame and time of all poses.
    pub header: Header,
    /// The poses.
    pub poses: Vec<Pose>,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Transform`: the child frame's origin and axes in the parent frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// Translation.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`: `header.frame_id ← child_frame_id` at `header.stamp`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Parent frame and time.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The transform.
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage` (on `/tf` and `/tf_static`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

/// `nav_msgs/msg/MapMetaData`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: Time,
    /// Metres per cell.
    pub resolution: f32,
    /// Cells per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Pose of cell (0, 0)'s outer corner (the lower-left corner of the map) in the map frame.
    pub origin: Pose,
}

/// `nav_msgs/msg/OccupancyGrid`: `data[x + y * width]`, row `y = 0` at the origin (the bottom).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OccupancyGridMsg {
    /// Frame and time.
    pub header: Header,
    /// Size, resolution and origin.
    pub info: MapMetaData,
    /// Occupancy per cell: 0 free, 100 occupied, -1 unknown (Nav2's values).
    pub data: Vec<i8>,
}

/// `map_msgs/msg/OccupancyGridUpdate`: new values for the window `x..x + width`,
/// `y..y + height` of the costmap last published on the matching full topic, row by row from
/// the window's bottom (`data[col + row * width]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OccupancyGridUpdate {
    /// Frame and time.
    pub header: Header,
    /// First column of the window.
    pub x: i32,
    /// First row of the window.
    pub y: i32,
    /// Columns of the window.
    pub width: u32,
    /// Rows of the window.
    pub height: u32,
    /// The window's values, as in [`OccupancyGridMsg::data`].
    pub data: Vec<i8>,
}

/// Request of `nav_msgs/srv/GetMap`: no fields (rosidl gives an empty message one placeholder
/// byte on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetMapRequest {
    /// rosidl's placeholder member of an empty message.
    pub structure_needs_at_least_one_member: u8,
}

/// Response of `nav_msgs/srv/GetMap`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetMapResponse {
    /// The map.
    pub map: OccupancyGridMsg,
}

/// Request of `roomtour_interfaces/srv/CheckPoints`: points in `header.frame_id` (empty: the
/// map frame).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CheckPointsRequest {
    /// The frame of the points (the stamp is not used: the latest transform applies).
    pub header: Header,
    /// The points; only x and y count.
    pub points: Vec<Point>,
}

/// Response of `roomtour_interfaces/srv/CheckPoints`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CheckPointsResponse {
    /// Per point, in order: whether the robot's centre may be there. Empty on an error.
    pub free: Vec<bool>,
    /// Why the points could not be checked (e.g. an unknown frame); empty on success.
    pub error: String,
}

/// `std_msgs/msg/String`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

/// Goal of `nav2_msgs/action/NavigateToPose`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NavigateToPoseGoal {
    /// Where to go.
    pub pose: PoseStamped,
    /// Behaviour tree XML file to use; empty for the server's default.
    pub behavior_tree: String,
}

/// Result of `nav2_msgs/action/NavigateToPose` (Jazzy/Kilted: `error_code` + `error_msg`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NavigateToPoseResult {
    /// 0 (`NONE`) on success; e.g. 9000 `UNKNOWN`, 9001 `FAILED_TO_LOAD_BEHAVIOR_TREE`,
    /// 9002 `TF_ERROR`, 9003 `TIMEOUT`, or a code of the failing Nav2 server.
    pub error_code: u16,
    /// Human-readable reason.
    pub error_msg: String,
}

/// Feedback of `nav2_msgs/action/NavigateToPose` (Jazzy/Kilted layout).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NavigateToPoseFeedback {
    /// Where the robot is now.
    pub current_pose: PoseStamped,
    /// Time since the goal started.
    pub navigation_time: Duration,
    /// Estimated time to arrival.
    pub estimated_time_remaining: Duration,
    /// Recoveries run so far.
    pub number_of_recoveries: i16,
    /// Path length still to go, metres.
    pub distance_remaining: f32,
}

/// Goal of `roomtour_interfaces/action/ChangeTool`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ChangeToolGoal {
    /// The tool to mount, as the mission names it.
    pub tool: String,
}

/// Result of `roomtour_interfaces/action/ChangeTool`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ChangeToolResult {
    /// Whether the tool is mounted.
    pub success: bool,
    /// Why not, when it is not.
    pub message: String,
}

/// Feedback of `roomtour_interfaces/action/ChangeTool`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ChangeToolFeedback {
    /// What the changer is doing.
    pub phase: String,
}

/// Goal of `roomtour_interfaces/action/Clean`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CleanGoal {
    /// The spot's centre in the map frame, oriented from the robot towards it.
    pub target: PoseStamped,
    /// Radius to clean around the target, metres; 0 for the cleaner's own.
    pub radius: f64,
}

/// Result of `roomtour_interfaces/action/Clean`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CleanResult {
    /// Whether the area was cleaned.
    pub success: bool,
    /// Floor area cleaned, m².
    pub cleaned_area: f64,
    /// Why not, when it was not.
    pub message: String,
}

/// Feedback of `roomtour_interfaces/action/Clean`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CleanFeedback {
    /// Fraction done, 0..1.
    pub progress: f32,
}

/// Goal of `roomtour_interfaces/action/RunMission`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RunMissionGoal {
    /// A mission file name in the served folder, or the mission's YAML text.
    pub mission: String,
    /// A map file replacing the robot's map; empty for the robot's.
    pub map: String,
    /// Run parameters (`seed`, `camera`) as a YAML or JSON mapping; empty for none.
    pub parameters: String,
    /// Resume the interrupted run of this mission from its journal.
    pub resume: bool,
}

/// Result of `roomtour_interfaces/action/RunMission`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RunMissionResult {
    /// The mission's outcome (`rejected` when it did not pass its checks).
    pub outcome: String,
    /// Why it ended so (the diagnostics when rejected).
    pub outcome_reason: String,
    /// The report JSON; empty when rejected.
    pub report: String,
}

/// Feedback of `roomtour_interfaces/action/RunMission`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RunMissionFeedback {
    /// The status document also published on `roomtour/status` (JSON).
    pub status: String,
}

impl Message for Time {}
impl Message for Duration {}
impl Message for Header {}
impl Message for Pose {}
impl Message for PoseStamped {}
impl Message for PoseWithCovarianceStamped {}
impl Message for PoseArray {}
impl Message for TfMessage {}
impl Message for OccupancyGridMsg {}
impl Message for StringMsg {}
impl Message for OccupancyGridUpdate {}
impl Message for GetMapRequest {}
impl Message for GetMapResponse {}
impl Message for CheckPointsRequest {}
impl Message for CheckPointsResponse {}
impl Message for NavigateToPoseGoal {}
impl Message for NavigateToPoseResult {}
impl Message for NavigateToPoseFeedback {}
impl Message for ChangeToolGoal {}
impl Message for ChangeToolResult {}
impl Message for ChangeToolFeedback {}
impl Message for CleanGoal {}
impl Message for CleanResult {}
impl Message for CleanFeedback {}
impl Message for RunMissionGoal {}
impl Message for RunMissionResult {}
impl Message for RunMissionFeedback {}

/// ROS type names of the messages above, as the DDS type names are derived from them.
pub mod type_names {
    use super::MessageTypeName;
    use ros2_client::{ActionTypeName, ServiceTypeName};

    /// The interface package of roomtour's own actions.
    pub const INTERFACES: &str = "roomtour_interfaces";

    /// `nav2_msgs/action/NavigateToPose`.
    pub fn navigate_to_pose() -> ActionTypeName {
        ActionTypeName::new("nav2_msgs", "NavigateToPose")
    }

    /// `roomtour_interfaces/action/ChangeTool`.
    pub fn change_tool() -> ActionTypeName {
        ActionTypeName::new(INTERFACES, "ChangeTool")
    }

    /// `roomtour_interfaces/action/Clean`.
    pub fn clean() -> ActionTypeName {
        ActionTypeName::new(INTERFACES, "Clean")
    }

    /// `roomtour_interfaces/action/RunMission`.
    pub fn run_mission() -> ActionTypeName {
        ActionTypeName::new(INTERFACES, "RunMission")
    }

    /// `nav_msgs/msg/OccupancyGrid`.
    pub fn occupancy_grid() -> MessageTypeName {
        MessageTypeName::new("nav_msgs", "OccupancyGrid")
    }

    /// `geometry_msgs/msg/PoseWithCovarianceStamped`.
    pub fn pose_with_covariance_stamped() -> MessageTypeName {
        MessageTypeName::new("geometry_msgs", "PoseWithCovarianceStamped")
    }

    /// `geometry_msgs/msg/PoseArray`.
    pub fn pose_array() -> MessageTypeName {
        MessageTypeName::new("geometry_msgs", "PoseArray")
    }

    /// `tf2_msgs/msg/TFMessage`.
    pub fn tf_message() -> MessageTypeName {
        MessageTypeName::new("tf2_msgs", "TFMessage")
    }

    /// `std_msgs/msg/String`.
    pub fn string() -> MessageTypeName {
        MessageTypeName::new("std_msgs", "String")
    }

    /// `map_msgs/msg/OccupancyGridUpdate`.
    pub fn occupancy_grid_update() -> MessageTypeName {
        MessageTypeName::new("map_msgs", "OccupancyGridUpdate")
    }

    /// `nav_msgs/srv/GetMap`.
    pub fn get_map() -> ServiceTypeName {
        ServiceTypeName::new("nav_msgs", "GetMap")
    }

    /// `roomtour_interfaces/srv/CheckPoints`.
    pub fn check_points() -> ServiceTypeName {
        ServiceTypeName::new(INTERFACES, "CheckPoints")
    }
}
