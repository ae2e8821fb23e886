//! `roomtour run MISSION --nav ros2`: the mission on a ROS 2 robot running Nav2.
//!
//! Navigation goes through Nav2's `navigate_to_pose`, the pose comes from `amcl_pose`, the map
//! from `map` (or from `--map`, which then replaces the robot's map), detections from one
//! `geometry_msgs/PoseArray` topic per label. Before the mission starts, the Nav2 server, the
//! map and the first pose are waited for, all within `--ros-timeout`: a robot that never
//! appears is a clear error (exit status 1), never a hang. While the mission runs, the status
//! the viewer shows is published as JSON on `roomtour/status`, from a thread of its own so a
//! slow DDS never blocks the mission.
//!
//! Tool changing and cleaning go through roomtour's own actions (`change_tool`,
//! `roomtour_interfaces/action/ChangeTool`; `clean`, `roomtour_interfaces/action/Clean`): when the
//! mission uses `ChangeTool` or `Clean`, their servers are waited for at start-up like Nav2, and
//! a missing one is named in the error.

use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use roomtour_adapters::ros2::{
    DetectionTopic, LostServer, Ros2Config, Ros2Robot, StatusPublisher, resolve_name,
};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_core::{EventReceiver, State, StructureNode};
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{
    CleanError, Clock, MapSource, NavError, Robot, RobotError, ToolError, WallClock,
};

use super::CliError;
use super::common::RunInputs;
use crate::mission::build::BuiltMission;

/// The detection topic used when no `--ros-detection` is given.
pub const DEFAULT_DETECTION: (&str, &str) = ("dirt", "roomtour/detections/dirt");
/// How often at most a status document goes out on `roomtour/status`.
pub const STATUS_PERIOD: Duration = Duration::from_millis(200);
/// How long the end of a run waits for the last status document to be sent.
const STATUS_FLUSH: Duration = Duration::from_secs(2);
/// The behaviour that needs the robot's `change_tool` action.
const TOOL_BEHAVIOUR: &str = "ChangeTool";
/// The behaviour that needs the robot's `clean` action.
const CLEAN_BEHAVIOUR: &str = "Clean";

/// The ROS 2 options of `roomtour run` (used with `--nav ros2` only).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct Ros2Args {
    /// ROS 2 domain id (default: $ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "ID")]
    pub ros_domain: Option<u16>,
    /// Namespace of the robot's topics and of its Nav2 action (default `/`).
    #[arg(long, value_name = "NS")]
    pub ros_namespace: Option<String>,
    /// Seconds to wait for the Nav2 server, the map and the first pose before giving up; also
    /// how long (at most 5 s) a goal waits for a server that went quiet.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    pub ros_timeout: f64,
    /// A detection topic `LABEL=TOPIC` (`geometry_msgs/PoseArray`), repeatable; default
    /// `dirt=roomtour/detections/dirt`. Marker labels start with `marker/`.
    #[arg(long = "ros-detection", value_name = "LABEL=TOPIC")]
    pub ros_detections: Vec<String>,
    /// Take the robot's pose from tf (`map` ← `base_link` on `/tf`) instead of `amcl_pose`.
    #[arg(long)]
    pub ros_pose_from_tf: bool,
}

/// The ROS 2 side of a run: what the report, the status topic and the end need.
pub struct Ros2Backend {
    /// Publisher on `roomtour/status`.
    status: Arc<StatusPublisher>,
    /// The navigation error that ended the mission's driving (server lost).
    lost: LostServer,
    /// Where the robot lives, for messages.
    place: String,
}

impl std::fmt::Debug for Ros2Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Backend")
            .field("place", &self.place)
            .finish_non_exhaustive()
    }
}

/// A connected ROS 2 robot, ready for `prepare`.
pub struct Connection {
    /// The backend part of the session.
    pub backend: Ros2Backend,
    /// The robot the behaviours drive.
    pub robot: Robot,
    /// The static map (from `map`, or the `--map` file).
    pub map: OccupancyGrid,
}

