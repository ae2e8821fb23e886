//! `roomtour fleet FLEET.yaml`: one building's rooms shared among robots that each run
//! `roomtour serve --nav ros2` in their own ROS 2 namespace.
//!
//! The fleet file is checked first ([`fleet_file`]); then the map is segmented once, its
//! rooms checksum computed ([`rooms_checksum`]), and the rooms split among the robots from
//! their starts (least makespan, [`fleet::allocate`]). Each robot gets one `RunMission` goal
//! over DDS naming the mission file, with its rooms and the checksum as `parameters`; its
//! feedback (the status document) gives progress lines and the robot's pose. When a robot's
//! goal ends without success (aborted, rejected, or its server silent or gone from the ROS
//! graph), its unfinished rooms are split again among the robots still working, from where
//! they last were, and sent as new goals (after the goal each is running). Ctrl-C cancels
//! every goal.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use roomtour_adapters::ros2::messages::RunMissionGoal;
use roomtour_adapters::ros2::{
    MissionClient, MissionEnd, RobotEndpoints, Ros2Config, Topics, resolve_name,
};
use roomtour_behaviors::fleet::selection::rooms_checksum;
use roomtour_behaviors::fleet::{self, FleetProblem};
use roomtour_behaviors::inflation::{InflatedMap, InflationOptions};
use roomtour_behaviors::segmentation::{self, Room};
use roomtour_behaviors::tour::TourOptions;
use roomtour_behaviors::tour::matrix::path_matrix;
use roomtour_robot::Pose2D;
use serde::Serialize;
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

use super::CliError;
use super::fleet_file::{self, Fleet};
use crate::output::fleet_report::{FleetReport, FleetRobotReport, Reallocation};
use crate::output::report::RoomStatus;

/// The name of the dispatcher's ROS 2 node.
const NODE_NAME: &str = "roomtour_fleet";
/// The outcome of a mission, or a fleet, that did all it was given.
const SUCCEEDED: &str = "succeeded";
/// A robot that dropped out.
const LOST: &str = "lost";
/// A room status: inspected by some robot.
const INSPECTED: &str = RoomStatus::Inspected.as_str();
/// A room status: no robot could get into it.
const UNREACHABLE: &str = RoomStatus::Unreachable.as_str();

/// Arguments of `roomtour fleet`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The fleet file (robots, map, mission).
    pub fleet: PathBuf,
    /// Check the fleet file and print the rooms and the map's rooms checksum; send nothing.
    #[arg(long)]
    pub check: bool,
    /// Write the fleet report (JSON) here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// The ROS 2 domain id of the robots.
    #[arg(long, value_name = "ID", default_value_t = 0)]
    pub ros_domain: u16,
    /// Seconds to wait for each robot's `RunMission` server and first pose, and for the
    /// answer to a goal.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    pub ros_timeout: f64,
    /// A robot whose server sends neither feedback nor status for this many seconds during
    /// its goal is lost (a server that leaves the ROS graph is lost at once).
    #[arg(long, value_name = "SECONDS", default_value_t = 15.0)]
    pub ros_silence: f64,
}

/// Where one room of the fleet stands.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct RoomOutcome {
    id: u32,
    /// `inspected`, `unreachable` or `not_inspected`.
    status: String,
    /// The robot that inspected it (or last had it).
    robot: Option<String>,
}

/// One robot's mission as its server reported it.
#[derive(Debug, Clone, Serialize)]
struct MissionRecord {
    robot: String,
    rooms: Vec<u32>,
    outcome: String,
    outcome_reason: String,
    /// The robot's run report (`roomtour run --report`'s document), when it sent one.
    report: Option<serde_json::Value>,
}

/// What `--report` writes.
#[derive(Debug, Clone, Serialize)]
struct FleetRunReport {
    outcome: String,
    map_checksum: String,
    method: String,
    rooms: Vec<RoomOutcome>,
    fleet: FleetReport,
    missions: Vec<MissionRecord>,
}

