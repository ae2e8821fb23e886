//! Connecting to the robot's ROS graph: one node with the action clients (Nav2's
//! `navigate_to_pose`, roomtour's `change_tool` and `clean`) and the map, pose, detection and
//! status endpoints, all running on the caller's tokio runtime.

use std::pin::pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use futures::StreamExt;
use roomtour_robot::{Cleaner, Clock, Pose2D, Robot, ToolChanger};
use ros2_client::action::ActionClient;
use ros2_client::{
    ActionTypeName, Context, ContextOptions, Message, Name, Node, NodeName, NodeOptions,
    QosProfile, Subscription,
};
use tokio::runtime::Handle;
use tokio::sync::{broadcast, watch};
use tokio::task::JoinHandle;
use tracing::warn;

use super::activity::ActivityBoard;
use super::config::Ros2Config;
use super::costmap::Costmaps;
use super::detector::{KnownFrames, Placement, Ros2Detector};
use super::drops::DropCounter;
use super::error::Ros2Error;
use super::goal_client::GoalClient;
use super::inflated_map::{self, Endpoints};
use super::map::{LatestMap, Ros2MapSource, grid_from_msg};
use super::messages::{
    OccupancyGridMsg, OccupancyGridUpdate, PoseArray, PoseWithCovarianceStamped, TfMessage,
    type_names,
};
use super::mission_server::MissionServer;
use super::navigator::Ros2Navigator;
use super::node::NodeHandle;
use super::pose::{LatestPose, Ros2PoseSource, StampedPose, pose_from_msg};
use super::qos;
use super::status::StatusPublisher;
use super::tf::TfBuffer;
use super::tools::{Ros2Cleaner, Ros2ToolChanger};

/// The longest tf history a moving frame may keep, seconds (the per-edge sample cap bounds the
/// memory anyway; a window longer than this is a unit mistake).
const MAX_TF_WINDOW_S: f64 = 3600.0;

/// How many detections a slow subscriber may lag behind before it misses some.
const DETECTION_BUFFER: usize = 256;

/// How often at most the costmaps' silence is checked.
const SILENCE_CHECK: std::time::Duration = std::time::Duration::from_secs(1);

/// The inflated-map services and publisher ([`inflated_map`]).
fn inflated_map_endpoints(node: &mut Node, config: &Ros2Config) -> Result<Endpoints, Ros2Error> {
    let t = &config.topics;
    let ns = &config.namespace;
    let get_map = node
        .create_server(
            config.service_mapping,
            &parse_name(ns, "topics.get_inflated_map", &t.get_inflated_map)?,
            &type_names::get_map(),
            qos::services(),
            qos::services(),
        )
        .map_err(|e| Ros2Error::create(format!("service {}", t.get_inflated_map), e))?;
    let check_points = node
        .create_server(
            config.service_mapping,
            &parse_name(ns, "topics.check_points", &t.check_points)?,
            &type_names::check_points(),
            qos::services(),
            qos::services(),
        )
        .map_err(|e| Ros2Error::create(format!("service {}", t.check_points), e))?;
    let topic = node
        .create_topic(
            &parse_name(ns, "topics.inflated_map", &t.inflated_map)?,
            type_names::occupancy_grid(),
            &qos::latched(),
        )
        .map_err(|e| Ros2Error::create(format!("topic {}", t.inflated_map), e))?;
    let publisher = node
        .create_publisher(&topic, None)
        .map_err(|e| Ros2Error::create(format!("publisher on {}", t.inflated_map), e))?;
    Ok(Endpoints {
        get_map,
        check_points,
        publisher,
        names: [
            t.get_inflated_map.clone(),
            t.check_points.clone(),
            t.inflated_map.clone(),
        ],
    })
}