fn input(e: impl std::fmt::Display) -> CliError {
    CliError::Input(e.to_string())
}

/// The adapter's settings from the command line.
pub fn config(args: &Ros2Args) -> Result<Ros2Config, CliError> {
    let domain_id = match args.ros_domain {
        Some(d) => d,
        None => match std::env::var("ROS_DOMAIN_ID") {
            Ok(v) if !v.trim().is_empty() => v.trim().parse::<u16>().map_err(|_| {
                CliError::Input(format!(
                    "ROS_DOMAIN_ID={v:?}: expected a domain id (a small number); or give --ros-domain"
                ))
            })?,
            _ => 0,
        },
    };
    if domain_id > 232 {
        return Err(CliError::Input(format!(
            "--ros-domain {domain_id}: expected 0..=232 (DDS port range)"
        )));
    }
    let t = args.ros_timeout;
    if !(t.is_finite() && t > 0.0 && t <= 3600.0) {
        return Err(CliError::Input(format!(
            "--ros-timeout {t}: expected seconds between 0 and 3600"
        )));
    }
    let timeout = Duration::from_secs_f64(t);
    let mut c = Ros2Config {
        domain_id,
        namespace: args.ros_namespace.clone().unwrap_or_else(|| "/".into()),
        pose_from_tf: args.ros_pose_from_tf,
        ..Ros2Config::default()
    };
    if !c.namespace.starts_with('/') {
        c.namespace.insert(0, '/');
    }
    c.deadlines.discovery = timeout;
    c.deadlines.map = timeout;
    c.deadlines.pose = timeout;
    c.deadlines.server_silence = timeout.min(c.deadlines.server_silence);
    if args.ros_detections.is_empty() {
        c.detections.push(DetectionTopic::new(
            DEFAULT_DETECTION.0,
            DEFAULT_DETECTION.1,
        ));
    }
    for d in &args.ros_detections {
        let (label, topic) = d
            .split_once('=')
            .filter(|(l, t)| !l.is_empty() && !t.is_empty())
            .ok_or_else(|| {
                CliError::Input(format!(
                    "--ros-detection {d:?}: expected LABEL=TOPIC, e.g. dirt=roomtour/detections/dirt"
                ))
            })?;
        c.detections.push(DetectionTopic::new(label, topic));
    }
    Ok(c)
}

/// Refuses the simulator's options, which mean nothing on a real robot.
fn refuse_sim_options(inputs: &RunInputs<'_>) -> Result<(), CliError> {
    if inputs.sim_only.is_empty() {
        Ok(())
    } else {
        Err(CliError::Input(format!(
            "{} only apply to the simulator, not to --nav ros2",
            inputs.sim_only.join(", ")
        )))
    }
}