/// A robot's share of the rooms as its feedback tells it.
#[derive(Debug, Default)]
struct Share {
    /// The rooms of the goal it runs now (empty when idle).
    current: Vec<u32>,
    /// Goals to send after the current one.
    queue: VecDeque<Vec<u32>>,
    /// Rooms inspected, in the order they were.
    inspected: Vec<u32>,
    /// Rooms it found no way into.
    unreachable: BTreeSet<u32>,
    pose: Option<Pose2D>,
    path_m: f64,
}

impl Share {
    /// Moves to `pose`, adding the step to the driven distance.
    fn moved_to(&mut self, pose: Pose2D) {
        if let Some(p) = self.pose {
            self.path_m += (pose.x - p.x).hypot(pose.y - p.y);
        }
        self.pose = Some(pose);
    }

    /// Rooms given to it and not finished.
    fn unfinished(&self) -> Vec<u32> {
        self.current
            .iter()
            .chain(self.queue.iter().flatten())
            .copied()
            .filter(|r| !self.inspected.contains(r) && !self.unreachable.contains(r))
            .collect()
    }

    /// Records rooms of its current goal newly inspected or found unreachable; the room ids
    /// and what happened, for progress lines.
    fn take_statuses(&mut self, statuses: &BTreeMap<u32, String>) -> Vec<(u32, &'static str)> {
        let mut news = Vec::new();
        for (&id, status) in statuses {
            if !self.current.contains(&id) {
                continue;
            }
            if status == INSPECTED && !self.inspected.contains(&id) {
                self.inspected.push(id);
                news.push((id, INSPECTED));
            } else if status == UNREACHABLE && self.unreachable.insert(id) {
                news.push((id, UNREACHABLE));
            }
        }
        news
    }
}

/// A robot as the dispatcher follows it.
struct Member {
    name: String,
    client: Arc<MissionClient>,
    share: Share,
    busy_s: f64,
    finish_s: f64,
    lost: Option<(f64, String)>,
    outcome: String,
}

impl Member {
    fn working(&self) -> bool {
        self.lost.is_none()
    }
}

/// What the goal tasks tell the dispatcher.
enum Event {
    Feedback(usize, String),
    Ended(usize, MissionEnd, Duration),
}

/// The static parts of a fleet run: the map's rooms and what allocation needs.
struct Building {
    rooms: Vec<Room>,
    inflated: InflatedMap,
    tour: TourOptions,
    speed_mps: f64,
    work_s_per_m2: f64,
}

impl Building {
    fn room(&self, id: u32) -> Option<&Room> {
        self.rooms.iter().find(|r| r.id == id)
    }

    /// Splits `rooms` among robots at `starts`: per robot the room ids in visiting order,
    /// and the rooms none reaches.
    fn split(
        &self,
        starts: &[(f64, f64)],
        rooms: &[u32],
    ) -> Result<(Vec<Vec<u32>>, Vec<u32>), String> {
        let picked: Vec<&Room> = rooms.iter().filter_map(|&id| self.room(id)).collect();
        let mut points = starts.to_vec();
        points.extend(picked.iter().map(|r| (r.centre[0], r.centre[1])));
        let pm =
            path_matrix(&self.inflated, &points, self.tour.matrix).map_err(|e| e.to_string())?;
        let work = picked
            .iter()
            .map(|r| r.area_m2 * self.work_s_per_m2)
            .collect();
        let problem = FleetProblem::new(pm.matrix, starts.len(), work, self.speed_mps)
            .map_err(|e| e.to_string())?;
        let a = fleet::allocate(&problem, fleet::exact::MAX_ROOMS);
        let ids = |v: &[usize]| v.iter().map(|&i| picked[i].id).collect::<Vec<u32>>();
        Ok((
            a.tours.iter().map(|t| ids(&t.rooms)).collect(),
            ids(&a.unreachable),
        ))
    }
}

fn seconds(field: &str, s: f64) -> Result<Duration, CliError> {
    if s.is_finite() && s > 0.0 && s <= 3600.0 {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(CliError::Input(format!(
            "{field} {s}: expected seconds in (0, 3600]"
        )))
    }
}

