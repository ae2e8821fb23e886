//! Several simulated robots in one world ([`Fleet`]): one [`Simulator`] per robot (its own
//! pose, body, camera and recorder) joined by a [`FleetLink`] that holds what they share — one
//! simulated clock run as a discrete-event scheduler, the robots' discs (each robot is an
//! obstacle for the others), the tool wagon (one robot at a time), the dirt cleaned so far and
//! the robot-loss fault. A robot whose mission ended is docked at its start, out of the
//! others' way; a lost robot is taken out of the world.
//!
//! **Time.** A robot's action asks for `dt` simulated seconds ([`FleetLink::advance`]) and
//! waits; the clock moves only when no robot is running, to the earliest pending wake-up, and
//! wakes exactly that robot (ties by robot index). So only one robot runs at a time once time
//! passes, in an order fixed by the simulated times alone: the same seed replays the same fleet
//! run exactly. Before their first wait (time zero) the robots run side by side; nothing has
//! moved yet then.

use std::collections::{BTreeSet, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{Clock, Pose2D};
use tokio::sync::Notify;
use tokio_util::sync::CancellationToken;

use super::clock::{Interrupted, SimClock, SimSpeed, wall_time};
use super::floor::{Floor, passable_mask};
use super::world::{MAX_FLEET_ROBOTS, World, default_robot_name, robot_number};
use super::{SimConfig, SimError, SimReport, Simulator};

/// Clearance kept between two robots' discs when one drives towards the other, m.
pub const ROBOT_CLEARANCE_M: f64 = 0.05;
/// Gap between the discs of two default start positions, m.
pub const START_GAP_M: f64 = 0.3;
/// A default start is on open floor: no obstacle within this many robot radii (plus twice
/// the clearance), so a robot standing there leaves another room to pass.
const OPEN_RADII: f64 = 3.0;

/// Called when a robot is lost: its index, the simulated time, and every robot's pose
/// (`None` for robots out of the world).
pub type LossHandler = Box<dyn Fn(usize, f64, &[Option<Pose2D>]) + Send + Sync>;

/// Where a robot is in the scheduler.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Computing (holds the clock still).
    Running,
    /// Waiting for the clock to reach this time (ns).
    Waiting(u64),
    /// Waiting for the tool wagon.
    Parked,
    /// Its mission ended.
    Done,
}

/// The scheduler's and the shared world's state, behind one lock never held across an await.
struct FleetState {
    phase: Vec<Phase>,
    lost: Vec<bool>,
    /// Every robot's pose; `None` once lost.
    poses: Vec<Option<Pose2D>>,
    /// Where each robot is stepping to now (it holds both discs until it arrives).
    targets: Vec<Option<Pose2D>>,
    /// The robot a robot's navigation is blocked by now, if any.
    blocked_by: Vec<Option<usize>>,
    /// The route each robot drives now (empty when standing).
    routes: Vec<Vec<(f64, f64)>>,
    /// The robot at the wagon, and who waits for it in order.
    wagon: Option<usize>,
    wagon_queue: VecDeque<usize>,
    /// Pairs overlapping now (to count each overlap once) and overlaps counted.
    overlapping: BTreeSet<(usize, usize)>,
    overlaps: u32,
    /// Where cleaning actions cleaned, in order (each robot applies the ones it has not).
    cleaned: Vec<(f64, f64)>,
    /// Simulated seconds each robot spent in actions (driving, standing for work).
    busy_s: Vec<f64>,
    /// When each robot's mission ended.
    finished_s: Vec<Option<f64>>,
    /// When each robot was lost.
    lost_at_s: Vec<Option<f64>>,
}

/// What the robots of one fleet share (see the module documentation).
pub struct FleetLink {
    pub(crate) clock: Arc<SimClock>,
    names: Vec<String>,
    radius_m: f64,
    /// Scheduled loss: robot and time (ns).
    loss: Option<(usize, u64)>,
    state: Mutex<FleetState>,
    turns: Vec<Notify>,
    on_loss: Mutex<Option<LossHandler>>,
}

