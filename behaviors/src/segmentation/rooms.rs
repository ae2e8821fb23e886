//! Room facts derived from a label grid: area, centroid, a free centre deep inside the room,
//! bounding box and neighbours.

use roomtour_core::grid::OccupancyGrid;
use serde::{Deserialize, Serialize};

use super::edt;
use super::frame::Frame;

/// Inclusive bounding box in cells (image coordinates, row 0 at the top).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PixelBox {
    /// Leftmost column.
    pub min_col: usize,
    /// Topmost row.
    pub min_row: usize,
    /// Rightmost column.
    pub max_col: usize,
    /// Bottom row.
    pub max_row: usize,
}

/// Axis-aligned bounding box in the map frame (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MetricBox {
    /// Smallest x.
    pub min_x: f64,
    /// Smallest y.
    pub min_y: f64,
    /// Largest x.
    pub max_x: f64,
    /// Largest y.
    pub max_y: f64,
}

/// One room of a segmentation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Room {
    /// Label of the room's cells (1..=N).
    pub id: u32,
    /// Area of the room's cells in m².
    pub area_m2: f64,
    /// Mean position of the room's cells (map frame, metres); may lie outside a non-convex room.
    pub centroid: [f64; 2],
    /// A free cell of the room farthest from the room's border and from obstacles (map frame,
    /// metres, cell centre): where a robot goes to "enter" the room.
    pub centre: [f64; 2],
    /// The cell of [`Room::centre`] as (column, row).
    pub centre_cell: [usize; 2],
    /// Clearance of the centre: distance to the nearest obstacle or other room, metres.
    pub centre_clearance_m: f64,
    /// Bounding box in cells.
    pub bbox_px: PixelBox,
    /// Bounding box in the map frame.
    pub bbox_m: MetricBox,
    /// Ids of rooms whose cells touch this room's cells (8-neighbourhood), ascending.
    pub neighbours: Vec<u32>,
}