/// The ROS 2 side of a robot: every part roomtour drives over ROS 2.
#[derive(Debug, Clone)]
pub struct Ros2Robot {
    /// Nav2's `navigate_to_pose`.
    pub navigator: Arc<Ros2Navigator>,
    /// The robot's `change_tool` action.
    pub tools: Arc<Ros2ToolChanger>,
    /// The robot's `clean` action.
    pub cleaner: Arc<Ros2Cleaner>,
    /// The static map on `map`.
    pub map: Arc<Ros2MapSource>,
    /// The robot's pose: AMCL's on `amcl_pose`, or tf's `map ← base_link` with
    /// [`Ros2Config::pose_from_tf`].
    pub pose: Arc<Ros2PoseSource>,
    /// Detections from the PoseArray topics.
    pub detector: Arc<Ros2Detector>,
    /// The status publisher on `roomtour/status`.
    pub status: Arc<StatusPublisher>,
    /// The `RunMission` action server, with [`Ros2Config::serve_missions`].
    pub missions: Option<Arc<MissionServer>>,
    /// The feedback of the running `change_tool` or `clean` goal.
    pub activity: ActivityBoard,
    /// The costmap layers and the live inflated map they feed and the inflated-map services
    /// answer from: attach the mission's map with [`Costmaps::attach`].
    pub costmaps: Arc<Costmaps>,
}

/// `name` resolved in `namespace` as ROS does: absolute names stay, relative ones go inside the
/// namespace. (Done here because ros2-client 0.12 turns a relative name in the root namespace
/// into `rt//name`, which no ROS peer matches.)
pub fn resolve_name(namespace: &str, name: &str) -> String {
    if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("{}/{name}", namespace.trim_end_matches('/'))
    }
}

fn parse_name(namespace: &str, field: &str, name: &str) -> Result<Name, Ros2Error> {
    Name::parse(&resolve_name(namespace, name)).map_err(|e| Ros2Error::BadName {
        field: field.to_owned(),
        name: name.to_owned(),
        reason: e.to_string(),
    })
}

pub(super) fn subscribe<M: Message + 'static>(
    node: &mut Node,
    namespace: &str,
    field: &str,
    name: &str,
    type_name: ros2_client::MessageTypeName,
    qos: &QosProfile,
) -> Result<Subscription<M>, Ros2Error> {
    let topic = node
        .create_topic(&parse_name(namespace, field, name)?, type_name, qos)
        .map_err(|e| Ros2Error::create(format!("topic {name}"), e))?;
    node.create_subscription::<M>(&topic, None)
        .map_err(|e| Ros2Error::create(format!("subscription to {name}"), e))
}

/// The node `config` names, on a DDS participant of its domain, with the task spinning its
/// discovery (on `rt`).
pub(super) fn start_node(
    config: &Ros2Config,
    rt: &Handle,
) -> Result<(Node, JoinHandle<()>), Ros2Error> {
    let context = Context::with_options(ContextOptions::new().domain_id(config.domain_id))
        .map_err(|e| Ros2Error::create("the DDS participant", e))?;
    let node_name =
        NodeName::new(&config.namespace, &config.node_name).map_err(|e| Ros2Error::BadName {
            field: "namespace/node_name".into(),
            name: format!("{}/{}", config.namespace, config.node_name),
            reason: e.to_string(),
        })?;
    let mut node = context
        .new_node(
            node_name,
            NodeOptions::new().start_parameter_services(false),
        )
        .map_err(|e| Ros2Error::create("the ROS node", e))?;
    let spinner = node
        .spinner()
        .map_err(|e| Ros2Error::create("the node's spinner", e))?;
    let task = rt.spawn(async move {
        if let Err(e) = spinner.spin().await {
            warn!(error = %e, "ROS 2 discovery spinner stopped");
        }
    });
    Ok((node, task))
}

/// An action client of `name` (config field `field`), typed `type_name`.
pub(super) fn action_client<G, R, F>(
    node: &mut Node,
    config: &Ros2Config,
    field: &str,
    name: &str,
    type_name: &ActionTypeName,
) -> Result<ActionClient<G, R, F>, Ros2Error>
where
    G: Message + Clone + 'static,
    R: Message + Clone + 'static,
    F: Message + 'static,
{
    node.create_action_client(
        config.service_mapping,
        &parse_name(&config.namespace, field, name)?,
        type_name,
        qos::action_client(),
    )
    .map_err(|e| Ros2Error::create(format!("action client {name}"), e))
}

/// Runs `on_message` for every message of `sub` until the task is aborted.
pub(super) fn spawn_reader<M, F>(
    rt: &Handle,
    sub: Subscription<M>,
    topic: String,
    mut on_message: F,
) -> JoinHandle<()>
where
    M: Message + Send + Sync + 'static,
    F: FnMut(M) + Send + 'static,
{
    rt.spawn(async move {
        let mut stream = pin!(sub.async_stream());
        while let Some(item) = stream.next().await {
            match item {
                Ok((msg, _info)) => on_message(msg),
                Err(e) => warn!(%topic, error = %e, "unreadable message"),
            }
        }
    })
}