/// What the scheduler asks to do once its lock is released.
enum Effect {
    Wake(usize),
    Lost(usize, f64, Vec<Option<Pose2D>>),
}

fn ns(seconds: f64) -> u64 {
    // Saturates: 2^64 ns is 584 years of simulated time.
    (seconds.max(0.0) * 1e9).round() as u64
}

impl FleetLink {
    fn lock(&self) -> MutexGuard<'_, FleetState> {
        // Every update keeps the state consistent before it can panic.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The robots' names, in fleet order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Sets what runs when a robot is lost (re-auction its rooms, stop its mission). It runs
    /// inside the scheduler, at the loss's simulated time, before any robot moves on.
    pub fn on_loss(&self, handler: LossHandler) {
        *self.on_loss.lock().unwrap_or_else(PoisonError::into_inner) = Some(handler);
    }

    /// Whether robot `robot` is lost.
    pub fn is_lost(&self, robot: usize) -> bool {
        self.lock().lost.get(robot).copied().unwrap_or(true)
    }

    /// Every robot's pose now (`None` once lost).
    pub fn poses(&self) -> Vec<Option<Pose2D>> {
        self.lock().poses.clone()
    }

    /// Footprint overlaps counted so far.
    pub fn overlaps(&self) -> u32 {
        self.lock().overlaps
    }

    /// Seconds robot `robot` spent in actions.
    pub fn busy_s(&self, robot: usize) -> f64 {
        self.lock().busy_s.get(robot).copied().unwrap_or(0.0)
    }

    /// When robot `robot`'s mission ended, if it did.
    pub fn finished_s(&self, robot: usize) -> Option<f64> {
        self.lock().finished_s.get(robot).copied().flatten()
    }

    /// When robot `robot` was lost, if it was.
    pub fn lost_at_s(&self, robot: usize) -> Option<f64> {
        self.lock().lost_at_s.get(robot).copied().flatten()
    }

    /// Robot `robot`'s mission ended: it no longer holds the clock, and it is docked (no
    /// longer an obstacle for the others).
    pub fn finish(&self, robot: usize) {
        let effects = {
            let mut s = self.lock();
            let Some(phase) = s.phase.get_mut(robot) else {
                return;
            };
            *phase = Phase::Done;
            s.finished_s[robot] = Some(self.clock.now());
            // Docked at its start: out of the others' way (a parked robot would block a
            // door or an inspection pose for the rest of the run).
            s.poses[robot] = None;
            s.targets[robot] = None;
            s.blocked_by[robot] = None;
            s.routes[robot].clear();
            if s.wagon == Some(robot) {
                self.pass_wagon(&mut s);
            }
            s.wagon_queue.retain(|&r| r != robot);
            self.dispatch(&mut s)
        };
        self.apply(effects);
    }

    /// Lets `dt` simulated seconds pass for robot `robot`: it waits until the clock gets
    /// there and it is its turn. A cancellation ends the wait at the current time (still in
    /// turn); a loss ends it with [`Interrupted`].
    pub(crate) async fn advance(
        &self,
        robot: usize,
        dt: f64,
        cancel: &CancellationToken,
    ) -> Result<(), Interrupted> {
        if cancel.is_cancelled() || self.is_lost(robot) {
            return Err(Interrupted);
        }
        let from = self.clock.now_ns();
        let effects = {
            let mut s = self.lock();
            s.phase[robot] = Phase::Waiting(from.saturating_add(ns(dt)));
            self.dispatch(&mut s)
        };
        self.apply(effects);
        let cancelled = self.wait_turn(robot, cancel).await;
        if let SimSpeed::Factor(k) = self.clock.speed() {
            let passed = self.clock.now_ns().saturating_sub(from) as f64 * 1e-9;
            tokio::time::sleep(wall_time(passed, k)).await;
        }
        let mut s = self.lock();
        s.busy_s[robot] += self.clock.now_ns().saturating_sub(from) as f64 * 1e-9;
        if cancelled || s.lost[robot] {
            Err(Interrupted)
        } else {
            Ok(())
        }
    }