/// Computes the room list of a frame's label grid whose labels are 1..=`count` (0 = no room).
pub(crate) fn describe(
    grid: &OccupancyGrid,
    frame: &Frame,
    labels: &[u32],
    count: u32,
) -> Vec<Room> {
    let res = grid.resolution();
    let k = count as usize + 1;
    let (w, h) = (frame.w, frame.h);
    let n = w * h;
    const NONE: usize = usize::MAX;
    let mut cells = vec![0u64; k];
    let mut sum_c = vec![0u64; k];
    let mut sum_r = vec![0u64; k];
    let mut bbox = vec![[usize::MAX, usize::MAX, 0usize, 0usize]; k];
    let mut first_free = vec![NONE; k];
    let mut touching: Vec<Vec<u32>> = vec![Vec::new(); k];
    // A cell is "inside" if it is free, labelled, and its 4-neighbours share its label.
    let mut inside = vec![false; n];
    let mut last_pair = (0u32, 0u32);
    // Labelled cells are never on the padding, so the padding rows and columns are skipped and
    // every neighbour of a visited cell is inside the frame. Rows are handled in runs of one
    // label; the per-cell work is the inside test, which vectorises.
    for fr in 1..h.saturating_sub(1) {
        let r = fr - 1 + frame.row0;
        let row = &labels[fr * w..(fr + 1) * w];
        let up = &labels[(fr - 1) * w..fr * w];
        let down = &labels[(fr + 1) * w..(fr + 2) * w];
        let free = &frame.free[fr * w..(fr + 1) * w];
        let ins = &mut inside[fr * w..(fr + 1) * w];
        for c in 1..w - 1 {
            let l = row[c];
            ins[c] = free[c]
                & (l != 0)
                & (row[c - 1] == l)
                & (row[c + 1] == l)
                & (up[c] == l)
                & (down[c] == l);
        }
        let mut c = 1;
        while c < w - 1 {
            let l = row[c];
            let s = c;
            while c < w - 1 && row[c] == l {
                c += 1;
            }
            if l == 0 {
                continue;
            }
            // The run is frame columns s..c, image columns s - 1 + col0 ..= c - 2 + col0.
            let li = l as usize;
            let len = (c - s) as u64;
            let (c_min, c_max) = (s - 1 + frame.col0, c - 2 + frame.col0);
            cells[li] += len;
            sum_c[li] += (c_min + c_max) as u64 * len / 2;
            sum_r[li] += r as u64 * len;
            let b = &mut bbox[li];
            b[0] = b[0].min(c_min);
            b[1] = b[1].min(r);
            b[2] = b[2].max(c_max);
            b[3] = b[3].max(r);
            if first_free[li] == NONE
                && let Some(k) = free[s..c].iter().position(|&f| f)
            {
                first_free[li] = fr * w + s + k;
            }
            // Each touching pair of cells is seen once, from its first cell in scan order:
            // the cell right of the run, and the cells below it (diagonals included).
            let mut pair = |m: u32| {
                if m != l && m != 0 && (l, m) != last_pair {
                    last_pair = (l, m);
                    if !touching[li].contains(&m) {
                        touching[li].push(m);
                        touching[m as usize].push(l);
                    }
                }
            };
            pair(row[c]);
            let below = &down[s - 1..=c];
            if below.iter().any(|&m| m != l && m != 0) {
                for &m in below {
                    pair(m);
                }
            }
        }
    }
    let dist = edt::squared_distance_open(w, h, &inside);
    // Deepest inside cell per room (first in scan order on ties); a room without one falls
    // back to its first free cell (every room has free cells: labels only spread from free
    // cells).
    let mut best: Vec<(u32, usize)> = vec![(0, NONE); k];
    for (i, &d) in dist.iter().enumerate() {
        if d > 0 {
            let l = labels[i] as usize;
            if d > best[l].0 {
                best[l] = (d, i);
            }
        }
    }
    drop(dist);
    drop(inside);
    (1..k)
        .map(|l| {
            let area_m2 = cells[l] as f64 * res * res;
            let cn = cells[l].max(1) as f64;
            // Cell centres are at +0.5; the sums of c + 0.5 are exact in f64, as before.
            let centroid = grid.transform().cell_to_world(
                (sum_c[l] as f64 + 0.5 * cn) / cn,
                (sum_r[l] as f64 + 0.5 * cn) / cn,
            );
            let (clear, ci) = match best[l] {
                (d, i) if i != NONE => (f64::from(d).sqrt() * res, i),
                _ => (0.0, first_free[l]),
            };
            let (cc, cr) = if ci == NONE {
                (0, 0)
            } else {
                frame.image_cell(ci)
            };
            let centre = grid.cell_center(cc, cr);
            let b = bbox[l];
            let corners = [
                (b[0] as f64, b[1] as f64),
                (b[2] as f64 + 1.0, b[1] as f64),
                (b[0] as f64, b[3] as f64 + 1.0),
                (b[2] as f64 + 1.0, b[3] as f64 + 1.0),
            ]
            .map(|(c, r)| grid.transform().cell_to_world(c, r));
            let fold = |f: fn(f64, f64) -> f64, pick: fn(&(f64, f64)) -> f64| {
                corners.iter().map(pick).reduce(f).unwrap_or(0.0)
            };
            let mut neighbours = touching[l].clone();
            neighbours.sort_unstable();
            Room {
                id: l as u32,
                area_m2,
                centroid: [centroid.0, centroid.1],
                centre: [centre.0, centre.1],
                centre_cell: [cc, cr],
                centre_clearance_m: clear,
                bbox_px: PixelBox {
                    min_col: b[0],
                    min_row: b[1],
                    max_col: b[2],
                    max_row: b[3],
                },
                bbox_m: MetricBox {
                    min_x: fold(f64::min, |p| p.0),
                    min_y: fold(f64::min, |p| p.1),
                    max_x: fold(f64::max, |p| p.0),
                    max_y: fold(f64::max, |p| p.1),
                },
                neighbours,
            }
        })
        .collect()
}