/// Connects to the robot and waits (within `--ros-timeout`) for its Nav2 server, its map
/// (unless `--map` is given) and its first pose. Must run inside the tokio runtime.
pub async fn connect(inputs: &RunInputs<'_>, ros2: &Ros2Args) -> Result<Connection, CliError> {
    refuse_sim_options(inputs)?;
    // The mission is checked before any DDS socket opens: a broken or unsupported mission
    // never waits for a robot.
    let env = crate::mission::catalog::offline_env();
    let (_, mission) = crate::mission::load::load(
        inputs.mission,
        &crate::mission::catalog::standard(),
        &env,
        None,
    )
    .map_err(|d| super::invalid_mission(inputs.mission, &d))?;
    let needs = Needs::of(&mission);
    let config = config(ros2)?;
    let file_map = match inputs.map {
        Some(path) => Some(load_map(path, &LoadOptions::default()).map_err(input)?),
        None => None,
    };
    let place = format!(
        "ROS domain {}, namespace {}",
        config.domain_id, config.namespace
    );
    let ros =
        Ros2Robot::connect(&config).map_err(|e| CliError::Failed(format!("--nav ros2: {e}")))?;
    let name = |n: &str| resolve_name(&config.namespace, n);
    let (server, tools, cleaner, map, pose) = tokio::join!(
        ros.navigator.wait_for_server(),
        async {
            if needs.tool_changer.is_empty() {
                Ok(())
            } else {
                ros.tools.wait_for_server().await
            }
        },
        async {
            if needs.cleaner.is_empty() {
                Ok(())
            } else {
                ros.cleaner.wait_for_server().await
            }
        },
        async {
            match &file_map {
                Some(_) => Ok(None),
                None => ros.map.map().await.map(Some),
            }
        },
        ros.pose.stamped_pose(),
    );
    let mut missing = Vec::new();
    match &server {
        Err(NavError::ServerLost(_)) => missing.push(format!(
            "Nav2: no {} action server after {} s",
            name(&config.topics.navigate_to_pose),
            config.deadlines.discovery.as_secs_f64()
        )),
        Err(e) => missing.push(format!("Nav2: {e}")),
        Ok(()) => {}
    }
    let wait = config.deadlines.discovery.as_secs_f64();
    match &tools {
        Err(ToolError::ServerLost(_)) => missing.push(format!(
            "tool changer: no {} action server (roomtour_interfaces/action/ChangeTool) after {wait} s, needed by {}",
            name(&config.topics.change_tool),
            needs.tool_changer.join(", ")
        )),
        Err(e) => missing.push(format!("tool changer: {e}")),
        Ok(()) => {}
    }
    match &cleaner {
        Err(CleanError::ServerLost(_)) => missing.push(format!(
            "cleaner: no {} action server (roomtour_interfaces/action/Clean) after {wait} s, needed by {}",
            name(&config.topics.clean),
            needs.cleaner.join(", ")
        )),
        Err(e) => missing.push(format!("cleaner: {e}")),
        Ok(()) => {}
    }
    let map = match map {
        Ok(m) => m,
        Err(e) => {
            missing.push(match e {
                RobotError::Timeout { seconds, .. } => format!(
                    "map: nothing on {} after {seconds} s (or give the map with --map)",
                    name(&config.topics.map)
                ),
                e => format!("map: {e}"),
            });
            None
        }
    };
    if let Err(e) = &pose {
        missing.push(match e {
            RobotError::Timeout { seconds, .. } if config.pose_from_tf => format!(
                "pose: no {} <- {} on {} after {seconds} s (--ros-pose-from-tf; is the robot localised?)",
                config.map_frame, config.base_frame, config.topics.tf
            ),
            RobotError::Timeout { seconds, .. } => format!(
                "pose: nothing on {} after {seconds} s (is AMCL localised?)",
                name(&config.topics.amcl_pose)
            ),
            e => format!("pose: {e}"),
        });
    }
    if !missing.is_empty() {
        return Err(CliError::Failed(format!(
            "--nav ros2: the robot is not ready ({place}):\n  {}\n  check that Nav2 runs, and --ros-domain / ROS_DOMAIN_ID and --ros-namespace",
            missing.join("\n  ")
        )));
    }
    let Some(map) = file_map.or(map) else {
        return Err(CliError::Failed("--nav ros2: no map".into()));
    };
    let (robot, lost) = ros.mission_robot(map.clone());
    Ok(Connection {
        backend: Ros2Backend {
            status: ros.status.clone(),
            lost,
            place,
        },
        robot,
        map,
    })
}

/// The states of a mission that use the robot's actions beyond Nav2 (state paths, e.g.
/// `CLEAN_BUILDING/CHANGE_TOOL`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Needs {
    /// States that change tools (`change_tool`).
    pub tool_changer: Vec<String>,
    /// States that clean (`clean`).
    pub cleaner: Vec<String>,
}

