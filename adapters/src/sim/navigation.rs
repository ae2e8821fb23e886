//! Simulated navigation: plan on the inflated map (the map now, inflated by the robot radius
//! with the core distance transform), string-pull the grid path into straight legs, and follow
//! them turning on the spot and driving straight at the robot's top speeds on the simulated
//! clock, one short step at a time (a camera frame, a feedback message and a cancellation check
//! per step). When a blocked area appears or clears on the way, the robot replans.

use std::collections::VecDeque;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use async_trait::async_trait;
use rand::Rng;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::grid::path::PathError;
use roomtour_robot::{NavError, NavFeedback, Pose2D};
use tokio_util::sync::CancellationToken;

use super::floor::escape_route;
use super::layout::Layout;
use super::report::Ending;
use super::{Shared, SimState};

/// Headings closer than this count as equal, rad.
const ANGLE_EPS: f64 = 1e-9;
/// Longest straight leg string pulling makes, in cells (bounds its cost on long corridors).
const MAX_LEG_CELLS: usize = 400;
/// The Nav2 error code of simulated failures (`NavigateToPose` "unknown").
pub const SIM_FAILURE_CODE: u16 = 9000;

/// Drives the simulated robot to goal poses.
pub struct SimNavigator {
    shared: Arc<Shared>,
}

impl SimNavigator {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }
}

/// The straight legs to a goal: the points to drive to, in order (the goal position last).
pub(crate) type Route = VecDeque<(f64, f64)>;

#[async_trait]
impl Action for SimNavigator {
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
        let Ok(_body) = self.shared.take_body(&cancel).await else {
            return self.finish(ActionEnd::Canceled);
        };
        let planned = {
            let mut state = self.shared.lock();
            state.recorder.navigation.goals += 1;
            plan(&mut state, goal).map(|route| {
                let length = route_length(state.pose, &route);
                let fail_at = self.draw_failure(&mut state, length);
                (route, fail_at)
            })
        };
        let end = match planned {
            Ok((route, fail_at)) => self.drive(goal, route, fail_at, &feedback, &cancel).await,
            Err(reason) => ActionEnd::Aborted(reason),
        };
        self.finish(end)
    }
}

impl SimNavigator {
    /// Whether this goal fails, and after how many metres.
    fn draw_failure(&self, state: &mut SimState, length: f64) -> Option<f64> {
        let p = self.shared.failures.navigation;
        (p > 0.0 && state.rng.gen_bool(p)).then(|| state.rng.gen_range(0.0..1.0) * length)
    }

    fn finish(&self, end: ActionEnd<Pose2D, NavError>) -> ActionEnd<Pose2D, NavError> {
        let ending = match &end {
            ActionEnd::Succeeded(_) => Ending::Succeeded,
            ActionEnd::Aborted(_) => Ending::Aborted,
            ActionEnd::Canceled => Ending::Canceled,
        };
        self.shared.lock().recorder.navigation.count(ending);
        end
    }

