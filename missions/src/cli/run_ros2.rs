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
//!
//! Nav2's costmaps (`--ros-costmap`, default `global_costmap/costmap`) feed the mission's
//! inflated map with live obstacles, and the robot can ask that map through
//! `roomtour/check_points` and `roomtour/get_inflated_map` ([`Connection::live_map`]).

use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use roomtour_adapters::ros2::{
    Costmaps, DetectionTopic, LostServer, RobotActivity, Ros2Config, Ros2Robot, StatusPublisher,
    resolve_name,
};
use roomtour_behaviors::inflation::{InflatedMap, InflationOptions, SharedInflatedMap};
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
/// The largest `--ros-clean-radius`, metres (a bigger one is a unit mistake).
const MAX_CLEAN_RADIUS_M: f64 = 100.0;
/// The status document's field with the robot's tool/clean feedback.
const ROBOT_ACTION_FIELD: &str = "robot_action";
/// How long the end of a run waits for the last status document to be sent.
const STATUS_FLUSH: Duration = Duration::from_secs(2);
/// The behaviour that needs the robot's `change_tool` action.
const TOOL_BEHAVIOUR: &str = "ChangeTool";
/// The behaviour that needs the robot's `clean` action.
const CLEAN_BEHAVIOUR: &str = "Clean";

/// The ROS 2 options of `roomtour run` (used with `--nav ros2` only) and `roomtour serve`.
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
    /// The robot's tool-changing action (`roomtour_interfaces/action/ChangeTool`), relative to
    /// the namespace unless it starts with `/` (default `change_tool`).
    #[arg(long, value_name = "NAME")]
    pub ros_change_tool_action: Option<String>,
    /// The robot's cleaning action (`roomtour_interfaces/action/Clean`), relative to the
    /// namespace unless it starts with `/` (default `clean`).
    #[arg(long, value_name = "NAME")]
    pub ros_clean_action: Option<String>,
    /// Radius of every Clean goal, metres (default 0: the cleaner uses its own).
    #[arg(long, value_name = "METRES")]
    pub ros_clean_radius: Option<f64>,
    /// A Nav2 costmap topic whose lethal and inscribed cells are live obstacles (its updates
    /// on `TOPIC_updates`), repeatable, e.g. `local_costmap/costmap`; default
    /// `global_costmap/costmap`.
    #[arg(long = "ros-costmap", value_name = "TOPIC")]
    pub ros_costmaps: Vec<String>,
}

/// The ROS 2 side of a run: what the report, the status topic and the end need.
pub struct Ros2Backend {
    /// Publisher on `roomtour/status`.
    status: Arc<StatusPublisher>,
    /// The navigation error that ended the mission's driving (server lost).
    lost: LostServer,
    /// Where the robot lives, for messages.
    place: String,
    /// The feedback of the robot's running `change_tool` or `clean` goal.
    activity: tokio::sync::watch::Receiver<Option<RobotActivity>>,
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
    /// The robot's costmaps and inflated-map services, fed by [`Connection::live_map`].
    pub costmaps: Arc<Costmaps>,
}

