//! The one ROS 2 node the adapter runs, and the background tasks that serve it.

use ros2_client::Node;
use tokio::task::JoinHandle;

/// The node plus the tasks spinning it and reading its subscriptions. Every adapter part holds
/// it in an `Arc`; when the last one goes, the tasks stop and the node leaves the ROS graph.
pub struct NodeHandle {
    pub(crate) node: Node,
    pub(crate) tasks: Vec<JoinHandle<()>>,
}

impl Drop for NodeHandle {
    fn drop(&mut self) {
        self.node.stop_spinner();
        for task in &self.tasks {
            task.abort();
        }
    }
}

impl std::fmt::Debug for NodeHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeHandle")
            .field("node", &self.node.fully_qualified_name())
            .finish_non_exhaustive()
    }
}
