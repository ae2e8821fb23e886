//! Routes of the simulated robot: plan on the inflated map (the map now, inflated by the robot
//! radius), then string-pull the grid path into straight legs. Both the navigator and the
//! fleet's give-way rule plan with these.

use std::collections::VecDeque;

use roomtour_robot::grid::path::PathError;
use roomtour_robot::{NavError, Pose2D};

use super::floor::escape_route;
use super::layout::Layout;
use super::{Shared, SimState};

/// Longest straight leg string pulling makes, in cells (bounds its cost on long corridors).
const MAX_LEG_CELLS: usize = 400;
/// The Nav2 error code of simulated failures (`NavigateToPose` "unknown").
pub const SIM_FAILURE_CODE: u16 = 9000;

/// The straight legs to a goal: the points to drive to, in order (the goal position last).
pub(crate) type Route = VecDeque<(f64, f64)>;

/// Length of the route from `from`.
pub(crate) fn route_length(from: Pose2D, route: &Route) -> f64 {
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
pub(crate) fn plan(state: &mut SimState, goal: Pose2D) -> Result<Route, NavError> {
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