impl Ros2Robot {
    /// Creates the node and all endpoints. Does not wait for any peer: the parts wait (with
    /// their deadlines) when used. Must be called inside a tokio runtime.
    pub fn connect(config: &Ros2Config) -> Result<Self, Ros2Error> {
        let rt = Handle::try_current().map_err(|_| Ros2Error::NoRuntime)?;
        let window = config.tf_window_s;
        if !(window.is_finite() && window > 0.0 && window <= MAX_TF_WINDOW_S) {
            return Err(Ros2Error::BadConfig {
                field: "tf_window_s".into(),
                reason: format!("{window}: expected seconds in (0, {MAX_TF_WINDOW_S}]"),
            });
        }
        let (mut node, spinner) = start_node(config, &rt)?;
        let mut tasks = vec![spinner];

        let topics = &config.topics;
        let nav_client = action_client(
            &mut node,
            config,
            "topics.navigate_to_pose",
            &topics.navigate_to_pose,
            &type_names::navigate_to_pose(),
        )?;
        let tool_client = action_client(
            &mut node,
            config,
            "topics.change_tool",
            &topics.change_tool,
            &type_names::change_tool(),
        )?;
        let clean_client = action_client(
            &mut node,
            config,
            "topics.clean",
            &topics.clean,
            &type_names::clean(),
        )?;

        let map_sub = subscribe::<OccupancyGridMsg>(
            &mut node,
            &config.namespace,
            "topics.map",
            &topics.map,
            type_names::occupancy_grid(),
            &qos::latched(),
        )?;
        let (map_tx, map_rx) = watch::channel::<LatestMap>(None);
        tasks.push(spawn_reader(&rt, map_sub, topics.map.clone(), move |msg| {
            map_tx.send_replace(Some(grid_from_msg(&msg).map(Arc::new)));
        }));

        let (pose_tx, pose_rx) = watch::channel::<LatestPose>(None);
        let pose_tx = Arc::new(pose_tx);
        let pose_topic = if config.pose_from_tf {
            format!(
                "{} ({} <- {})",
                topics.tf, config.map_frame, config.base_frame
            )
        } else {
            let pose_sub = subscribe::<PoseWithCovarianceStamped>(
                &mut node,
                &config.namespace,
                "topics.amcl_pose",
                &topics.amcl_pose,
                type_names::pose_with_covariance_stamped(),
                &qos::latched(),
            )?;
            let (map_frame, pose_tx) = (config.map_frame.clone(), pose_tx.clone());
            tasks.push(spawn_reader(
                &rt,
                pose_sub,
                topics.amcl_pose.clone(),
                move |msg| {
                    pose_tx.send_replace(Some(pose_from_msg(&msg, &map_frame)));
                },
            ));
            topics.amcl_pose.clone()
        };

        let tf = Arc::new(Mutex::new(TfBuffer::new(config.tf_window_s)));
        let tf_refused = Arc::new(DropCounter::default());
        // With `pose_from_tf`, every tf message updates the pose from map ← base.
        let tf_pose = config.pose_from_tf.then(|| {
            (
                pose_tx.clone(),
                config.map_frame.clone(),
                config.base_frame.clone(),
            )
        });
        for (field, name, is_static, qos) in [
            ("topics.tf", &topics.tf, false, qos::tf()),
            (
                "topics.tf_static",
                &topics.tf_static,
                true,
                qos::tf_static(),
            ),
        ] {
            let sub = subscribe::<TfMessage>(
                &mut node,
                &config.namespace,
                field,
                name,
                type_names::tf_message(),
                &qos,
            )?;
            let (tf, refused, topic) = (tf.clone(), tf_refused.clone(), name.clone());
            let tf_pose = tf_pose.clone();
            tasks.push(spawn_reader(
                &rt,
                sub,
                name.clone(),
                move |msg: TfMessage| {
                    let mut tf = tf.lock().unwrap_or_else(PoisonError::into_inner);
                    let errors = tf.add_message(&msg, is_static);
                    if let Some(first) = errors.first() {
                        let n = u64::try_from(errors.len()).unwrap_or(u64::MAX);
                        refused.record("transforms", &topic, n, &first.to_string());
                    }
                    if let Some((pose_tx, map, base)) = &tf_pose {
                        // Until tf connects base to map there is no pose yet (the source waits).
                        if let Ok((stamp, map_from_base)) = tf.lookup_stamped(map, base, 0.0) {
                            let pose = Pose2D::from_isometry3(&map_from_base);
                            pose_tx.send_replace(Some(Ok(StampedPose { stamp, pose })));
                        }
                    }
                },
            ));
        }

        let thresholds = config.cost_thresholds;
        if !(1..=100).contains(&thresholds.inscribed)
            || !(thresholds.inscribed..=100).contains(&thresholds.lethal)
        {
            return Err(Ros2Error::BadConfig {
                field: "cost_thresholds".into(),
                reason: format!(
                    "inscribed {} / lethal {}: expected 1 <= inscribed <= lethal <= 100",
                    thresholds.inscribed, thresholds.lethal
                ),
            });
        }
        let costmaps = Arc::new(Costmaps::new(
            &config.costmaps,
            thresholds,
            &config.map_frame,
        ));
        for (i, name) in config.costmaps.iter().enumerate() {
            let sub = subscribe::<OccupancyGridMsg>(
                &mut node,
                &config.namespace,
                &format!("costmaps[{i}]"),
                name,
                type_names::occupancy_grid(),
                &qos::latched(),
            )?;
            let (c, buffer, source) = (costmaps.clone(), tf.clone(), name.clone());
            tasks.push(spawn_reader(&rt, sub, name.clone(), move |msg| {
                c.on_costmap(&source, msg, &buffer);
            }));
            let updates = format!("{name}_updates");
            let sub = subscribe::<OccupancyGridUpdate>(
                &mut node,
                &config.namespace,
                &format!("costmaps[{i}] (_updates)"),
                &updates,
                type_names::occupancy_grid_update(),
                &qos::costmap_updates(),
            )?;
            let (c, buffer, source) = (costmaps.clone(), tf.clone(), name.clone());
            tasks.push(spawn_reader(&rt, sub, updates, move |msg| {
                c.on_update(&source, &msg, &buffer);
            }));
        }
        let silence = config.deadlines.costmap_silence;
        let c = costmaps.clone();
        tasks.push(rt.spawn(async move {
            let mut tick = tokio::time::interval(silence.min(SILENCE_CHECK));
            loop {
                tick.tick().await;
                c.report_silent(silence);
            }
        }));
        let endpoints = inflated_map_endpoints(&mut node, config)?;
        tasks.extend(inflated_map::spawn(
            &rt,
            endpoints,
            costmaps.clone(),
            tf.clone(),
        ));

        let enabled = Arc::new(AtomicBool::new(false));
        let (det_tx, _) = broadcast::channel(DETECTION_BUFFER);
        let placement = Placement {
            frames: Arc::new(KnownFrames {
                map_frame: config.map_frame.clone(),
                base_frame: config.base_frame.clone(),
                sensors: config.sensor_frames.clone(),
            }),
            tf,
            drops: Arc::new(DropCounter::default()),
        };
        for (i, d) in config.detections.iter().enumerate() {
            let sub = subscribe::<PoseArray>(
                &mut node,
                &config.namespace,
                &format!("detections[{i}].topic"),
                &d.topic,
                type_names::pose_array(),
                &qos::detections(),
            )?;
            let (enabled, tx, placement, pose) = (
                enabled.clone(),
                det_tx.clone(),
                placement.clone(),
                pose_rx.clone(),
            );
            let (label, topic) = (d.label.clone(), d.topic.clone());
            tasks.push(spawn_reader(
                &rt,
                sub,
                d.topic.clone(),
                move |msg: PoseArray| {
                    if !enabled.load(Ordering::SeqCst) {
                        return;
                    }
                    let robot = pose
                        .borrow()
                        .as_ref()
                        .and_then(|p| p.as_ref().ok())
                        .map(|p| p.pose);
                    for d in placement.place(&msg, &label, &topic, robot) {
                        // No receivers is fine: nobody is listening right now.
                        drop(tx.send(d));
                    }
                },
            ));
        }

        let status_topic = node
            .create_topic(
                &parse_name(&config.namespace, "topics.status", &topics.status)?,
                type_names::string(),
                &qos::latched(),
            )
            .map_err(|e| Ros2Error::create(format!("topic {}", topics.status), e))?;
        let status_pub = node
            .create_publisher(&status_topic, None)
            .map_err(|e| Ros2Error::create(format!("publisher on {}", topics.status), e))?;

        let mission_server = if config.serve_missions {
            let name = parse_name(&config.namespace, "topics.run_mission", &topics.run_mission)?;
            let server = node
                .create_action_server(
                    config.service_mapping,
                    &name,
                    &type_names::run_mission(),
                    qos::action_server(),
                )
                .map_err(|e| {
                    Ros2Error::create(format!("action server {}", topics.run_mission), e)
                })?;
            Some((
                ros2_client::action::AsyncActionServer::new(server),
                resolve_name(&config.namespace, &topics.run_mission),
            ))
        } else {
            None
        };

        let handle = Arc::new(NodeHandle { node, tasks });
        let activity = ActivityBoard::default();
        let missions = mission_server.map(|(server, name)| {
            Arc::new(MissionServer {
                server,
                name,
                _node: handle.clone(),
            })
        });
        let deadlines = &config.deadlines;
        Ok(Self {
            navigator: Arc::new(Ros2Navigator {
                goals: GoalClient::new(
                    nav_client,
                    &topics.navigate_to_pose,
                    deadlines,
                    handle.clone(),
                ),
                map_frame: config.map_frame.clone(),
                behavior_tree: config.behavior_tree.clone(),
            }),
            tools: Arc::new(Ros2ToolChanger {
                goals: GoalClient::new(tool_client, &topics.change_tool, deadlines, handle.clone()),
                activity: activity.clone(),
            }),
            cleaner: Arc::new(Ros2Cleaner {
                goals: GoalClient::new(clean_client, &topics.clean, deadlines, handle.clone()),
                map_frame: config.map_frame.clone(),
                radius_m: config.clean_radius_m,
                activity: activity.clone(),
            }),
            map: Arc::new(Ros2MapSource {
                latest: map_rx,
                topic: topics.map.clone(),
                deadline: config.deadlines.map,
                _node: handle.clone(),
            }),
            pose: Arc::new(Ros2PoseSource {
                latest: pose_rx,
                topic: pose_topic,
                deadline: config.deadlines.pose,
                _node: handle.clone(),
            }),
            detector: Arc::new(Ros2Detector {
                enabled,
                tx: det_tx,
                labels: config.detections.iter().map(|d| d.label.clone()).collect(),
                drops: placement.drops,
                _node: handle.clone(),
            }),
            status: Arc::new(StatusPublisher {
                publisher: status_pub,
                topic: topics.status.clone(),
                node: handle,
            }),
            missions,
            activity,
            costmaps,
        })
    }