/// Runs `roomtour fleet`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let timeout = seconds("--ros-timeout", args.ros_timeout)?;
    let silence = seconds("--ros-silence", args.ros_silence)?;
    let fleet = fleet_file::load(&args.fleet).map_err(|d| {
        for p in d.iter() {
            eprintln!("{p}");
        }
        let n = d.len();
        CliError::Input(format!(
            "{}: {n} error{} found; nothing was sent",
            args.fleet.display(),
            if n == 1 { "" } else { "s" }
        ))
    })?;
    let seg = segmentation::segment(&fleet.map, fleet.method);
    if seg.rooms.is_empty() {
        return Err(CliError::Input(format!(
            "{}: the map holds no room",
            fleet.map_path.display()
        )));
    }
    let checksum = rooms_checksum(&fleet.map, fleet.method);
    let ids: Vec<u32> = seg.rooms.iter().map(|r| r.id).collect();
    println!(
        "fleet: {} robots; map {}: {} rooms {:?} ({}), rooms checksum {checksum}",
        fleet.robots.len(),
        fleet.map_path.display(),
        ids.len(),
        ids,
        fleet.method.name()
    );
    if args.check {
        println!("{}: ok", args.fleet.display());
        return Ok(());
    }
    if let Some(path) = &args.report {
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty());
        if path.is_dir() || folder.is_some_and(|f| !f.is_dir()) {
            return Err(CliError::Input(format!(
                "--report {}: expected a file path in an existing folder",
                path.display()
            )));
        }
    }
    let inflated = InflatedMap::new(
        &fleet.map,
        InflationOptions {
            robot_radius: roomtour_robot::DEFAULT_ROBOT_RADIUS_M,
            ..InflationOptions::default()
        },
    )
    .map_err(|e| CliError::Input(format!("{}: {e}", fleet.map_path.display())))?;
    let building = Building {
        rooms: seg.rooms,
        inflated,
        tour: TourOptions::for_resolution(fleet.map.resolution()),
        speed_mps: fleet.speed_mps,
        work_s_per_m2: fleet.work_s_per_m2,
    };
    let mut config = Ros2Config {
        node_name: NODE_NAME.into(),
        domain_id: args.ros_domain,
        ..Ros2Config::default()
    };
    config.deadlines.discovery = timeout;
    config.deadlines.response = timeout;
    config.deadlines.server_silence = silence;
    let report = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start the runtime: {e}")))?
        .block_on(dispatch(&fleet, &building, &config, &checksum, timeout))?;
    if let Some(path) = &args.report {
        let json = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::Failed(format!("report: {e}")))?;
        std::fs::write(path, json + "\n")
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
    }
    print_summary(&report);
    if report.outcome == SUCCEEDED {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "fleet ended with outcome `{}`",
            report.outcome
        )))
    }
}

fn print_summary(r: &FleetRunReport) {
    let done = r.rooms.iter().filter(|x| x.status == INSPECTED).count();
    println!(
        "fleet outcome: {} — {done} of {} rooms inspected, makespan {:.1} s, {} reallocation(s)",
        r.outcome,
        r.rooms.len(),
        r.fleet.makespan_s,
        r.fleet.reallocations.len()
    );
    for robot in &r.fleet.robots {
        println!(
            "  {}: {} — rooms {:?}, {:.1} m, busy {:.1} s{}",
            robot.name,
            robot.outcome,
            robot.rooms,
            robot.path_length_m,
            robot.busy_s,
            robot
                .lost_at_s
                .map(|t| format!(", lost at {t:.1} s"))
                .unwrap_or_default()
        );
    }
}

/// The goal that sends `rooms` to a robot.
fn goal_for(fleet: &Fleet, robot: usize, rooms: &[u32], checksum: &str) -> RunMissionGoal {
    let mut parameters = fleet.robots[robot].parameters.clone();
    parameters.insert("rooms".into(), serde_json::json!(rooms));
    parameters.insert("map_checksum".into(), serde_json::json!(checksum));
    RunMissionGoal {
        mission: fleet.mission.clone(),
        map: String::new(),
        parameters: serde_json::Value::Object(parameters).to_string(),
        resume: false,
    }
}

