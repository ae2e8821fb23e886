//! How a robot of a fleet deals with another robot's disc in its way: it waits; after
//! [`REPLAN_AFTER_S`] it plans around the other robots' discs; when there is no way around a
//! robot that is itself driving, the robot with the higher index yields — it steps aside to the
//! nearest spot clear of the other's route, waits there until the other has passed (at most
//! [`YIELD_MAX_S`]) and plans to its goal again — while the lower index waits, and steps aside
//! itself when the other found no side spot within [`STALEMATE_S`]. So two robots meeting in a
//! narrow door never both wait. After [`GIVE_UP_S`] blocked (behind a standing robot with no
//! way around: [`GIVE_UP_STANDING_S`]; at once when that robot stands on the goal) the goal is
//! aborted.

use std::collections::VecDeque;

use roomtour_robot::grid::{Cell, OccupancyGrid};
use roomtour_robot::{NavError, Pose2D};

use super::Shared;
use super::fleet::{Member, ROBOT_CLEARANCE_M};
use super::floor::passable_mask;
use super::layout::Layout;
use super::route::{self, Route, SIM_FAILURE_CODE, plan_on};

/// Simulated seconds a blocked robot stands before it looks again.
const WAIT_S: f64 = 0.5;
/// Seconds blocked before the robot plans around the others (and again every this long).
pub const REPLAN_AFTER_S: f64 = 2.0;
/// Seconds a robot with the right of way waits for the other to step aside before it looks
/// for a side spot itself (the other may have none, e.g. with the only bay behind this robot).
pub const STALEMATE_S: f64 = 3.0 * REPLAN_AFTER_S;
/// Longest a yielding robot waits at its side spot, s.
pub const YIELD_MAX_S: f64 = 30.0;
/// Seconds blocked by a driving robot after which the goal is aborted.
pub const GIVE_UP_S: f64 = 120.0;
/// Seconds blocked by a standing robot (working, or parked at the end of its mission) with no
/// way around it after which the goal is aborted.
pub const GIVE_UP_STANDING_S: f64 = 10.0;
/// How far from the other robot's route a side spot must be, beyond touching discs, m.
const SIDE_MARGIN_M: f64 = 0.15;
/// Clearance a robot stepping aside keeps from the robot it yields to, m.
const SIDE_STEP_CLEARANCE_M: f64 = 0.005;
/// How far a side spot may be from the robot, m.
const SIDE_SEARCH_M: f64 = 6.0;

/// What the drive loop does next.
pub(crate) enum Way {
    /// Drive the step.
    Go,
    /// Stand this long, then look again.
    Wait(f64),
    /// The route changed: start the loop over.
    Replanned,
    /// Abort the goal.
    GiveUp(NavError),
}

/// One goal's state of giving way.
#[derive(Default)]
pub(crate) struct GiveWay {
    blocked_s: f64,
    next_replan_s: f64,
    /// Stepped aside for this robot; how long it has waited there.
    yielding: Option<(usize, f64)>,
    /// Driving a route planned around the others' discs.
    around: bool,
}