    /// Waits until robot `robot` runs again; returns whether it was cancelled meanwhile (then
    /// it waits for the current time instead of its wake-up).
    async fn wait_turn(&self, robot: usize, cancel: &CancellationToken) -> bool {
        let mut cancelled = false;
        loop {
            let turn = self.turns[robot].notified();
            tokio::pin!(turn);
            turn.as_mut().enable();
            if self.lock().phase[robot] == Phase::Running {
                return cancelled;
            }
            tokio::select! {
                biased;
                () = &mut turn => {}
                () = cancel.cancelled(), if !cancelled => {
                    cancelled = true;
                    let now = self.clock.now_ns();
                    let effects = {
                        let mut s = self.lock();
                        if let Phase::Waiting(t) = s.phase[robot] {
                            s.phase[robot] = Phase::Waiting(t.min(now));
                        }
                        self.dispatch(&mut s)
                    };
                    self.apply(effects);
                }
            }
        }
    }

    /// Takes the tool wagon for robot `robot`, waiting while another robot uses it.
    pub(crate) async fn take_wagon(
        &self,
        robot: usize,
        cancel: &CancellationToken,
    ) -> Result<(), Interrupted> {
        let effects = {
            let mut s = self.lock();
            if s.wagon.is_none() || s.wagon == Some(robot) {
                s.wagon = Some(robot);
                return Ok(());
            }
            s.wagon_queue.push_back(robot);
            s.phase[robot] = Phase::Parked;
            self.dispatch(&mut s)
        };
        self.apply(effects);
        // A robot waiting for the wagon is woken when it gets it; a cancel leaves the queue.
        loop {
            let turn = self.turns[robot].notified();
            tokio::pin!(turn);
            turn.as_mut().enable();
            {
                let s = self.lock();
                if s.phase[robot] == Phase::Running {
                    return if s.wagon == Some(robot) {
                        Ok(())
                    } else {
                        Err(Interrupted)
                    };
                }
            }
            tokio::select! {
                biased;
                () = &mut turn => {}
                () = cancel.cancelled() => {
                    let now = self.clock.now_ns();
                    let effects = {
                        let mut s = self.lock();
                        s.wagon_queue.retain(|&r| r != robot);
                        if s.phase[robot] == Phase::Parked {
                            s.phase[robot] = Phase::Waiting(now);
                        }
                        self.dispatch(&mut s)
                    };
                    self.apply(effects);
                    // Back in turn at the current time, then out.
                    let _ = self.wait_turn(robot, &CancellationToken::new()).await;
                    return Err(Interrupted);
                }
            }
        }
    }

    /// Robot `robot` is done with the wagon: the next in the queue gets it.
    pub(crate) fn release_wagon(&self, robot: usize) {
        let mut s = self.lock();
        if s.wagon == Some(robot) {
            self.pass_wagon(&mut s);
        }
    }

    fn pass_wagon(&self, s: &mut FleetState) {
        s.wagon = s.wagon_queue.pop_front();
        if let Some(next) = s.wagon {
            // It goes on at the current time, in turn.
            s.phase[next] = Phase::Waiting(self.clock.now_ns());
        }
    }

    /// Gives the clock to the next robot when none runs: a due loss first, else the earliest
    /// wake-up (ties by index).
    fn dispatch(&self, s: &mut FleetState) -> Vec<Effect> {
        let mut effects = Vec::new();
        loop {
            if s.phase.contains(&Phase::Running) {
                return effects;
            }
            let next = s
                .phase
                .iter()
                .enumerate()
                .filter_map(|(i, p)| match p {
                    Phase::Waiting(t) => Some((*t, i)),
                    _ => None,
                })
                .min();
            let loss = self
                .loss
                .filter(|&(r, _)| !s.lost[r] && s.phase[r] != Phase::Done);
            match (next, loss) {
                (_, Some((r, at))) if next.is_none_or(|(t, _)| at <= t) => {
                    self.clock.set_ns(at);
                    s.lost[r] = true;
                    s.poses[r] = None;
                    s.targets[r] = None;
                    s.routes[r].clear();
                    s.lost_at_s[r] = Some(at as f64 / 1e9);
                    s.wagon_queue.retain(|&q| q != r);
                    if s.wagon == Some(r) {
                        self.pass_wagon(s);
                    }
                    s.phase[r] = Phase::Running;
                    effects.push(Effect::Lost(r, at as f64 / 1e9, s.poses.clone()));
                    effects.push(Effect::Wake(r));
                }
                (Some((t, r)), _) => {
                    self.clock.set_ns(t);
                    s.phase[r] = Phase::Running;
                    effects.push(Effect::Wake(r));
                }
                (None, _) => return effects,
            }
        }
    }

