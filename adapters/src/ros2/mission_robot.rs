//! The mission robot `roomtour run --nav ros2` drives: Nav2 navigation (remembering a lost
//! action server, to say why the mission ended), the robot's `change_tool` and `clean` actions,
//! and a map fixed for the run.

use std::sync::{Arc, Mutex};

use async_trait::async_trait;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{MapSource, NavError, NavFeedback, Pose2D, Robot, RobotError, WallClock};
use tokio_util::sync::CancellationToken;

use super::{Ros2Navigator, Ros2Robot};

/// Why the Nav2 server was lost, once it was (shared with the navigator that noticed).
#[derive(Debug, Clone, Default)]
pub struct LostServer(Arc<Mutex<Option<String>>>);

impl LostServer {
    /// The navigation error that lost the server, if one did.
    pub fn reason(&self) -> Option<String> {
        self.0.lock().ok().and_then(|lost| lost.clone())
    }
}

impl Ros2Robot {
    /// The robot of a mission on `map` (one map for the whole run, so the behaviours plan on
    /// exactly what the viewer, the picture and the report show), on wall time, with the ROS 2
    /// navigator, tool changer and cleaner; with what tells why a lost Nav2 server ended it.
    pub fn mission_robot(&self, map: OccupancyGrid) -> (Robot, LostServer) {
        let lost = LostServer::default();
        let robot = Robot {
            navigator: Arc::new(WatchedNavigator {
                inner: self.navigator.clone(),
                lost: lost.clone(),
            }),
            map: Arc::new(FixedMap(Arc::new(map))),
            pose: self.pose.clone(),
            detector: self.detector.clone(),
            tools: self.tools.clone(),
            cleaner: self.cleaner.clone(),
            clock: Arc::new(WallClock::new()),
        };
        (robot, lost)
    }
}

/// The Nav2 navigator, remembering the error when the server is lost.
struct WatchedNavigator {
    inner: Arc<Ros2Navigator>,
    lost: LostServer,
}

#[async_trait]
impl Action for WatchedNavigator {
    type Goal = Pose2D;
    type Feedback = NavFeedback;
    type Output = Pose2D;
    type Error = NavError;

    async fn run(
        &self,
        goal: Pose2D,
        feedback: FeedbackSender<NavFeedback>,
        cancel: CancellationToken,
    ) -> ActionEnd<Pose2D, NavError> {
        let end = self.inner.run(goal, feedback, cancel).await;
        if let ActionEnd::Aborted(e @ NavError::ServerLost(_)) = &end
            && let Ok(mut lost) = self.lost.0.lock()
        {
            *lost = Some(e.to_string());
        }
        end
    }
}

/// The run's one map.
struct FixedMap(Arc<OccupancyGrid>);

#[async_trait]
impl MapSource for FixedMap {
    async fn map(&self) -> Result<OccupancyGrid, RobotError> {
        Ok(self.0.as_ref().clone())
    }
}