impl GiveWay {
    /// Checks the step from `pose` to `next` of a drive towards `goal` on `route`.
    pub(crate) fn check(
        &mut self,
        shared: &Shared,
        m: &Member,
        pose: Pose2D,
        next: Pose2D,
        goal: Pose2D,
        route: &mut Route,
    ) -> Way {
        // On a route planned around the others, or stepping aside, the robot may pass closer
        // than the clearance (never touching): the plan keeps it off their discs.
        let clearance = if self.yielding.is_some() || self.around {
            SIDE_STEP_CLEARANCE_M
        } else {
            ROBOT_CLEARANCE_M
        };
        let Some(other) = m.link.blocker(m.index, pose, next, clearance) else {
            if self.blocked_s > 0.0 {
                m.link.set_blocked(m.index, None);
                self.blocked_s = 0.0;
                self.next_replan_s = 0.0;
            }
            return Way::Go;
        };
        // Blocked even on the way around: back to the full clearance until it plans again.
        self.around = false;
        m.link.set_blocked(m.index, Some(other));
        self.blocked_s += WAIT_S;
        let (other_pose, other_route) = m.link.route_of(other);
        let other_driving = !other_route.is_empty();
        let keep = 2.0 * shared.robot.radius_m + ROBOT_CLEARANCE_M;
        // A goal under a robot that stands there cannot be reached while it stays.
        let goal_taken = !other_driving && other_pose.is_some_and(|p| p.distance(&goal) < keep);
        let limit = if other_driving {
            GIVE_UP_S
        } else {
            GIVE_UP_STANDING_S
        };
        if goal_taken || self.blocked_s > limit {
            m.link.set_blocked(m.index, None);
            return Way::GiveUp(NavError::Failed {
                code: SIM_FAILURE_CODE,
                message: if goal_taken {
                    format!(
                        "the goal is taken: robot {} stands there",
                        m.link.names()[other]
                    )
                } else {
                    format!(
                        "blocked by robot {} for {:.0} s",
                        m.link.names()[other],
                        self.blocked_s
                    )
                },
            });
        }
        if self.blocked_s >= REPLAN_AFTER_S.max(self.next_replan_s) {
            self.next_replan_s = self.blocked_s + REPLAN_AFTER_S;
            // The lower index has the right of way over a robot that is driving, unless that
            // robot found no side spot.
            if m.index > other
                || !other_driving
                || !m.link.blocks(other, m.index)
                || self.blocked_s >= STALEMATE_S
            {
                let mut layout = around_others(shared, m);
                if let Ok(r) = plan_on(&mut layout, pose, goal) {
                    self.around = true;
                    self.publish(m, r, route);
                    return Way::Replanned;
                }
                // The higher index steps aside; the lower too when the other could not.
                let my_turn = m.index > other || self.blocked_s >= STALEMATE_S;
                if my_turn
                    && other_driving
                    && let Some(r) = side_step(&mut layout, m, pose, other)
                {
                    self.yielding = Some((other, 0.0));
                    self.publish(m, r, route);
                    return Way::Replanned;
                }
            }
        }
        Way::Wait(WAIT_S)
    }

    /// At the end of `route`: `None` when that is the goal; while yielding at a side spot,
    /// wait until the other robot's route keeps clear of this robot (or [`YIELD_MAX_S`]), then
    /// plan to the goal again.
    pub(crate) fn at_route_end(
        &mut self,
        shared: &Shared,
        m: &Member,
        pose: Pose2D,
        goal: Pose2D,
        route: &mut Route,
    ) -> Option<Way> {
        let (other, waited) = self.yielding?;
        let (other_pose, other_route) = m.link.route_of(other);
        let keep = 2.0 * shared.robot.radius_m + ROBOT_CLEARANCE_M + SIDE_MARGIN_M;
        let in_way = other_pose.is_some()
            && !other_route.is_empty()
            && route_distance(other_pose, &other_route, (pose.x, pose.y)) < keep;
        if in_way && waited < YIELD_MAX_S {
            self.yielding = Some((other, waited + WAIT_S));
            return Some(Way::Wait(WAIT_S));
        }
        self.yielding = None;
        let planned = route::plan_now(shared, goal)
            .or_else(|_| plan_on(&mut around_others(shared, m), pose, goal));
        Some(match planned {
            Ok(r) => {
                self.publish(m, r, route);
                Way::Replanned
            }
            Err(reason) => Way::GiveUp(reason),
        })
    }

    fn publish(&self, m: &Member, r: Route, route: &mut Route) {
        m.link.set_route(m.index, r.iter().copied().collect());
        *route = r;
    }
}

/// The map now with every other robot's disc (plus the clearance) occupied.
fn around_others(shared: &Shared, m: &Member) -> Layout {
    let mut grid: OccupancyGrid = shared.lock().layout.grid().clone();
    // Two cells more than the clearance: the route's cell centres and straight legs then
    // keep the clearance from every disc.
    let margin = ROBOT_CLEARANCE_M + 2.0 * grid.resolution();
    for (x, y, r) in m.link.other_discs(m.index) {
        paint_disc(&mut grid, x, y, r + margin);
    }
    let radius = shared.robot.radius_m;
    let passable = passable_mask(&grid, radius);
    Layout::new(grid, passable, Vec::new(), radius)
}