    fn apply(&self, effects: Vec<Effect>) {
        for e in effects {
            match e {
                Effect::Wake(r) => self.turns[r].notify_one(),
                Effect::Lost(r, at, poses) => {
                    let handler = self.on_loss.lock().unwrap_or_else(PoisonError::into_inner);
                    if let Some(h) = handler.as_ref() {
                        h(r, at, &poses);
                    }
                }
            }
        }
    }

    /// Records robot `robot` at `pose` and counts a new overlap of its disc with another's.
    pub(crate) fn moved(&self, robot: usize, pose: Pose2D) {
        let mut s = self.lock();
        if s.lost[robot] {
            return;
        }
        s.poses[robot] = Some(pose);
        s.targets[robot] = None;
        let touch = 2.0 * self.radius_m - 1e-6;
        for other in 0..s.poses.len() {
            if other == robot {
                continue;
            }
            let pair = (robot.min(other), robot.max(other));
            let overlap = s.poses[other].is_some_and(|p| p.distance(&pose) < touch);
            if overlap {
                if s.overlapping.insert(pair) {
                    s.overlaps += 1;
                }
            } else {
                s.overlapping.remove(&pair);
            }
        }
    }

    /// The robot whose disc robot `robot` would come too close to by driving from `from` to
    /// `to` (closer than two radii plus `clearance` and getting closer, to where it stands or
    /// to where it is stepping), if any. When there is none, `to` is held for the robot until
    /// it gets there.
    pub(crate) fn blocker(
        &self,
        robot: usize,
        from: Pose2D,
        to: Pose2D,
        clearance: f64,
    ) -> Option<usize> {
        let mut s = self.lock();
        let keep = 2.0 * self.radius_m + clearance;
        let near = |p: &Pose2D| {
            let d = p.distance(&to);
            d < keep && d < p.distance(&from) - 1e-9
        };
        let blocker = (0..s.poses.len()).find(|&other| {
            other != robot
                && s.poses[other].is_some()
                && (s.poses[other].as_ref().is_some_and(near)
                    || s.targets[other].as_ref().is_some_and(near))
        });
        if blocker.is_none() {
            // The step is taken: its end is held until the robot gets there.
            s.targets[robot] = Some(to);
        }
        blocker
    }

    /// Robot `robot`'s step was cut short: it no longer holds its end.
    pub(crate) fn step_cut(&self, robot: usize) {
        self.lock().targets[robot] = None;
    }

    /// Notes whom robot `robot` is blocked by (or `None`).
    pub(crate) fn set_blocked(&self, robot: usize, by: Option<usize>) {
        self.lock().blocked_by[robot] = by;
    }

    /// Whether robot `other` is blocked by robot `robot` now.
    pub(crate) fn blocks(&self, robot: usize, other: usize) -> bool {
        self.lock().blocked_by.get(other).copied().flatten() == Some(robot)
    }

    /// Publishes the route robot `robot` drives now.
    pub(crate) fn set_route(&self, robot: usize, route: Vec<(f64, f64)>) {
        self.lock().routes[robot] = route;
    }

    /// Robot `other`'s route and pose now.
    pub(crate) fn route_of(&self, other: usize) -> (Option<Pose2D>, Vec<(f64, f64)>) {
        let s = self.lock();
        (s.poses[other], s.routes[other].clone())
    }