/// Connects, allocates, sends the goals and follows them to the end.
async fn dispatch(
    fleet: &Fleet,
    building: &Building,
    config: &Ros2Config,
    checksum: &str,
    timeout: Duration,
) -> Result<FleetRunReport, CliError> {
    // The names `roomtour serve` offers by default, in each robot's namespace.
    let names = Topics::default();
    let endpoints: Vec<RobotEndpoints> = fleet
        .robots
        .iter()
        .map(|r| RobotEndpoints {
            run_mission: resolve_name(&r.namespace, &names.run_mission),
            amcl_pose: resolve_name(&r.namespace, &names.amcl_pose),
        })
        .collect();
    let clients = MissionClient::connect_all(config, &endpoints)
        .map_err(|e| CliError::Failed(format!("ROS 2: {e}")))?;
    let started = Instant::now();
    let mut members: Vec<Member> = fleet
        .robots
        .iter()
        .zip(clients)
        .map(|(r, client)| Member {
            name: r.name.clone(),
            client: Arc::new(client),
            share: Share {
                pose: r.start.map(|[x, y]| Pose2D::new(x, y, 0.0)),
                ..Share::default()
            },
            busy_s: 0.0,
            finish_s: 0.0,
            lost: None,
            outcome: SUCCEEDED.into(),
        })
        .collect();
    // Every robot's server and start, at the same time.
    let found = futures::future::join_all(members.iter().map(|m| {
        let client = m.client.clone();
        let known = m.share.pose;
        async move {
            client.wait_for_server().await?;
            match known {
                Some(p) => Ok(p),
                None => client.first_pose(timeout).await.ok_or_else(|| {
                    format!(
                        "no pose on its amcl_pose within {} s and no start in the fleet file",
                        timeout.as_secs_f64()
                    )
                }),
            }
        }
    }))
    .await;
    for (m, f) in members.iter_mut().zip(found) {
        match f {
            Ok(p) => m.share.pose = Some(p),
            Err(why) => {
                println!("fleet: {}: not available: {why}", m.name);
                m.lost = Some((0.0, why));
                m.outcome = LOST.into();
            }
        }
    }
    let all: Vec<u32> = building.rooms.iter().map(|r| r.id).collect();
    let mut moves = Moves::default();
    let mut records = Vec::new();
    let (tx, mut rx) = mpsc::unbounded_channel();
    let stop = CancellationToken::new();
    let mut running = 0usize;
    let working: Vec<usize> = (0..members.len())
        .filter(|&i| members[i].working())
        .collect();
    if working.is_empty() {
        return Err(CliError::Failed(
            "no robot of the fleet is available".into(),
        ));
    }
    let starts: Vec<(f64, f64)> = working.iter().map(|&i| at(&members[i])).collect();
    let (tours, unreachable) = building
        .split(&starts, &all)
        .map_err(|e| CliError::Failed(format!("cannot split the rooms: {e}")))?;
    moves.never_reached.extend(unreachable);
    for (&i, rooms) in working.iter().zip(tours) {
        println!("fleet: {}: rooms {:?}", members[i].name, rooms);
        if !rooms.is_empty() {
            members[i].share.queue.push_back(rooms);
        }
    }
    for (i, m) in members.iter_mut().enumerate() {
        running += usize::from(send_next(fleet, m, i, checksum, &tx, &stop));
    }
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    let mut stopped = false;
    while running > 0 {
        let event = tokio::select! {
            e = rx.recv() => e,
            _ = &mut ctrl_c, if !stopped => {
                println!("fleet: Ctrl-C: canceling every goal");
                stopped = true;
                stop.cancel();
                continue;
            }
        };
        let Some(event) = event else { break };
        match event {
            Event::Feedback(i, doc) => on_feedback(&mut members[i], &doc, all.len()),
            Event::Ended(i, end, took) => {
                running -= 1;
                let now = started.elapsed().as_secs_f64();
                let m = &mut members[i];
                m.busy_s += took.as_secs_f64();
                m.finish_s = now;
                let (outcome, reason, report) = settle(m, &end, all.len());
                let orphans = m.share.unfinished();
                records.push(MissionRecord {
                    robot: m.name.clone(),
                    rooms: std::mem::take(&mut m.share.current),
                    outcome: outcome.clone(),
                    outcome_reason: reason.clone(),
                    report,
                });
                if stopped {
                    m.outcome = outcome;
                    m.share.queue.clear();
                    continue;
                }
                if matches!(end, MissionEnd::Succeeded(_)) {
                    println!("fleet: {}: mission succeeded", m.name);
                    running += usize::from(send_next(fleet, m, i, checksum, &tx, &stop));
                    continue;
                }
                // The robot let its rooms down: they go to the others.
                let why = format!("{} lost: {reason}", m.name);
                println!("fleet: {why}");
                m.share.queue.clear();
                m.lost = Some((now, reason));
                m.outcome = LOST.into();
                if orphans.is_empty() {
                    continue;
                }
                let receivers =
                    reauction(&mut members, i, &orphans, building, now, &why, &mut moves);
                for j in receivers {
                    if members[j].share.current.is_empty() {
                        running +=
                            usize::from(send_next(fleet, &mut members[j], j, checksum, &tx, &stop));
                    }
                }
            }
        }
    }
    let mut rooms = Vec::with_capacity(all.len());
    for &id in &all {
        let by = members.iter().find(|m| m.share.inspected.contains(&id));
        let (status, robot) = match by {
            Some(m) => (INSPECTED, Some(m.name.clone())),
            None => {
                let tried = members.iter().find(|m| m.share.unreachable.contains(&id));
                if tried.is_some() || moves.never_reached.contains(&id) {
                    (UNREACHABLE, tried.map(|m| m.name.clone()))
                } else {
                    ("not_inspected", None)
                }
            }
        };
        rooms.push(RoomOutcome {
            id,
            status: status.into(),
            robot,
        });
    }
    let outcome = if stopped {
        "preempted"
    } else if rooms.iter().all(|r| r.status != "not_inspected") {
        SUCCEEDED
    } else {
        "failed"
    };
    let robots: Vec<FleetRobotReport> = members
        .iter()
        .map(|m| FleetRobotReport {
            name: m.name.clone(),
            outcome: m.outcome.clone(),
            rooms: m.share.inspected.clone(),
            path_length_m: m.share.path_m,
            busy_s: m.busy_s,
            finish_s: m.finish_s,
            lost_at_s: m.lost.as_ref().map(|(t, _)| *t),
        })
        .collect();
    let makespan_s = robots.iter().map(|r| r.finish_s).fold(0.0, f64::max);
    Ok(FleetRunReport {
        outcome: outcome.into(),
        map_checksum: checksum.into(),
        method: fleet.method.name().into(),
        rooms,
        fleet: FleetReport {
            robots,
            makespan_s,
            reallocations: moves.reallocations,
            overlaps: None,
        },
        missions: records,
    })
}