fn paint_disc(grid: &mut OccupancyGrid, x: f64, y: f64, r: f64) {
    let res = grid.resolution();
    let cells = (r / res).ceil() as i64 + 1;
    let Some((c0, r0)) = grid.cell_at(x, y) else {
        return;
    };
    let (w, h) = (grid.width() as i64, grid.height() as i64);
    for dr in -cells..=cells {
        for dc in -cells..=cells {
            let (c, row) = (c0 as i64 + dc, r0 as i64 + dr);
            if c < 0 || row < 0 || c >= w || row >= h {
                continue;
            }
            let (cx, cy) = grid.cell_center(c as usize, row as usize);
            if (cx - x).hypot(cy - y) <= r {
                grid.set(c as usize, row as usize, Cell::Occupied);
            }
        }
    }
}

/// A route to the nearest passable spot of `layout` (breadth first, at most
/// [`SIDE_SEARCH_M`] away) clear of robot `other`'s pose and route.
fn side_step(layout: &mut Layout, m: &Member, pose: Pose2D, other: usize) -> Option<Route> {
    let (other_pose, other_route) = m.link.route_of(other);
    let grid = layout.grid();
    let (w, h) = (grid.width(), grid.height());
    let keep = 2.0 * layout.radius_m() + ROBOT_CLEARANCE_M + SIDE_MARGIN_M;
    let (c, r) = grid.cell_at(pose.x, pose.y)?;
    let max = (SIDE_SEARCH_M / grid.resolution()).ceil() as usize;
    let mut seen = std::collections::HashSet::from([(c, r)]);
    let mut queue = VecDeque::from([((c, r), 0usize)]);
    let mut spot = None;
    while let Some(((c, r), d)) = queue.pop_front() {
        let (x, y) = grid.cell_center(c, r);
        if layout.is_passable(c, r) && route_distance(other_pose, &other_route, (x, y)) >= keep {
            spot = Some((x, y));
            break;
        }
        if d >= max {
            continue;
        }
        let next = [
            (c > 0).then(|| (c - 1, r)),
            (c + 1 < w).then_some((c + 1, r)),
            (r > 0).then(|| (c, r - 1)),
            (r + 1 < h).then_some((c, r + 1)),
        ];
        for n in next.into_iter().flatten() {
            if grid.is_free(n.0, n.1) && seen.insert(n) {
                queue.push_back((n, d + 1));
            }
        }
    }
    let (x, y) = spot?;
    plan_on(layout, pose, Pose2D::new(x, y, pose.yaw)).ok()
}

/// Distance from `p` to the polyline from `from` through `route`.
fn route_distance(from: Option<Pose2D>, route: &[(f64, f64)], p: (f64, f64)) -> f64 {
    let mut points: Vec<(f64, f64)> = from.map(|f| (f.x, f.y)).into_iter().collect();
    points.extend_from_slice(route);
    match points.len() {
        0 => f64::INFINITY,
        1 => (points[0].0 - p.0).hypot(points[0].1 - p.1),
        _ => points
            .windows(2)
            .map(|s| segment_distance(s[0], s[1], p))
            .fold(f64::INFINITY, f64::min),
    }
}

fn segment_distance(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.0 + t * dx - p.0).hypot(a.1 + t * dy - p.1)
}

#[cfg(test)]
mod tests {
    use super::{route_distance, segment_distance};
    use roomtour_robot::Pose2D;

    #[test]
    fn distances_to_routes() {
        assert!((segment_distance((0.0, 0.0), (2.0, 0.0), (1.0, 1.0)) - 1.0).abs() < 1e-12);
        assert!((segment_distance((0.0, 0.0), (2.0, 0.0), (3.0, 0.0)) - 1.0).abs() < 1e-12);
        let d = route_distance(Some(Pose2D::new(0.0, 0.0, 0.0)), &[(0.0, 4.0)], (1.0, 2.0));
        assert!((d - 1.0).abs() < 1e-12);
        assert!(route_distance(None, &[], (0.0, 0.0)).is_infinite());
    }
}
