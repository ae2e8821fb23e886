//! Scripted, recording robot doubles for tests and `--nav mock`.
//!
//! Every action (navigation, tool change, cleaning) is a [`ScriptedAction`]: per goal it
//! succeeds, fails with a reason, hangs until canceled, or does so after a delay, and it
//! records every goal. The map, pose and detector are fed by the test, or by a [`MockScene`]
//! ([`MockRobot::with_scene`]): dirt and markers reported when the robot stops close by, dirt
//! removed by cleaning, a tool wagon. Delays are on tokio time: on a runtime whose time is
//! paused they are simulated time (`roomtour test` and `run --nav mock` work so).
//!
//! ```
//! # #![allow(clippy::unwrap_used)]
//! use roomtour_adapters::mock::{MockRobot, Reply};
//! use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
//! use roomtour_robot::grid::{Cell, OccupancyGrid};
//! use roomtour_robot::{NavError, Pose2D};
//! use tokio_util::sync::CancellationToken;
//!
//! # tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(async {
//! let map = OccupancyGrid::filled(10, 10, Cell::Free, 0.1, Pose2D::default()).unwrap();
//! let mock = MockRobot::new(map);
//! mock.navigator.on_goal(|g| g.x > 5.0, Reply::fail(NavError::Unreachable { x: 6.0, y: 0.0 }));
//! let robot = mock.robot();
//! let end = robot.navigator.run(Pose2D::new(1.0, 2.0, 0.0), FeedbackSender::discard(), CancellationToken::new()).await;
//! assert_eq!(end, ActionEnd::Succeeded(Pose2D::new(1.0, 2.0, 0.0)));
//! assert_eq!(mock.pose.current(), Some(Pose2D::new(1.0, 2.0, 0.0)));
//! let end = robot.navigator.run(Pose2D::new(6.0, 0.0, 0.0), FeedbackSender::discard(), CancellationToken::new()).await;
//! assert!(matches!(end, ActionEnd::Aborted(NavError::Unreachable { .. })));
//! assert_eq!(mock.navigator.call_count(), 2);
//! # });
//! ```

mod clock;
mod detector;
mod reply;
mod scene;
mod scripted;
mod sources;

pub use clock::MockClock;
pub use detector::MockDetector;
pub use reply::{Reply, ReplyEnd};
pub use scene::{
    DEFAULT_CLEAN_RADIUS_M, DEFAULT_SIGHT_M, DEFAULT_WAGON_REACH_M, MockScene, MockWagon,
    SceneObject, map_detection, robot_detection,
};
pub use scripted::{Call, ScriptedAction};
pub use sources::{MockMap, MockPose};

use std::sync::Arc;

use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{CleanError, NavError, NavFeedback, Pose2D, Robot, ToolError};

/// The mock navigator: output is the goal pose; success moves [`MockRobot::pose`] there.
pub type MockNavigator = ScriptedAction<Pose2D, NavFeedback, Pose2D, NavError>;
/// The mock tool changer: output is the requested tool's name.
pub type MockToolChanger = ScriptedAction<String, (), String, ToolError>;
/// The mock cleaner: output is [`MOCK_CLEANED_AREA_M2`].
pub type MockCleaner = ScriptedAction<Pose2D, (), f64, CleanError>;

/// Area the mock cleaner reports for a successful clean, m².
pub const MOCK_CLEANED_AREA_M2: f64 = 0.25;

/// Speed the mock navigator's feedback assumes for its time estimate, m/s.
const MOCK_SPEED_M_S: f64 = 0.5;

/// A complete mock robot; keep it to script and inspect the parts, hand [`Self::robot`] to
/// the mission.
#[derive(Debug, Clone)]
pub struct MockRobot {
    /// Scripted navigation.
    pub navigator: Arc<MockNavigator>,
    /// The map the robot reports.
    pub map: Arc<MockMap>,
    /// The pose the robot reports.
    pub pose: Arc<MockPose>,
    /// Detections the test emits.
    pub detector: Arc<MockDetector>,
    /// Scripted tool changes.
    pub tools: Arc<MockToolChanger>,
    /// Scripted cleaning.
    pub cleaner: Arc<MockCleaner>,
    /// Tokio-time clock.
    pub clock: Arc<MockClock>,
}

impl MockRobot {
    /// A robot at the origin on `map` whose every action succeeds at once until scripted.
    pub fn new(map: OccupancyGrid) -> Self {
        Self::at(map, Pose2D::default())
    }

    /// A robot starting at `start` on `map`.
    pub fn at(map: OccupancyGrid, start: Pose2D) -> Self {
        let clock = Arc::new(MockClock::new());
        let pose = Arc::new(MockPose::new(start));
        let moved = Arc::clone(&pose);
        let seen = Arc::clone(&pose);
        let navigator = ScriptedAction::new(clock.clone(), |goal: &Pose2D| *goal)
            .with_feedback(move |goal: &Pose2D| {
                let here = seen.current().unwrap_or_default();
                let distance_remaining = here.distance(goal);
                NavFeedback {
                    pose: here,
                    distance_remaining,
                    eta_s: distance_remaining / MOCK_SPEED_M_S,
                }
            })
            .with_on_success(move |goal, _| moved.set(*goal));
        Self {
            navigator: Arc::new(navigator),
            map: Arc::new(MockMap::new(map)),
            pose,
            detector: Arc::new(MockDetector::new()),
            tools: Arc::new(ScriptedAction::new(clock.clone(), |tool: &String| {
                tool.clone()
            })),
            cleaner: Arc::new(ScriptedAction::new(clock.clone(), |_: &Pose2D| {
                MOCK_CLEANED_AREA_M2
            })),
            clock,
        }
    }

    /// The robot bundle a mission runs against (shares state with `self`).
    pub fn robot(&self) -> Robot {
        Robot {
            navigator: self.navigator.clone(),
            map: self.map.clone(),
            pose: self.pose.clone(),
            detector: self.detector.clone(),
            tools: self.tools.clone(),
            cleaner: self.cleaner.clone(),
            clock: self.clock.clone(),
        }
    }
}