impl Needs {
    /// What `mission`'s states use.
    pub fn of(mission: &BuiltMission) -> Self {
        fn walk(node: &StructureNode, prefix: &str, needs: &mut Needs) {
            let path = if prefix.is_empty() {
                node.name.clone()
            } else {
                format!("{prefix}/{}", node.name)
            };
            // A state's kind names its behaviour among other words (e.g. "behavior Clean").
            let uses = |behaviour: &str| {
                node.kind
                    .split(|c: char| !c.is_alphanumeric() && c != '_')
                    .any(|w| w == behaviour)
            };
            if uses(TOOL_BEHAVIOUR) {
                needs.tool_changer.push(path.clone());
            }
            if uses(CLEAN_BEHAVIOUR) {
                needs.cleaner.push(path.clone());
            }
            for c in &node.children {
                walk(c, &path, needs);
            }
        }
        let mut needs = Needs::default();
        walk(&mission.root.describe(&mission.name), "", &mut needs);
        needs
    }
}

/// The robot's clock for the viewer and the status.
pub fn clock() -> Arc<dyn Clock> {
    Arc::new(WallClock::new())
}

/// Publishes the status of the run on `roomtour/status` until the run ends. The documents are
/// made on a tokio task (at most one per [`STATUS_PERIOD`], only when changed) and handed to a
/// thread of its own through a one-slot mailbox, so a slow DDS writer delays only the next
/// document and never the mission.
pub fn publish_status(backend: &Ros2Backend, events: EventReceiver) -> StatusTask {
    let mailbox = Arc::new(Mailbox::default());
    let publisher = backend.status.clone();
    let inbox = mailbox.clone();
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    let thread = std::thread::Builder::new()
        .name("roomtour-status".into())
        .spawn(move || {
            let mut failures = 0u64;
            while let Some(json) = inbox.take() {
                if publisher.publish(json).is_err() {
                    failures += 1;
                }
            }
            let _ = done_tx.send(failures);
        });
    let outbox = mailbox.clone();
    let follow =
        crate::viewer::publish::follow_run(events, Some(clock()), STATUS_PERIOD, move |j| {
            outbox.put(j)
        });
    StatusTask {
        follow,
        mailbox,
        done: thread.ok().map(|_| done_rx),
        subscribers: backend.status.clone(),
    }
}

/// The status publishing of a run; [`StatusTask::finish`] sends the last document.
pub struct StatusTask {
    follow: tokio::task::JoinHandle<()>,
    mailbox: Arc<Mailbox>,
    done: Option<std::sync::mpsc::Receiver<u64>>,
    subscribers: Arc<StatusPublisher>,
}

impl StatusTask {
    /// Waits (bounded) until the final status has been published, and a moment for matched
    /// subscribers to receive it.
    pub async fn finish(self) {
        let _ = tokio::time::timeout(STATUS_FLUSH, self.follow).await;
        self.mailbox.close();
        if let Some(done) = self.done {
            let waited = tokio::task::spawn_blocking(move || done.recv_timeout(STATUS_FLUSH)).await;
            if let Ok(Ok(failures)) = waited
                && failures > 0
            {
                eprintln!("note: {failures} status documents could not be published");
            }
        }
        if self.subscribers.subscriber_count() > 0 {
            // Reliable delivery of the last sample needs the writer alive for a round trip.
            tokio::time::sleep(Duration::from_millis(300)).await;
        }
    }
}

/// A one-slot mailbox: a newer document replaces one not sent yet.
#[derive(Default)]
struct Mailbox {
    slot: Mutex<(Option<String>, bool)>,
    ready: Condvar,
}

impl Mailbox {
    fn put(&self, json: String) {
        if let Ok(mut s) = self.slot.lock() {
            s.0 = Some(json);
            self.ready.notify_one();
        }
    }

    fn close(&self) {
        if let Ok(mut s) = self.slot.lock() {
            s.1 = true;
            self.ready.notify_one();
        }
    }

