//! Puts a [`Scenario`] on a [`MockRobot`]: the scene (wagon, markers, dirt), the rules of
//! every action, injected detections, and the interventions (preempt, soft cancel).
//!
//! **Which goal is which.** The `Navigator` trait only sees a pose. The behaviours' `drive()`
//! emits a `goal` domain event (`{pose, purpose}`) on the executor's event stream right before
//! it sends the goal, synchronously, so when the goal reaches the mock the event is already
//! waiting in a receiver subscribed before the run started. The navigation rules read that
//! receiver (without waiting) to learn the purpose, and the `room_plan` write to learn which
//! room a pose lies in. This needs no change to the robot interface and no second channel:
//! the event is part of the behaviours' documented stream, so the mock sees exactly what a log
//! or a viewer sees.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use roomtour_adapters::mock::{
    DEFAULT_WAGON_REACH_M, MockRobot, MockScene, MockWagon, Reply, SceneObject, map_detection,
    robot_detection,
};
use roomtour_behaviors::mission::{GoalPurpose, RoomLabels, RoomPlan};
use roomtour_core::{Controller, EventKind, EventReceiver};
use roomtour_robot::{CleanError, Clock, Detection, NavError, Pose2D, RobotError, ToolError};

use super::Scenario;
use super::format::{Act, Frame, Injection, NavFailure, ReplyKind, Rule, Switch};

/// Reason given by a scripted failure that names none.
const SCRIPTED_FAILURE: &str = "scripted failure";
/// Default distance of an injected detection's `near` condition, metres.
const DEFAULT_NEAR_M: f64 = 1.0;

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // The tracked state stays usable even if a hook panicked while holding the lock.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// What the event stream has told about the goals so far.
struct Tracker {
    events: EventReceiver,
    purpose: Option<GoalPurpose>,
    labels: Option<RoomLabels>,
}

impl Tracker {
    /// Reads every event waiting (never waits).
    fn update(&mut self) {
        while let Some(ev) = self.events.try_recv() {
            match &ev.kind {
                EventKind::Domain { name, data } if name == "goal" => {
                    self.purpose = serde_json::from_value(data["purpose"].clone()).ok();
                }
                EventKind::Write { key, value, .. } if key == "room_plan" => {
                    if let Some(plan) = value.read::<RoomPlan>() {
                        self.labels = Some(plan.labels.clone());
                    }
                }
                _ => {}
            }
        }
    }

    fn room_at(&self, x: f64, y: f64) -> Option<u32> {
        self.labels.as_ref().map(|l| l.at(x, y))
    }
}

/// A scenario installed on a mock robot.
pub struct Scripted {
    mock: MockRobot,
    scenario: Scenario,
}

/// Whether `rule`'s call and times conditions let it answer call `index`; counts the use.
fn counted(rule: &Rule, index: usize, used: &AtomicUsize, matched: bool) -> bool {
    if !matched || rule.call.is_some_and(|n| n != index + 1) {
        return false;
    }
    match rule.times {
        Some(limit) => used
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| {
                (n < limit).then_some(n + 1)
            })
            .is_ok(),
        None => true,
    }
}

fn reply<O, E>(rule: &Rule, error: impl FnOnce(String) -> E) -> Reply<O, E> {
    let r = match rule.reply {
        ReplyKind::Succeed => Reply::succeed(),
        ReplyKind::Fail => Reply::fail(error(
            rule.reason
                .clone()
                .unwrap_or_else(|| SCRIPTED_FAILURE.into()),
        )),
        ReplyKind::Hang => Reply::hang(),
    };
    r.after(Duration::from_secs_f64(rule.after_s.unwrap_or(0.0)))
}

fn nav_error(rule: &Rule, goal: &Pose2D, reason: String) -> NavError {
    match rule.error.unwrap_or_default() {
        NavFailure::Failed => NavError::Failed {
            code: rule.code.unwrap_or(1),
            message: reason,
        },
        NavFailure::Unreachable => NavError::Unreachable {
            x: goal.x,
            y: goal.y,
        },
        NavFailure::Blocked => NavError::GoalBlocked {
            x: goal.x,
            y: goal.y,
        },
        NavFailure::Rejected => NavError::Rejected(reason),
        NavFailure::ServerLost => NavError::ServerLost(reason),
    }
}