    async fn drive(
        &self,
        goal: Pose2D,
        mut route: Route,
        fail_at: Option<f64>,
        feedback: &FeedbackSender<NavFeedback>,
        cancel: &CancellationToken,
    ) -> ActionEnd<Pose2D, NavError> {
        let cfg = &self.shared.robot;
        let mut travelled = 0.0;
        let mut way = super::give_way::GiveWay::default();
        if let Some(m) = &self.shared.member {
            m.link.set_route(m.index, route.iter().copied().collect());
        }
        loop {
            if let Some(at) = fail_at
                && travelled >= at
            {
                return ActionEnd::Aborted(NavError::Failed {
                    code: SIM_FAILURE_CODE,
                    message: format!("simulated failure: robot stuck after {travelled:.2} m"),
                });
            }
            let pose = self.shared.lock().pose;
            let (next, moved, reached) = match route.front() {
                Some(&(wx, wy)) => {
                    let (dx, dy) = (wx - pose.x, wy - pose.y);
                    let dist = dx.hypot(dy);
                    if dist < 1e-9 {
                        route.pop_front();
                        continue;
                    }
                    let heading = dy.atan2(dx);
                    let turn = wrap(heading - pose.yaw);
                    if turn.abs() > ANGLE_EPS {
                        (turned(pose, turn, cfg.step_rad), 0.0, false)
                    } else {
                        let d = dist.min(cfg.step_m);
                        let at = if d >= dist {
                            (wx, wy)
                        } else {
                            (pose.x + d * heading.cos(), pose.y + d * heading.sin())
                        };
                        (Pose2D::new(at.0, at.1, heading), d, d >= dist)
                    }
                }
                None => {
                    if let Some(m) = &self.shared.member
                        && let Some(w) = way.at_route_end(&self.shared, m, pose, goal, &mut route)
                    {
                        match w {
                            super::give_way::Way::Wait(dt) => {
                                if self.shared.step(dt, pose, cancel).await.is_err() {
                                    m.link.set_route(m.index, Vec::new());
                                    return ActionEnd::Canceled;
                                }
                            }
                            super::give_way::Way::GiveUp(reason) => {
                                m.link.set_route(m.index, Vec::new());
                                return ActionEnd::Aborted(reason);
                            }
                            super::give_way::Way::Go | super::give_way::Way::Replanned => {}
                        }
                        continue;
                    }
                    let turn = wrap(goal.yaw - pose.yaw);
                    if turn.abs() <= ANGLE_EPS {
                        if let Some(m) = &self.shared.member {
                            m.link.set_route(m.index, Vec::new());
                        }
                        return ActionEnd::Succeeded(pose);
                    }
                    (turned(pose, turn, cfg.step_rad), 0.0, false)
                }
            };
            if let Some(m) = &self.shared.member {
                // Another robot's disc in the way: wait, plan around it, or give up.
                match way.check(&self.shared, m, pose, next, goal, &mut route) {
                    super::give_way::Way::Go => {}
                    super::give_way::Way::Wait(dt) => {
                        if self.shared.step(dt, pose, cancel).await.is_err() {
                            m.link.set_route(m.index, Vec::new());
                            return ActionEnd::Canceled;
                        }
                        continue;
                    }
                    super::give_way::Way::Replanned => continue,
                    super::give_way::Way::GiveUp(reason) => {
                        m.link.set_route(m.index, Vec::new());
                        return ActionEnd::Aborted(reason);
                    }
                }
            }
            let dt = moved / cfg.max_linear_m_s
                + wrap(next.yaw - pose.yaw).abs() / cfg.max_angular_rad_s;
            let Ok(changed) = self.shared.step(dt, next, cancel).await else {
                if let Some(m) = &self.shared.member {
                    m.link.set_route(m.index, Vec::new());
                }
                return ActionEnd::Canceled;
            };
            travelled += moved;
            if reached {
                route.pop_front();
            }
            if changed {
                // The map changed under the robot: plan again from where it is.
                match plan(&mut self.shared.lock(), goal) {
                    Ok(r) => route = r,
                    Err(reason) => return ActionEnd::Aborted(reason),
                }
            }
            let distance_remaining = route_length(next, &route);
            feedback.send(NavFeedback {
                pose: next,
                distance_remaining,
                eta_s: distance_remaining / cfg.max_linear_m_s,
            });
        }
    }
}

/// `pose` turned towards `turn` by at most `max_step`.
fn turned(pose: Pose2D, turn: f64, max_step: f64) -> Pose2D {
    let step = turn.clamp(-max_step, max_step);
    Pose2D::new(pose.x, pose.y, wrap(pose.yaw + step))
}

/// An angle in (-π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Length of the route from `from`.
fn route_length(from: Pose2D, route: &Route) -> f64 {
    let mut last = (from.x, from.y);
    let mut total = 0.0;
    for &p in route {
        total += (p.0 - last.0).hypot(p.1 - last.1);
        last = p;
    }
    total
}

/// Plans from the robot's pose to `goal` on the map as it is now (locks the state).
pub(crate) fn plan_now(shared: &Shared, goal: Pose2D) -> Result<Route, NavError> {
    plan(&mut shared.lock(), goal)
}

/// Plans from the robot's pose to `goal` on the map as it is now.
fn plan(state: &mut SimState, goal: Pose2D) -> Result<Route, NavError> {
    plan_on(&mut state.layout, state.pose, goal)
}