    /// The next document; `None` once closed and empty.
    fn take(&self) -> Option<String> {
        let mut s = self.slot.lock().ok()?;
        loop {
            if let Some(j) = s.0.take() {
                return Some(j);
            }
            if s.1 {
                return None;
            }
            s = self.ready.wait(s).ok()?;
        }
    }
}

impl Ros2Backend {
    /// Says why the robot stopped driving, when the Nav2 server was lost.
    pub fn explain_failure(&self) {
        if let Some(why) = self.lost.reason() {
            eprintln!("roomtour: Nav2 ({}): {why}", self.place);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use std::path::Path;

    fn args(f: impl FnOnce(&mut Ros2Args)) -> Ros2Args {
        let mut a = Ros2Args {
            ros_domain: Some(3),
            ros_timeout: 10.0,
            ..Ros2Args::default()
        };
        f(&mut a);
        a
    }

    #[test]
    fn options_become_the_adapter_config() {
        let c = config(&args(|a| {
            a.ros_namespace = Some("robot1".into());
            a.ros_timeout = 2.5;
            a.ros_detections = vec!["marker/7=tags/seven".into(), "dirt=/dirt".into()];
        }))
        .unwrap();
        assert_eq!(c.domain_id, 3);
        assert_eq!(c.namespace, "/robot1");
        assert_eq!(c.deadlines.discovery, Duration::from_secs_f64(2.5));
        assert_eq!(c.deadlines.map, Duration::from_secs_f64(2.5));
        assert_eq!(c.deadlines.server_silence, Duration::from_secs_f64(2.5));
        let d: Vec<_> = c
            .detections
            .iter()
            .map(|d| (&*d.label, &*d.topic))
            .collect();
        assert_eq!(d, [("marker/7", "tags/seven"), ("dirt", "/dirt")]);
        assert!(!c.pose_from_tf);
        let c = config(&args(|a| a.ros_pose_from_tf = true)).unwrap();
        assert!(c.pose_from_tf);
        assert_eq!(c.detections[0].topic, DEFAULT_DETECTION.1);
    }

    fn built(file: &str) -> BuiltMission {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let env = crate::mission::catalog::offline_env();
        crate::mission::load::load(&path, &crate::mission::catalog::standard(), &env, None)
            .unwrap()
            .1
    }

    #[test]
    fn the_states_using_tools_and_cleaning_are_found() {
        let needs = Needs::of(&built("clean-building.yaml"));
        assert_eq!(needs.tool_changer, ["CLEAN_BUILDING/CHANGE_TOOL"]);
        assert_eq!(needs.cleaner, ["CLEAN_BUILDING/CLEAN_DIRT/CLEAN"]);
        assert_eq!(Needs::of(&built("inspect-rooms.yaml")), Needs::default());
    }

    #[test]
    fn bad_options_are_input_errors() {
        for (a, needle) in [
            (args(|a| a.ros_timeout = 0.0), "--ros-timeout"),
            (args(|a| a.ros_timeout = f64::NAN), "--ros-timeout"),
            (args(|a| a.ros_domain = Some(500)), "--ros-domain"),
            (
                args(|a| a.ros_detections = vec!["dirt".into()]),
                "LABEL=TOPIC",
            ),
        ] {
            let e = config(&a).unwrap_err();
            assert!(matches!(e, CliError::Input(_)), "{e}");
            assert!(e.to_string().contains(needle), "{e}");
        }
    }

    #[test]
    fn the_mailbox_keeps_only_the_newest_document_and_ends_when_closed() {
        let m = Mailbox::default();
        m.put("a".into());
        m.put("b".into());
        assert_eq!(m.take().as_deref(), Some("b"));
        m.put("c".into());
        m.close();
        assert_eq!(m.take().as_deref(), Some("c"));
        assert_eq!(m.take(), None);
    }
}