    /// The discs of every other robot in the world: centre and radius.
    pub(crate) fn other_discs(&self, robot: usize) -> Vec<(f64, f64, f64)> {
        let s = self.lock();
        s.poses
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != robot)
            .filter_map(|(_, p)| p.map(|p| (p.x, p.y, self.radius_m)))
            .collect()
    }

    /// Records a cleaning at (`x`, `y`) for the others' dirt.
    pub(crate) fn cleaned_at(&self, x: f64, y: f64) {
        self.lock().cleaned.push((x, y));
    }

    /// Cleanings since `seen` (and the new count).
    pub(crate) fn cleaned_since(&self, seen: usize) -> (Vec<(f64, f64)>, usize) {
        let s = self.lock();
        (
            s.cleaned.get(seen..).unwrap_or(&[]).to_vec(),
            s.cleaned.len(),
        )
    }
}

/// A robot's place in its fleet.
#[derive(Clone)]
pub(crate) struct Member {
    pub(crate) link: Arc<FleetLink>,
    pub(crate) index: usize,
}

/// Several robots in one simulated world (see the module documentation).
pub struct Fleet {
    link: Arc<FleetLink>,
    robots: Vec<Simulator>,
}

impl std::fmt::Debug for Fleet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fleet")
            .field("robots", &self.link.names)
            .finish_non_exhaustive()
    }
}

impl Fleet {
    /// A fleet in `world` on `map`: the world's `robots:` when it names some (then `count`
    /// must be `None` or their number), else `count` robots named `r1`, `r2`... Robots without
    /// a start stand near the world's start, in robot order, each on the open floor cell (no
    /// obstacle within three robot radii, so that a robot standing there leaves room to pass)
    /// nearest to it along the floor, whose disc keeps [`START_GAP_M`] from every robot placed
    /// before; on any floor cell when no open one is left.
    pub fn new(
        map: OccupancyGrid,
        world: World,
        config: SimConfig,
        count: Option<usize>,
    ) -> Result<Self, SimError> {
        let bad = |field: &str, message: String| SimError::World {
            field: field.to_string(),
            message,
        };
        let n = match (world.robots.len(), count) {
            (0, Some(n)) => n,
            (0, None) => 1,
            (k, None) => k,
            (k, Some(n)) if k == n => k,
            (k, Some(n)) => {
                return Err(bad(
                    "robots",
                    format!("the world names {k} robots but --robots asks for {n}"),
                ));
            }
        };
        if n == 0 || n > MAX_FLEET_ROBOTS {
            return Err(bad(
                "robots",
                format!("{n} robots; a fleet has 1 to {MAX_FLEET_ROBOTS}"),
            ));
        }
        world
            .validate()
            .map_err(|(field, message)| SimError::World { field, message })?;
        let names: Vec<String> = if world.robots.is_empty() {
            (0..n).map(default_robot_name).collect()
        } else {
            world.robots.iter().map(|r| r.name.clone()).collect()
        };
        let loss = match &world.failures.robot_loss {
            None => None,
            Some(l) => {
                let index = names.iter().position(|name| *name == l.robot);
                let Some(index) = index.or_else(|| {
                    robot_number(&l.robot).filter(|&i| world.robots.is_empty() && i < n)
                }) else {
                    return Err(bad(
                        "failures.robot_loss.robot",
                        format!(
                            "\"{}\" is not a robot of this fleet ({})",
                            l.robot,
                            names.join(", ")
                        ),
                    ));
                };
                Some((index, ns(l.at_s)))
            }
        };
        let starts = starts(&map, &world, n)?;
        let radius_m = world.robot.radius_m;
        let link = Arc::new(FleetLink {
            clock: Arc::new(SimClock::new(config.speed)),
            names,
            radius_m,
            loss,
            state: Mutex::new(FleetState {
                phase: vec![Phase::Running; n],
                lost: vec![false; n],
                poses: starts.iter().copied().map(Some).collect(),
                targets: vec![None; n],
                blocked_by: vec![None; n],
                routes: vec![Vec::new(); n],
                wagon: None,
                wagon_queue: VecDeque::new(),
                overlapping: BTreeSet::new(),
                overlaps: 0,
                cleaned: Vec::new(),
                busy_s: vec![0.0; n],
                finished_s: vec![None; n],
                lost_at_s: vec![None; n],
            }),
            turns: (0..n).map(|_| Notify::new()).collect(),
            on_loss: Mutex::new(None),
        });
        let seed = config.seed.unwrap_or(world.seed);
        let mut robots = Vec::with_capacity(n);
        for (i, start) in starts.iter().enumerate() {
            let mut own = world.clone();
            own.start = Some(super::StartPose {
                x: start.x,
                y: start.y,
                yaw: start.yaw,
            });
            if let Some(camera) = world.robots.get(i).and_then(|r| r.camera) {
                own.robot.camera = camera;
            }
            own.robots.clear();
            own.failures.robot_loss = None;
            let own_config = SimConfig {
                speed: config.speed,
                // Robot 1 draws as a lone robot would; the others from their own streams.
                seed: Some(seed.wrapping_add((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))),
            };
            let member = Member {
                link: link.clone(),
                index: i,
            };
            robots.push(Simulator::build(
                map.clone(),
                own,
                own_config,
                Some(member),
            )?);
        }
        Ok(Self { link, robots })
    }