impl Scripted {
    /// Scripts `mock` after `scenario`. `events` must be subscribed to the run before it
    /// starts (the navigation rules read the goals' purposes from it). Call inside the tokio
    /// runtime the mission runs on (timed detections are tasks).
    pub fn install(scenario: &Scenario, mock: &MockRobot, events: EventReceiver) -> Self {
        let spec = &scenario.spec;
        let tracker = Arc::new(Mutex::new(Tracker {
            events,
            purpose: None,
            labels: None,
        }));
        if let Some(speed) = spec.speed_m_s {
            let pose = Arc::clone(&mock.pose);
            mock.navigator.set_duration(move |goal| {
                let here = pose.current().unwrap_or_default();
                Duration::from_secs_f64(here.distance(goal) / speed)
            });
        }
        if let Some(s) = spec.tool_change_s {
            mock.tools.set_duration(move |_| Duration::from_secs_f64(s));
        }
        if let Some(s) = spec.clean_s {
            mock.cleaner
                .set_duration(move |_| Duration::from_secs_f64(s));
        }
        if let Some(reason) = &spec.map_fails {
            mock.map.set_error(RobotError::Unavailable(reason.clone()));
        }
        for rule in spec.navigate.iter().flatten().cloned() {
            let used = AtomicUsize::new(0);
            let tracker = Arc::clone(&tracker);
            mock.navigator.on_call(move |goal, index| {
                let mut t = lock(&tracker);
                t.update();
                let matched = rule.purpose.is_none_or(|p| t.purpose == Some(p))
                    && rule
                        .room
                        .is_none_or(|r| t.room_at(goal.x, goal.y) == Some(r))
                    && rule.region.is_none_or(|g| g.contains(goal.x, goal.y));
                drop(t);
                counted(&rule, index, &used, matched)
                    .then(|| reply(&rule, |reason| nav_error(&rule, goal, reason)))
            });
        }
        for rule in spec.change_tool.iter().flatten().cloned() {
            let used = AtomicUsize::new(0);
            mock.tools.on_call(move |tool, index| {
                let matched = rule.tool.as_ref().is_none_or(|t| t == tool);
                counted(&rule, index, &used, matched).then(|| reply(&rule, ToolError::Failed))
            });
        }
        for rule in spec.clean.iter().flatten().cloned() {
            let used = AtomicUsize::new(0);
            let tracker = Arc::clone(&tracker);
            mock.cleaner.on_call(move |goal, index| {
                let mut t = lock(&tracker);
                t.update();
                let matched = rule
                    .room
                    .is_none_or(|r| t.room_at(goal.x, goal.y) == Some(r))
                    && rule.region.is_none_or(|g| g.contains(goal.x, goal.y));
                drop(t);
                counted(&rule, index, &used, matched).then(|| reply(&rule, CleanError::Failed))
            });
        }
        for rule in spec.detector.iter().flatten().cloned() {
            let used = AtomicUsize::new(0);
            mock.detector.on_toggle(move |on, index| {
                let matched = rule.switch.is_none_or(|s| (s == Switch::On) == on)
                    && rule.call.is_none_or(|n| n == index + 1);
                let allowed = match rule.times {
                    Some(limit) => {
                        matched
                            && used
                                .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| {
                                    (n < limit).then_some(n + 1)
                                })
                                .is_ok()
                    }
                    None => matched,
                };
                allowed.then(|| {
                    RobotError::Unavailable(
                        rule.reason
                            .clone()
                            .unwrap_or_else(|| SCRIPTED_FAILURE.into()),
                    )
                })
            });
        }
        // The scene comes after the rules: scripted tool changes answer before the wagon.
        mock.add_scene(Arc::new(scene(scenario)));
        install_injections(scenario, mock);
        Self {
            mock: mock.clone(),
            scenario: scenario.clone(),
        }
    }

    /// Starts the interventions (preempts, soft cancels) of the scenario, and the preempt at
    /// its simulated-time limit, for the run that `controller` steers; `events` is a receiver
    /// subscribed before the run started.
    pub fn intervene(&self, controller: Controller, mut events: EventReceiver) {
        let limit = self.scenario.max_sim_time_s();
        let (stop, clock) = (controller.clone(), self.mock.clock.clone());
        tokio::spawn(async move {
            clock.sleep_until(limit).await;
            stop.preempt();
        });
        let list = self.scenario.spec.interventions.clone().unwrap_or_default();
        if list.is_empty() {
            return;
        }
        let mock = self.mock.clone();
        let act = move |act: Act| match act {
            Act::Preempt => controller.preempt(),
            Act::CancelState => {
                controller.cancel_state();
            }
            Act::SoftCancel => {
                mock.navigator.cancel_running();
                mock.tools.cancel_running();
                mock.cleaner.cancel_running();
            }
        };
        let act = Arc::new(act);
        let clock: Arc<dyn Clock> = self.mock.clock.clone();
        for v in list.iter().filter(|v| v.at_s.is_some()) {
            let (act, clock, what) = (Arc::clone(&act), Arc::clone(&clock), v.act);
            let at = v.at_s.unwrap_or(0.0) + v.after_s.unwrap_or(0.0);
            tokio::spawn(async move {
                clock.sleep_until(at).await;
                act(what);
            });
        }
        let watched: Vec<_> = list.into_iter().filter(|v| v.at_s.is_none()).collect();
        if watched.is_empty() {
            return;
        }
        tokio::spawn(async move {
            let mut seen = vec![0usize; watched.len()];
            while let Some(ev) = events.recv().await {
                for (i, v) in watched.iter().enumerate() {
                    let hit = match (&ev.kind, &v.on_enter, &v.on_event) {
                        (EventKind::Enter, Some(state), _) => path_ends_with(&ev.path, state),
                        (EventKind::Domain { name, .. }, _, Some(event)) => name == event,
                        _ => false,
                    };
                    if !hit {
                        continue;
                    }
                    seen[i] += 1;
                    if seen[i] != v.nth.unwrap_or(1) {
                        continue;
                    }
                    let after = v.after_s.unwrap_or(0.0);
                    if after > 0.0 {
                        let (act, what) = (Arc::clone(&act), v.act);
                        tokio::spawn(async move {
                            tokio::time::sleep(Duration::from_secs_f64(after)).await;
                            act(what);
                        });
                    } else {
                        act(v.act);
                    }
                }
            }
        });
    }
}