/// Rooms moved between robots, and rooms no robot reaches.
#[derive(Debug, Default)]
struct Moves {
    reallocations: Vec<Reallocation>,
    never_reached: BTreeSet<u32>,
}

/// Splits `orphans`, the unfinished rooms of lost robot `from`, among the robots still
/// working, from where they are now: each one's share is queued and the moves recorded.
/// The robots that got rooms.
fn reauction(
    members: &mut [Member],
    from: usize,
    orphans: &[u32],
    building: &Building,
    now: f64,
    why: &str,
    moves: &mut Moves,
) -> Vec<usize> {
    let survivors: Vec<usize> = (0..members.len())
        .filter(|&j| members[j].working())
        .collect();
    if survivors.is_empty() {
        println!("fleet: no robot left for rooms {orphans:?}");
        return Vec::new();
    }
    let starts: Vec<(f64, f64)> = survivors.iter().map(|&j| at(&members[j])).collect();
    let (tours, unreachable) = match building.split(&starts, orphans) {
        Ok(s) => s,
        Err(e) => {
            println!("fleet: cannot split rooms {orphans:?} again: {e}");
            return Vec::new();
        }
    };
    moves.never_reached.extend(unreachable);
    let mut receivers = Vec::new();
    for (&j, rooms) in survivors.iter().zip(tours) {
        if rooms.is_empty() {
            continue;
        }
        let (from, to) = (members[from].name.clone(), members[j].name.clone());
        println!("fleet: rooms {rooms:?} of {from} go to {to}");
        moves
            .reallocations
            .extend(rooms.iter().map(|&room| Reallocation {
                room,
                from: from.clone(),
                to: to.clone(),
                at_s: now,
                reason: why.to_string(),
            }));
        members[j].share.queue.push_back(rooms);
        receivers.push(j);
    }
    receivers
}

