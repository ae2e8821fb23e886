//! roomtour's mission status on `roomtour/status` (`std_msgs/String` holding one JSON document;
//! reliable, transient local, keep last 1, so a viewer that joins late gets the latest status).

use std::sync::Arc;

use ros2_client::Publisher;

use super::error::Ros2Error;
use super::messages::StringMsg;
use super::node::NodeHandle;

/// Publishes status JSON documents.
pub struct StatusPublisher {
    pub(crate) publisher: Publisher<StringMsg>,
    pub(crate) topic: String,
    /// Keeps the node alive.
    pub(crate) node: Arc<NodeHandle>,
}

debug_by_name!(StatusPublisher, "topic" => topic);

impl StatusPublisher {
    /// Publishes one status document (the caller makes the JSON).
    pub fn publish(&self, json: String) -> Result<(), Ros2Error> {
        self.publisher
            .publish(StringMsg { data: json })
            .map_err(|e| Ros2Error::Publish {
                topic: self.topic.clone(),
                reason: e.to_string(),
            })
    }

    /// How many subscribers are matched right now.
    pub fn subscriber_count(&self) -> usize {
        self.publisher.get_subscription_count(&self.node.node)
    }
}