/// Plans from `pose` to `goal` on `layout`.
pub(crate) fn plan_on(layout: &mut Layout, pose: Pose2D, goal: Pose2D) -> Result<Route, NavError> {
    let (goal_cell, escape, entry) = first_cells(layout, pose, goal)?;
    let unreachable = NavError::Unreachable {
        x: goal.x,
        y: goal.y,
    };
    if !layout.connected(entry, goal_cell) {
        return Err(unreachable);
    }
    let layout = &*layout;
    let path = match layout.search().astar(entry, goal_cell) {
        Ok(path) => path,
        Err(PathError::NoPath(..)) => return Err(unreachable),
        Err(e) => return Err(NavError::Rejected(e.to_string())),
    };
    let grid = layout.grid();
    let centre = |(c, r): (usize, usize)| grid.cell_center(c, r);
    let mut route: Route = escape.iter().skip(1).map(|&c| centre(c)).collect();
    let legs = pull_strings(layout, &path.cells);
    route.extend(legs.iter().skip(1).map(|&c| centre(c)));
    // End exactly at the goal (it lies in the last cell).
    route.pop_back();
    route.push_back((goal.x, goal.y));
    Ok(route)
}

/// Goal cell, escape route and search start of a plan (see [`first_cells`]).
type Cells = ((usize, usize), Vec<(usize, usize)>, (usize, usize));

/// The goal's cell, the way out of the inflated zone from the robot's cell (the robot's cell
/// alone when it stands on passable floor) and its last cell, where the search starts; or why
/// there is no plan.
fn first_cells(layout: &Layout, pose: Pose2D, goal: Pose2D) -> Result<Cells, NavError> {
    let grid = layout.grid();
    let blocked = NavError::GoalBlocked {
        x: goal.x,
        y: goal.y,
    };
    if !(goal.x.is_finite() && goal.y.is_finite() && goal.yaw.is_finite()) {
        return Err(blocked);
    }
    let Some(goal_cell) = grid.cell_at(goal.x, goal.y) else {
        return Err(blocked);
    };
    if !layout.is_passable(goal_cell.0, goal_cell.1) {
        return Err(blocked);
    }
    let unreachable = NavError::Unreachable {
        x: goal.x,
        y: goal.y,
    };
    let Some(start_cell) = grid.cell_at(pose.x, pose.y) else {
        return Err(unreachable);
    };
    // A robot standing in the inflated zone (or on a cell just blocked) first backs out of it.
    let radius_cells = state_radius_cells(layout);
    let passable = |i: usize| layout.passable_index(i);
    let Some(escape) = escape_route(grid, passable, start_cell, 4 * radius_cells + 4) else {
        return Err(unreachable);
    };
    let entry = escape.last().copied().unwrap_or(start_cell);
    Ok((goal_cell, escape, entry))
}

fn state_radius_cells(layout: &Layout) -> usize {
    (layout.radius_m() / layout.grid().resolution()).ceil() as usize
}

/// The corners of a grid path: from each corner, the farthest later cell reachable in a
/// straight line over passable cells (at most [`MAX_LEG_CELLS`] cells along the path).
fn pull_strings(layout: &Layout, cells: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let Some(&first) = cells.first() else {
        return Vec::new();
    };
    let mut corners = vec![first];
    let mut anchor = 0;
    let mut j = 1;
    while j < cells.len() {
        if j - anchor <= MAX_LEG_CELLS && line_of_sight(layout, cells[anchor], cells[j]) {
            j += 1;
        } else {
            anchor = j - 1;
            corners.push(cells[anchor]);
            j = anchor + 1;
        }
    }
    if let Some(&last) = cells.last()
        && corners.last() != Some(&last)
    {
        corners.push(last);
    }
    corners
}

/// Whether the straight segment between two cell centres stays on passable cells.
fn line_of_sight(layout: &Layout, a: (usize, usize), b: (usize, usize)) -> bool {
    let (ax, ay) = (a.0 as f64 + 0.5, a.1 as f64 + 0.5);
    let (bx, by) = (b.0 as f64 + 0.5, b.1 as f64 + 0.5);
    let len = (bx - ax).hypot(by - ay);
    let steps = (len / 0.25).ceil() as usize;
    (1..steps).all(|k| {
        let t = k as f64 / steps as f64;
        let (x, y) = (ax + t * (bx - ax), ay + t * (by - ay));
        layout.is_passable(x.floor() as usize, y.floor() as usize)
    })
}

#[cfg(test)]
mod tests {
    use super::wrap;
    use std::f64::consts::PI;

    #[test]
    fn wraps_angles() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        assert!((wrap(0.5) - 0.5).abs() < 1e-12);
        assert!((wrap(-0.5 - 2.0 * PI) + 0.5).abs() < 1e-12);
    }
}