/// Where a robot stands for allocation: its last pose (every working robot has one).
fn at(m: &Member) -> (f64, f64) {
    m.share.pose.map_or((0.0, 0.0), |p| (p.x, p.y))
}

/// Sends the robot's next queued goal, if it has one; whether it did.
fn send_next(
    fleet: &Fleet,
    m: &mut Member,
    i: usize,
    checksum: &str,
    tx: &mpsc::UnboundedSender<Event>,
    stop: &CancellationToken,
) -> bool {
    if !m.working() {
        return false;
    }
    let Some(rooms) = m.share.queue.pop_front() else {
        return false;
    };
    let goal = goal_for(fleet, i, &rooms, checksum);
    m.share.current = rooms;
    let (client, tx, cancel) = (m.client.clone(), tx.clone(), stop.child_token());
    tokio::spawn(async move {
        let t = Instant::now();
        let feedback_tx = tx.clone();
        let mut on_feedback = move |f: roomtour_adapters::ros2::messages::RunMissionFeedback| {
            // The dispatcher gone means the fleet is over: nothing to tell.
            let _ = feedback_tx.send(Event::Feedback(i, f.status));
        };
        let end = client.run(goal, &cancel, &mut on_feedback).await;
        let _ = tx.send(Event::Ended(i, end, t.elapsed()));
    });
    true
}

/// Takes in one status document of a robot's mission: its pose and the rooms it finished.
fn on_feedback(m: &mut Member, doc: &str, total: usize) {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(doc) else {
        return;
    };
    if let (Some(x), Some(y)) = (v["robot"]["x"].as_f64(), v["robot"]["y"].as_f64()) {
        let yaw = v["robot"]["yaw"].as_f64().unwrap_or(0.0);
        m.share.moved_to(Pose2D::new(x, y, yaw));
    }
    let statuses: BTreeMap<u32, String> = v["rooms"]
        .as_array()
        .map(|rooms| {
            rooms
                .iter()
                .filter_map(|r| {
                    let id = u32::try_from(r[0].as_u64()?).ok()?;
                    Some((id, r[1].as_str()?.to_string()))
                })
                .collect()
        })
        .unwrap_or_default();
    take_statuses(m, &statuses, total);
}

/// Takes in room statuses of `m`'s mission, printing a line per room it finished.
fn take_statuses(m: &mut Member, statuses: &BTreeMap<u32, String>, total: usize) {
    for (id, what) in m.share.take_statuses(statuses) {
        if what == INSPECTED {
            println!(
                "fleet: {}: room {id} inspected ({} of its rooms, {total} in the building)",
                m.name,
                m.share.inspected.len()
            );
        } else {
            println!("fleet: {}: room {id} {what}", m.name);
        }
    }
}