    /// A [`Robot`] whose navigation, map, pose and detection run over ROS 2, with the tool
    /// changer, cleaner and clock given: for robots whose tools are not driven through
    /// roomtour's `change_tool` / `clean` actions ([`Ros2Robot::mission_robot`] uses those).
    pub fn into_robot(
        self,
        tools: Arc<dyn ToolChanger>,
        cleaner: Arc<dyn Cleaner>,
        clock: Arc<dyn Clock>,
    ) -> Robot {
        Robot {
            navigator: self.navigator,
            map: self.map,
            pose: self.pose,
            detector: self.detector,
            tools,
            cleaner,
            clock,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Ros2Config, Ros2Error, Ros2Robot, resolve_name};

    #[tokio::test]
    async fn a_bad_tf_window_is_refused_before_any_socket_opens() {
        for window in [0.0, -1.0, f64::NAN, 1e9] {
            let config = Ros2Config {
                tf_window_s: window,
                ..Ros2Config::default()
            };
            match Ros2Robot::connect(&config) {
                Err(Ros2Error::BadConfig { field, .. }) => assert_eq!(field, "tf_window_s"),
                other => panic!("{window}: {other:?}"),
            }
        }
    }

    #[test]
    fn names_resolve_like_ros() {
        assert_eq!(resolve_name("/", "map"), "/map");
        assert_eq!(resolve_name("/robot1", "map"), "/robot1/map");
        assert_eq!(resolve_name("/robot1/", "a/b"), "/robot1/a/b");
        assert_eq!(resolve_name("/robot1", "/map"), "/map");
    }
}