/// Whether state path `path` (`ROOT/A/B`) is `pattern` or ends with `/pattern`.
pub fn path_ends_with(path: &str, pattern: &str) -> bool {
    let pattern = pattern.trim_matches('/');
    path == pattern || path.ends_with(&format!("/{pattern}"))
}

/// The scene of `scenario`: dirt, markers and the wagon with its marker.
fn scene(scenario: &Scenario) -> MockScene {
    let spec = &scenario.spec;
    let mut objects: Vec<SceneObject> = spec
        .dirt
        .iter()
        .flatten()
        .map(|d| SceneObject::dirt(&d.label, d.x, d.y))
        .collect();
    objects.extend(
        spec.markers
            .iter()
            .flatten()
            .map(|m| SceneObject::marker(&m.label, Pose2D::new(m.x, m.y, m.yaw), m.z)),
    );
    let mut wagon = None;
    if let Some(w) = &spec.wagon {
        objects.push(SceneObject::marker(
            &w.marker,
            Pose2D::new(w.x, w.y, w.yaw),
            0.5,
        ));
        wagon = Some(MockWagon {
            x: w.x,
            y: w.y,
            tools: w.tools.clone(),
            reach_m: w.reach_m.unwrap_or(DEFAULT_WAGON_REACH_M),
        });
    }
    let mut full = MockScene::new(objects);
    full.wagon = wagon;
    if let Some(s) = spec.sight_m {
        full.sight_m = s;
    }
    if let Some(r) = spec.clean_radius_m {
        full.clean_radius_m = r;
    }
    full
}

fn injected(inj: &Injection, robot: Pose2D, stamp: f64) -> Detection {
    let pose = match inj.pose.as_slice() {
        [x, y, yaw] => Pose2D::new(*x, *y, *yaw),
        [x, y, ..] => Pose2D::new(*x, *y, 0.0),
        _ => Pose2D::default(),
    };
    match inj.frame {
        Frame::Map => map_detection(&inj.label, pose, inj.z, stamp),
        Frame::Robot => robot_detection(&inj.label, pose, inj.z, robot, stamp),
    }
}

/// Detections injected when the robot stops near a point (navigator hook) or at a time (tasks).
fn install_injections(scenario: &Scenario, mock: &MockRobot) {
    let all = scenario.spec.detections.clone().unwrap_or_default();
    let near: Vec<(Injection, [f64; 2])> = all
        .iter()
        .filter_map(|i| i.near.map(|p| (i.clone(), p)))
        .collect();
    if !near.is_empty() {
        let fired = Mutex::new(vec![false; near.len()]);
        let detector = Arc::clone(&mock.detector);
        let clock: Arc<dyn Clock> = mock.clock.clone();
        mock.navigator.add_on_success(move |_, reached: &Pose2D| {
            let mut fired = lock(&fired);
            for (i, (inj, [x, y])) in near.iter().enumerate() {
                let close =
                    (reached.x - x).hypot(reached.y - y) <= inj.within_m.unwrap_or(DEFAULT_NEAR_M);
                if close
                    && (inj.repeat || !fired[i])
                    && detector.emit(injected(inj, *reached, clock.now()))
                {
                    fired[i] = true;
                }
            }
        });
    }
    for inj in all.into_iter().filter(|i| i.at_s.is_some()) {
        let detector = Arc::clone(&mock.detector);
        let pose = Arc::clone(&mock.pose);
        let clock: Arc<dyn Clock> = mock.clock.clone();
        tokio::spawn(async move {
            clock.sleep_until(inj.at_s.unwrap_or(0.0)).await;
            let here = pose.current().unwrap_or_default();
            detector.emit(injected(&inj, here, clock.now()));
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_paths_match_by_suffix() {
        assert!(path_ends_with("CLEAN_BUILDING/CLEAN_DIRT/CLEAN", "CLEAN"));
        assert!(path_ends_with(
            "CLEAN_BUILDING/CLEAN_DIRT/CLEAN",
            "CLEAN_DIRT/CLEAN"
        ));
        assert!(!path_ends_with("CLEAN_BUILDING/CLEAN_DIRT", "CLEAN"));
        assert!(!path_ends_with("A/UNCLEAN", "CLEAN"));
    }
}