    /// The robots' simulators, in fleet order.
    pub fn robots(&self) -> &[Simulator] {
        &self.robots
    }

    /// What the robots share (scheduler, discs, wagon, loss).
    pub fn link(&self) -> &Arc<FleetLink> {
        &self.link
    }

    /// The simulated clock all robots share.
    pub fn clock(&self) -> Arc<SimClock> {
        self.link.clock.clone()
    }

    /// What the fleet did so far: path and counts summed over the robots, coverage of the
    /// union of what their cameras saw, dirt found or cleaned by any robot; the trajectory is
    /// robot 1's (each robot's own is in its [`Simulator::report`]).
    pub fn report(&self) -> SimReport {
        let reports: Vec<SimReport> = self.robots.iter().map(Simulator::report).collect();
        // A fleet has at least one robot (Fleet::new refuses none).
        let mut total = reports[0].clone();
        total.sim_time_s = self.link.clock.now();
        for r in reports.iter().skip(1) {
            total.path_length_m += r.path_length_m;
            total.camera_frames += r.camera_frames;
            total.detections += r.detections;
            for (sum, add) in [
                (&mut total.navigation, r.navigation),
                (&mut total.tool_changes, r.tool_changes),
                (&mut total.cleaning, r.cleaning),
            ] {
                sum.goals += add.goals;
                sum.succeeded += add.succeeded;
                sum.aborted += add.aborted;
                sum.canceled += add.canceled;
            }
        }
        let (seen, floor) = self.seen_cells();
        total.floor_cells = floor.iter().filter(|f| **f).count();
        total.floor_cells_seen = seen.iter().zip(&floor).filter(|(s, f)| **s && **f).count();
        total.coverage = if total.floor_cells == 0 {
            1.0
        } else {
            total.floor_cells_seen as f64 / total.floor_cells as f64
        };
        let truths: Vec<_> = self.robots.iter().map(|r| r.ground_truth().dirt).collect();
        let spots = truths.first().map_or(0, Vec::len);
        total.dirt_detected = (0..spots)
            .filter(|&k| truths.iter().any(|t| t[k].detections > 0))
            .count();
        total.dirt_cleaned = (0..spots)
            .filter(|&k| truths.iter().any(|t| t[k].cleaned_at_s.is_some()))
            .count();
        total
    }

    /// The union of the cells the robots' cameras saw, and the floor coverage counts (robot
    /// 1's reachable floor), in image order.
    pub fn seen_cells(&self) -> (Vec<bool>, Vec<bool>) {
        // A fleet has at least one robot (Fleet::new refuses none).
        let (mut seen, floor) = self.robots[0].seen_cells();
        for r in self.robots.iter().skip(1) {
            for (s, o) in seen.iter_mut().zip(r.seen_cells().0) {
                *s |= o;
            }
        }
        (seen, floor)
    }
}

