//! QoS presets that match what rclcpp/rcl and Nav2 use on the other side of each connection.
//!
//! DDS only connects a reader to a writer whose offer is at least what the reader requests
//! (reliable ≥ best effort, transient local ≥ volatile), so each preset asks for no more than the
//! ROS side offers.

use ros2_client::QosProfile;
use ros2_client::action::{ActionClientQosPolicies, ActionServerQosPolicies};
use ros2_client::qos::{Durability, History, WhenFull};

/// rmw's `services_default`: reliable, volatile, keep last 10.
pub fn services() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// rcl_action's feedback default (rmw's `qos_profile_default`): reliable, volatile, keep last 10.
pub fn action_feedback() -> QosProfile {
    services()
}

/// rcl_action's `qos_profile_status_default`: reliable, transient local, keep last 1, so a
/// client that joins late still gets the latest goal statuses.
pub fn action_status() -> QosProfile {
    latched()
}

/// The action client side of rclcpp's defaults: services and feedback reliable + volatile,
/// status transient local. (A transient-local reader on the services would silently never hear
/// an rclcpp server's answers.)
pub fn action_client() -> ActionClientQosPolicies {
    ActionClientQosPolicies {
        goal_service: services(),
        result_service: services(),
        cancel_service: services(),
        feedback_subscription: action_feedback(),
        status_subscription: action_status(),
    }
}

/// The action server side of rclcpp's defaults (what rclpy's `ActionClient` asks for):
/// services and feedback reliable + volatile, status transient local.
pub fn action_server() -> ActionServerQosPolicies {
    ActionServerQosPolicies {
        goal_service: services(),
        result_service: services(),
        cancel_service: services(),
        feedback_publisher: action_feedback(),
        status_publisher: action_status(),
    }
}

/// Reliable, transient local, keep last 1: Nav2's map_server on `map` and AMCL on `amcl_pose`
/// publish like this, and so does roomtour's status publisher, so late joiners get the last
/// message.
pub fn latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Detections: best effort, volatile, keep last 10 — the least a reader can ask for, so it
/// matches reliable (rclcpp's default) and best-effort (sensor-data) publishers alike.
pub fn detections() -> QosProfile {
    QosProfile::subscription_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// `/tf`: reliable, volatile, keep last 100 — tf2_ros's listener QoS, matching its (and
/// rclpy's) `TransformBroadcaster`.
pub fn tf() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 100 })
}

/// `/tf_static`: reliable, transient local, keep last 100 — tf2_ros's static listener QoS, so
/// the static broadcasters' latched (depth 1 each) transforms reach a late joiner.
pub fn tf_static() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 100 })
}

/// Nav2's `*_costmap/costmap_updates`: reliable, volatile, keep last 10. Nav2 offers them
/// transient local (depth 1); a volatile reader matches it without being handed an update older
/// than the full costmap it has.
pub fn costmap_updates() -> QosProfile {
    services()
}
