//! Maps for the simulator tests and the bench, and running one action goal.
#![allow(dead_code, clippy::unwrap_used, missing_docs)]

use roomtour_core::CancellationToken;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::Pose2D;
use roomtour_robot::grid::{Cell, OccupancyGrid};

/// Runs `goal` on `action` to its end, with no one listening to its feedback or cancelling it.
pub async fn run_to_end<A>(action: &A, goal: A::Goal) -> ActionEnd<A::Output, A::Error>
where
    A: Action + ?Sized,
{
    let feedback = FeedbackSender::discard();
    action.run(goal, feedback, CancellationToken::new()).await
}

/// Cancels `cancel` and checks that the goal running in `task` ends `Canceled` within `within`.
pub async fn canceled_within<R, E>(
    cancel: &CancellationToken,
    task: tokio::task::JoinHandle<ActionEnd<R, E>>,
    within: std::time::Duration,
) where
    R: PartialEq + std::fmt::Debug,
    E: PartialEq + std::fmt::Debug,
{
    cancel.cancel();
    let end = tokio::time::timeout(within, task)
        .await
        .expect("cancel is prompt")
        .unwrap();
    assert_eq!(end, ActionEnd::Canceled);
}

/// A map from rows of text (`#` occupied, `.` free, `?` unknown), top row first, at `res` m.
pub fn ascii(rows: &[&str], res: f64) -> OccupancyGrid {
    let h = rows.len();
    let w = rows[0].len();
    let cells = rows
        .iter()
        .flat_map(|r| {
            r.chars().map(|c| match c {
                '#' => Cell::Occupied,
                '.' => Cell::Free,
                _ => Cell::Unknown,
            })
        })
        .collect();
    OccupancyGrid::from_cells(w, h, cells, res, Pose2D::default()).unwrap()
}

/// A walled rectangle of `w_m × h_m` metres at 0.05 m per cell (walls 2 cells thick).
pub fn room(w_m: f64, h_m: f64) -> OccupancyGrid {
    let res = 0.05;
    let (w, h) = ((w_m / res) as usize, (h_m / res) as usize);
    let mut g = OccupancyGrid::filled(w, h, Cell::Free, res, Pose2D::default()).unwrap();
    for r in 0..h {
        for c in 0..w {
            if c < 2 || r < 2 || c + 2 >= w || r + 2 >= h {
                g.set(c, r, Cell::Occupied);
            }
        }
    }
    g
}

/// Sets the map-frame rectangle [x0, x1] × [y0, y1] to `cell`.
pub fn paint(g: &mut OccupancyGrid, x0: f64, y0: f64, x1: f64, y1: f64, cell: Cell) {
    for r in 0..g.height() {
        for c in 0..g.width() {
            let (x, y) = g.cell_center(c, r);
            if x >= x0 && x <= x1 && y >= y0 && y <= y1 {
                g.set(c, r, cell);
            }
        }
    }
}

/// A building of `cols × rows` rooms, each `room_m` square: rows of rooms pair up on both
/// sides of a horizontal corridor, every room has a door onto its corridor and a table, and a
/// vertical shaft on the right joins the corridors. Returns the map and the room centres.
pub fn building(cols: usize, rows: usize, room_m: f64) -> (OccupancyGrid, Vec<(f64, f64)>) {
    let res = 0.05;
    let corridor = 2.0;
    let shaft = 1.6;
    let wall = 0.15;
    let pairs = rows.div_ceil(2);
    let rooms_x1 = wall + cols as f64 * room_m;
    let width_m = rooms_x1 + shaft + wall;
    let band = 2.0 * room_m + corridor;
    let height_m = pairs as f64 * band + wall;
    let (w, h) = (
        (width_m / res).ceil() as usize,
        (height_m / res).ceil() as usize,
    );
    let mut g = OccupancyGrid::filled(w, h, Cell::Occupied, res, Pose2D::default()).unwrap();
    let mut centres = Vec::new();
    for p in 0..pairs {
        let y0 = wall + p as f64 * band;
        let (cy0, cy1) = (y0 + room_m, y0 + room_m + corridor - wall);
        paint(&mut g, wall, cy0, width_m - wall, cy1, Cell::Free);
        for side in 0..2 {
            if 2 * p + side >= rows {
                continue;
            }
            let (ry0, ry1) = if side == 0 {
                (y0, cy0 - wall)
            } else {
                (cy1 + wall, y0 + band - wall)
            };
            for c in 0..cols {
                let rx0 = wall + c as f64 * room_m;
                let rx1 = rx0 + room_m - wall;
                paint(&mut g, rx0, ry0, rx1, ry1, Cell::Free);
                let dx = (rx0 + rx1) / 2.0;
                let (dy0, dy1) = if side == 0 { (ry1, cy0) } else { (cy1, ry0) };
                paint(&mut g, dx - 0.45, dy0, dx + 0.45, dy1, Cell::Free);
                let (tx, ty) = (rx0 + room_m * 0.3, ry0 + room_m * 0.3);
                paint(
                    &mut g,
                    tx - 0.4,
                    ty - 0.3,
                    tx + 0.4,
                    ty + 0.3,
                    Cell::Occupied,
                );
                centres.push(((rx0 + rx1) / 2.0, (ry0 + ry1) / 2.0));
            }
        }
    }
    let first = wall + room_m;
    let last = wall + (pairs - 1) as f64 * band + room_m + corridor - wall;
    paint(
        &mut g,
        rooms_x1 + wall,
        first,
        width_m - wall,
        last,
        Cell::Free,
    );
    (g, centres)
}

/// Writes `g` as a binary PGM (free white, occupied black, unknown grey), for looking at.
pub fn write_pgm(g: &OccupancyGrid, path: &std::path::Path) {
    let mut out = format!("P5\n{} {}\n255\n", g.width(), g.height()).into_bytes();
    out.extend(g.cells().iter().map(|c| match c {
        Cell::Free => 255u8,
        Cell::Occupied => 0,
        Cell::Unknown => 128,
    }));
    std::fs::write(path, out).unwrap();
}