/// A goal's end for the record: outcome, reason and the run report; the report's room
/// statuses are taken in.
fn settle(
    m: &mut Member,
    end: &MissionEnd,
    total: usize,
) -> (String, String, Option<serde_json::Value>) {
    let result = match end {
        MissionEnd::Succeeded(r) => r.as_ref(),
        MissionEnd::Failed { result, .. } => result.as_ref(),
        _ => None,
    };
    let report: Option<serde_json::Value> =
        result.and_then(|r| serde_json::from_str(&r.report).ok());
    if let Some(rooms) = report.as_ref().and_then(|r| r["rooms"].as_array()) {
        let statuses: BTreeMap<u32, String> = rooms
            .iter()
            .filter_map(|r| {
                let id = u32::try_from(r["id"].as_u64()?).ok()?;
                Some((id, r["status"].as_str()?.to_string()))
            })
            .collect();
        take_statuses(m, &statuses, total);
    }
    let (outcome, reason) = match end {
        MissionEnd::Succeeded(_) => (SUCCEEDED.to_string(), String::new()),
        MissionEnd::Failed { result, message } => (
            result
                .as_ref()
                .map_or_else(|| "failed".to_string(), |r| r.outcome.clone()),
            message.clone(),
        ),
        MissionEnd::Rejected => (
            "rejected".into(),
            format!(
                "{} rejected the goal (a mission is running there)",
                m.client.action_name()
            ),
        ),
        MissionEnd::Lost(why) => (LOST.into(), why.clone()),
        MissionEnd::Canceled => ("preempted".into(), "canceled by the fleet".into()),
    };
    (outcome, reason, report)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use roomtour_behaviors::map::{LoadOptions, load_map};
    use roomtour_behaviors::segmentation::Method;

    /// The three-room map of the ROS 2 fleet test: rooms 1, 2, 3 from left to right.
    fn building() -> Building {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests/ros2/maps/three-rooms.yaml");
        let map = load_map(&path, &LoadOptions::default()).unwrap();
        let seg = segmentation::segment(&map, Method::default());
        Building {
            rooms: seg.rooms,
            inflated: InflatedMap::new(&map, InflationOptions::default()).unwrap(),
            tour: TourOptions::for_resolution(map.resolution()),
            speed_mps: fleet_file::DEFAULT_SPEED_MPS,
            work_s_per_m2: fleet::DEFAULT_WORK_S_PER_M2,
        }
    }

    #[test]
    fn rooms_go_to_the_robots_nearest_them_and_none_is_dropped() {
        let b = building();
        let (tours, unreachable) = b.split(&[(0.5, 2.0), (6.5, 2.0)], &[1, 3]).unwrap();
        assert_eq!(tours, vec![vec![1], vec![3]]);
        assert!(unreachable.is_empty());
        // A lost robot's room, split again among two survivors: one of them takes it.
        let (tours, _) = b.split(&[(0.5, 2.0), (6.5, 2.0)], &[2]).unwrap();
        assert_eq!(tours.iter().flatten().copied().collect::<Vec<_>>(), vec![2]);
        // A survivor walled in (its start on no free cell) gets nothing it cannot reach.
        let (tours, unreachable) = b.split(&[(-0.95, -0.45)], &[1, 2]).unwrap();
        assert_eq!(tours, vec![Vec::<u32>::new()]);
        assert_eq!(unreachable, vec![1, 2]);
    }

    #[test]
    fn a_robot_s_unfinished_rooms_are_its_goals_minus_what_it_did() {
        let statuses: BTreeMap<u32, String> = [
            (1, INSPECTED.to_string()),
            (2, UNREACHABLE.to_string()),
            (3, "visiting".into()),
            (9, INSPECTED.to_string()),
        ]
        .into_iter()
        .collect();
        let mut share = Share {
            current: vec![1, 2, 3],
            ..Share::default()
        };
        share.queue.push_back(vec![4]);
        // Room 9 is not its: not taken.
        assert_eq!(
            share.take_statuses(&statuses),
            vec![(1, INSPECTED), (2, UNREACHABLE)]
        );
        assert!(share.take_statuses(&statuses).is_empty(), "said twice");
        assert_eq!(share.inspected, vec![1]);
        assert_eq!(share.unfinished(), vec![3, 4]);
        share.moved_to(Pose2D::new(0.0, 0.0, 0.0));
        share.moved_to(Pose2D::new(3.0, 4.0, 0.0));
        assert_eq!(share.path_m, 5.0);
    }
}