impl Connection {
    /// The mission's live inflated map: the static map inflated by `robot_radius_m`, fed with
    /// the robot's costmaps and answering its inflated-map services (`roomtour/check_points`,
    /// `roomtour/get_inflated_map`, `roomtour/inflated_map`) from now on.
    pub fn live_map(&self, robot_radius_m: f64) -> Result<SharedInflatedMap, CliError> {
        let options = InflationOptions {
            robot_radius: robot_radius_m,
            ..InflationOptions::default()
        };
        let inflated = InflatedMap::new(&self.map, options)
            .map(SharedInflatedMap::new)
            .map_err(|e| CliError::Failed(format!("--nav ros2: the inflated map: {e}")))?;
        self.costmaps.attach(Arc::new(inflated.clone()));
        Ok(inflated)
    }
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
    for (flag, given, name) in [
        (
            "--ros-change-tool-action",
            &args.ros_change_tool_action,
            &mut c.topics.change_tool,
        ),
        (
            "--ros-clean-action",
            &args.ros_clean_action,
            &mut c.topics.clean,
        ),
    ] {
        if let Some(n) = given {
            if n.trim().is_empty() {
                return Err(CliError::Input(format!(
                    "{flag} {n:?}: expected an action name, e.g. robot/clean"
                )));
            }
            *name = n.clone();
        }
    }
    if let Some(r) = args.ros_clean_radius {
        if !(r.is_finite() && (0.0..=MAX_CLEAN_RADIUS_M).contains(&r)) {
            return Err(CliError::Input(format!(
                "--ros-clean-radius {r}: expected metres between 0 and {MAX_CLEAN_RADIUS_M}"
            )));
        }
        c.clean_radius_m = r;
    }
    if args.ros_detections.is_empty() {
        c.detections.push(DetectionTopic::new(
            DEFAULT_DETECTION.0,
            DEFAULT_DETECTION.1,
        ));
    }
    if !args.ros_costmaps.is_empty() {
        c.costmaps.clone_from(&args.ros_costmaps);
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
    let needs = Needs::of_file(inputs.mission, &[])
        .map_err(|d| super::invalid_mission(inputs.mission, &d))?;
    let config = config(ros2)?;
    let file_map = match inputs.map {
        Some(path) => Some(load_map(path, &LoadOptions::default()).map_err(input)?),
        None => None,
    };
    let ros = open(&config)?;
    ready(&ros, &config, &needs, file_map).await
}

/// Opens the robot's node with every endpoint and side service roomtour runs on it: the one
/// place `roomtour run --nav ros2` and `roomtour serve` connect (serve sets
/// [`Ros2Config::serve_missions`]). Must run inside the tokio runtime.
pub fn open(config: &Ros2Config) -> Result<Ros2Robot, CliError> {
    Ros2Robot::connect(config).map_err(|e| CliError::Failed(format!("--nav ros2: {e}")))
}

/// Waits (within the config's deadlines) for what a mission with `needs` uses of `ros`: the
/// Nav2 server, the tool and cleaning servers it needs, the map (unless `file_map` replaces
/// it) and the first pose. A missing one is named in the error.
pub async fn ready(
    ros: &Ros2Robot,
    config: &Ros2Config,
    needs: &Needs,
    file_map: Option<OccupancyGrid>,
) -> Result<Connection, CliError> {
    let place = format!(
        "ROS domain {}, namespace {}",
        config.domain_id, config.namespace
    );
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
            activity: ros.activity.watch(),
        },
        robot,
        map,
        costmaps: ros.costmaps.clone(),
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
    /// What the mission file at `path` (includes also resolved in `include_path`) needs,
    /// from loading it without a robot; its problems when it does not load.
    pub fn of_file(
        path: &std::path::Path,
        include_path: &[std::path::PathBuf],
    ) -> Result<Self, crate::mission::diagnostic::Diagnostics> {
        let env = crate::mission::catalog::offline_env();
        let (_, mission) = crate::mission::load::load_with(
            path,
            include_path,
            &crate::mission::catalog::standard(),
            &env,
            None,
        )?;
        Ok(Self::of(&mission))
    }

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
/// made on a tokio task (at most one per [`STATUS_PERIOD`], when the run's status or the
/// robot's tool/clean feedback changed) and handed to a thread of its own through a one-slot
/// mailbox, so a slow DDS writer delays only the next document and never the mission. Each
/// document also goes to `tap` when given (`serve`'s action feedback).
pub fn publish_status(
    backend: &Ros2Backend,
    events: EventReceiver,
    tap: Option<tokio::sync::watch::Sender<String>>,
) -> StatusTask {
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
    let (docs_tx, docs) = tokio::sync::watch::channel(String::new());
    let follow =
        crate::viewer::publish::follow_run(events, Some(clock()), STATUS_PERIOD, move |j| {
            docs_tx.send_replace(j);
        });
    let outbox = mailbox.clone();
    let merge = tokio::spawn(merge_activity(
        docs,
        backend.activity.clone(),
        move |doc: String| {
            if let Some(tap) = &tap {
                tap.send_replace(doc.clone());
            }
            outbox.put(doc);
        },
    ));
    StatusTask {
        follow,
        merge,
        mailbox,
        done: thread.ok().map(|_| done_rx),
        subscribers: backend.status.clone(),
    }
}

/// Sends each status document of `docs` to `sink` with the robot's tool/clean feedback as
/// `robot_action` (null while neither runs), again when that feedback changes, at most once
/// per [`STATUS_PERIOD`]; ends after the last document.
async fn merge_activity(
    mut docs: tokio::sync::watch::Receiver<String>,
    mut activity: tokio::sync::watch::Receiver<Option<RobotActivity>>,
    mut sink: impl FnMut(String),
) {
    let mut robot_alive = true;
    loop {
        tokio::select! {
            changed = docs.changed() => if changed.is_err() { break },
            changed = activity.changed(), if robot_alive => robot_alive = changed.is_ok(),
        }
        let doc = docs.borrow_and_update().clone();
        if doc.is_empty() {
            continue;
        }
        let now = activity.borrow_and_update().clone();
        sink(with_activity(&doc, now.as_ref()));
        tokio::time::sleep(STATUS_PERIOD).await;
    }
}

/// `doc` (a status document) with `robot_action` set to `activity`.
fn with_activity(doc: &str, activity: Option<&RobotActivity>) -> String {
    let Ok(serde_json::Value::Object(mut fields)) = serde_json::from_str(doc) else {
        return doc.to_string();
    };
    let value = serde_json::to_value(activity).unwrap_or(serde_json::Value::Null);
    fields.insert(ROBOT_ACTION_FIELD.into(), value);
    serde_json::Value::Object(fields).to_string()
}

/// The status publishing of a run; [`StatusTask::finish`] sends the last document.
pub struct StatusTask {
    follow: tokio::task::JoinHandle<()>,
    merge: tokio::task::JoinHandle<()>,
    mailbox: Arc<Mailbox>,
    done: Option<std::sync::mpsc::Receiver<u64>>,
    subscribers: Arc<StatusPublisher>,
}

impl StatusTask {
    /// Waits (bounded) until the final status has been published, and a moment for matched
    /// subscribers to receive it.
    pub async fn finish(self) {
        let _ = tokio::time::timeout(STATUS_FLUSH, self.follow).await;
        let _ = tokio::time::timeout(STATUS_FLUSH, self.merge).await;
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
        assert_eq!(c.costmaps, [roomtour_adapters::ros2::DEFAULT_COSTMAP]);
        let c = config(&args(|a| {
            a.ros_costmaps = vec![
                "global_costmap/costmap".into(),
                "local_costmap/costmap".into(),
            ]
        }))
        .unwrap();
        assert_eq!(c.costmaps.len(), 2);
        let c = config(&args(|a| a.ros_pose_from_tf = true)).unwrap();
        assert!(c.pose_from_tf);
        assert_eq!(c.detections[0].topic, DEFAULT_DETECTION.1);
    }