/// Every robot's start: its own, else near the world's start (see [`Fleet::new`]).
fn starts(map: &OccupancyGrid, world: &World, n: usize) -> Result<Vec<Pose2D>, SimError> {
    let radius = world.robot.radius_m;
    let floor = Floor::compute(map, world.start.map(|s| s.pose()), radius)
        .ok_or(SimError::NoFreeSpace { radius_m: radius })?;
    let own: Vec<Option<Pose2D>> = (0..n)
        .map(|i| world.robots.get(i).and_then(|r| r.start).map(|s| s.pose()))
        .collect();
    let gap = 2.0 * radius + START_GAP_M;
    for (i, a) in own.iter().enumerate() {
        let Some(a) = a else { continue };
        if map
            .cell_at(a.x, a.y)
            .is_none_or(|(c, r)| !map.is_free(c, r))
        {
            return Err(SimError::World {
                field: format!("robots[{i}].start"),
                message: format!("({:.2}, {:.2}) is not on a free cell of the map", a.x, a.y),
            });
        }
        if let Some(j) = (0..i).find(|&j| own[j].is_some_and(|b| b.distance(a) < 2.0 * radius)) {
            return Err(SimError::World {
                field: format!("robots[{i}].start"),
                message: format!(
                    "the robot would overlap robot {} (`robots[{j}]`): starts must be at least {:.2} m apart",
                    j + 1,
                    2.0 * radius
                ),
            });
        }
    }
    let mut placed: Vec<Pose2D> = own.iter().flatten().copied().collect();
    let mut out = Vec::with_capacity(n);
    let (w, h) = (map.width(), map.height());
    let mut order: Option<Vec<usize>> = None;
    let mut open = None;
    for (i, o) in own.iter().enumerate() {
        if let Some(p) = o {
            out.push(*p);
            continue;
        }
        // The passable cells in breadth-first order from the start, made once.
        let cells = order.get_or_insert_with(|| bfs_order(map, &floor, w, h));
        let open = open.get_or_insert_with(|| {
            passable_mask(map, OPEN_RADII * radius + 2.0 * ROBOT_CLEARANCE_M)
        });
        let yaw = floor.start.yaw;
        let free_of_others = |k: usize| {
            let (x, y) = map.cell_center(k % w, k / w);
            let p = Pose2D::new(x, y, yaw);
            placed.iter().all(|q| q.distance(&p) >= gap).then_some(p)
        };
        // Open floor first (a robot standing there leaves room to pass), any floor else.
        let spot = cells
            .iter()
            .filter(|&&k| open.get(k))
            .find_map(|&k| free_of_others(k))
            .or_else(|| cells.iter().find_map(|&k| free_of_others(k)));
        let Some(p) = spot else {
            return Err(SimError::World {
                field: "robots".into(),
                message: format!(
                    "no free spot for robot {} near the start: the reachable floor holds fewer than {n} robots {gap:.2} m apart",
                    i + 1
                ),
            });
        };
        placed.push(p);
        out.push(p);
    }
    Ok(out)
}

/// The passable cells reachable from the start, breadth first (4-connected).
fn bfs_order(map: &OccupancyGrid, floor: &Floor, w: usize, h: usize) -> Vec<usize> {
    let Some((c, r)) = map.cell_at(floor.start.x, floor.start.y) else {
        return Vec::new();
    };
    let start = r * w + c;
    let mut seen = vec![false; w * h];
    let mut queue = VecDeque::from([start]);
    seen[start] = true;
    let mut out = Vec::new();
    while let Some(i) = queue.pop_front() {
        if floor.passable.get(i) {
            out.push(i);
        }
        let (c, r) = (i % w, i / w);
        let next = [
            (c > 0).then(|| i - 1),
            (c + 1 < w).then(|| i + 1),
            (r > 0).then(|| i - w),
            (r + 1 < h).then(|| i + w),
        ];
        for j in next.into_iter().flatten() {
            // Through free cells, so a start in the inflated zone still finds the floor.
            if !seen[j] && map.cells()[j].is_free() {
                seen[j] = true;
                queue.push_back(j);
            }
        }
    }
    out
}