    #[test]
    fn tool_and_clean_options_rename_the_actions_and_set_the_radius() {
        let c = config(&args(|_| {})).unwrap();
        assert_eq!(c.topics, roomtour_adapters::ros2::Topics::default());
        let c = config(&args(|a| {
            a.ros_change_tool_action = Some("arm/change".into());
            a.ros_clean_action = Some("/vac/clean".into());
            a.ros_clean_radius = Some(0.4);
        }))
        .unwrap();
        assert_eq!(c.topics.change_tool, "arm/change");
        assert_eq!(c.topics.clean, "/vac/clean");
        assert_eq!(c.clean_radius_m, 0.4);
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
            (
                args(|a| a.ros_clean_radius = Some(-1.0)),
                "--ros-clean-radius",
            ),
            (
                args(|a| a.ros_clean_action = Some(" ".into())),
                "--ros-clean-action",
            ),
        ] {
            let e = config(&a).unwrap_err();
            assert!(matches!(e, CliError::Input(_)), "{e}");
            assert!(e.to_string().contains(needle), "{e}");
        }
    }

    #[test]
    fn the_tool_and_clean_feedback_joins_the_status_document() {
        let act = RobotActivity {
            action: "clean".into(),
            phase: None,
            progress: Some(0.5),
        };
        let doc: serde_json::Value =
            serde_json::from_str(&with_activity(r#"{"phase":"running"}"#, Some(&act))).unwrap();
        assert_eq!(doc["phase"], "running");
        assert_eq!(doc[ROBOT_ACTION_FIELD]["action"], "clean");
        assert_eq!(doc[ROBOT_ACTION_FIELD]["progress"], 0.5);
        let doc: serde_json::Value =
            serde_json::from_str(&with_activity(r#"{"phase":"running"}"#, None)).unwrap();
        assert!(doc[ROBOT_ACTION_FIELD].is_null());
    }

    #[tokio::test(start_paused = true)]
    async fn every_document_and_feedback_change_is_sent_until_the_run_ends() {
        let (docs_tx, docs) = tokio::sync::watch::channel(String::new());
        let (act_tx, act) = tokio::sync::watch::channel(None);
        let sent = Arc::new(Mutex::new(Vec::new()));
        let out = sent.clone();
        let task = tokio::spawn(merge_activity(docs, act, move |d| {
            out.lock().unwrap().push(d)
        }));
        docs_tx.send_replace(r#"{"seq":1}"#.into());
        tokio::time::sleep(STATUS_PERIOD * 2).await;
        act_tx.send_replace(Some(RobotActivity {
            action: "change_tool".into(),
            phase: Some("gripping".into()),
            progress: None,
        }));
        tokio::time::sleep(STATUS_PERIOD * 2).await;
        docs_tx.send_replace(r#"{"seq":2}"#.into());
        drop(docs_tx);
        task.await.unwrap();
        let sent = sent.lock().unwrap();
        assert_eq!(sent.len(), 3, "{sent:?}");
        assert!(sent[1].contains("gripping") && sent[1].contains(r#""seq":1"#));
        assert!(sent[2].contains(r#""seq":2"#));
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
