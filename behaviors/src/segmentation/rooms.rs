//! Room facts derived from a label grid: area, centroid, a free centre deep inside the room,
//! bounding box and neighbours.

use roomtour_robot::grid::OccupancyGrid;
use serde::{Deserialize, Serialize};

use super::edt;
use super::frame::{Frame, Image};
use super::{Spare, bands};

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
    /// Clearance of the centre: distance to the nearest obstacle or other room, metres, in
    /// work cells (see [`super::Params::work_cell_m`]); one map cell for a room too narrow to
    /// have a cell whose four neighbours are all in it.
    pub centre_clearance_m: f64,
    /// Bounding box in cells.
    pub bbox_px: PixelBox,
    /// Bounding box in the map frame.
    pub bbox_m: MetricBox,
    /// Ids of rooms whose cells touch this room's cells (8-neighbourhood), ascending.
    pub neighbours: Vec<u32>,
}

/// Computes the room list of a segmentation whose labels are 1..=`count` (0 = no room):
/// `labels` holds the labels of the frame's work cells, `image` the label of every map cell of
/// `grid` as [`Frame::to_image`] made it. Area, centroid, bounding box and neighbours count map cells; the centre is the
/// deepest work cell (a work cell is free only where all its map cells are).
pub(crate) fn describe(
    grid: &OccupancyGrid,
    frame: &Frame,
    labels: &[u32],
    image: &Image,
    spare: Spare,
) -> Vec<Room> {
    let res = grid.resolution();
    let k = image.count as usize + 1;
    const NONE: usize = usize::MAX;
    let Tally {
        cells,
        sum_c,
        sum_r,
        bbox,
        touching,
        ..
    } = tally(frame, labels, image, (grid.width(), grid.height()), k);
    let (centre_of, first_free) = centres(frame, labels, k, spare);
    let work_res = res * frame.factor as f64;
    (1..k)
        .map(|l| {
            let area_m2 = cells[l] as f64 * res * res;
            let cn = cells[l].max(1) as f64;
            // Cell centres are at +0.5; the sums of c + 0.5 are exact in f64, as before.
            let centroid = grid.transform().cell_to_world(
                (sum_c[l] as f64 + 0.5 * cn) / cn,
                (sum_r[l] as f64 + 0.5 * cn) / cn,
            );
            let (clear, ci) = match centre_of[l] {
                (d, i) if i != NONE => (f64::from(d).sqrt() * work_res, i),
                // No cell of the room is inside it: it is a cell or two wide.
                _ => (res, first_free[l]),
            };
            let (cc, cr) = if ci != NONE {
                frame.image_cell(ci)
            } else if let Some(&i) = image
                .rim
                .iter()
                .find(|&&i| image.labels[i as usize] == l as u32)
            {
                // A sliver room has map cells only: its first one.
                (i as usize % grid.width(), i as usize / grid.width())
            } else {
                (0, 0)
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

/// Per label `0..k` of an image-sized label grid: cell count, sums of columns and rows, bounding
/// box [min_col, min_row, max_col, max_row], and the labels touching it (8-neighbourhood).
struct Tally {
    cells: Vec<u64>,
    sum_c: Vec<u64>,
    sum_r: Vec<u64>,
    bbox: Vec<[usize; 4]>,
    touching: Vec<Vec<u32>>,
    /// The last pair added to `touching` (most pairs repeat along a border).
    last_pair: (u32, u32),
}

impl Tally {
    fn new(k: usize) -> Self {
        Tally {
            cells: vec![0; k],
            sum_c: vec![0; k],
            sum_r: vec![0; k],
            bbox: vec![[usize::MAX, usize::MAX, 0, 0]; k],
            touching: vec![Vec::new(); k],
            last_pair: (0, 0),
        }
    }

    /// Adds the map cells of columns `c0..c1` and rows `r0..r1` to label `l`.
    fn rect(&mut self, l: usize, (c0, c1): (usize, usize), (r0, r1): (usize, usize)) {
        let (w, h) = ((c1 - c0) as u64, (r1 - r0) as u64);
        self.cells[l] += w * h;
        // Sums of arithmetic sequences: (first + last) × count / 2 is a whole number.
        self.sum_c[l] += (c0 + c1 - 1) as u64 * w / 2 * h;
        self.sum_r[l] += (r0 + r1 - 1) as u64 * h / 2 * w;
        let b = &mut self.bbox[l];
        b[0] = b[0].min(c0);
        b[1] = b[1].min(r0);
        b[2] = b[2].max(c1 - 1);
        b[3] = b[3].max(r1 - 1);
    }

    /// Notes that labels `l` and `m` touch (nothing if `m` is 0 or `l`).
    fn pair(&mut self, l: u32, m: u32) {
        if m != l && m != 0 && l != 0 && (l, m) != self.last_pair {
            self.last_pair = (l, m);
            if !self.touching[l as usize].contains(&m) {
                self.touching[l as usize].push(m);
                self.touching[m as usize].push(l);
            }
        }
    }
}

/// The per-label sums of the map cells' labels, from the frame's work cells (every map cell of
/// a labelled work cell carries its label; blocks are clipped to the `gw × gh` image) and the
/// labelled rim cells of `image`, the only other labelled map cells.
fn tally(
    frame: &Frame,
    labels: &[u32],
    image: &Image,
    (gw, gh): (usize, usize),
    k: usize,
) -> Tally {
    let mut t = Tally::new(k);
    let (w, f) = (frame.w, frame.factor);
    // Labelled cells are never on the padding, so every neighbour of a visited cell is inside
    // the frame. Work-cell blocks touch exactly where their work cells are 8-neighbours.
    for fr in 1..frame.h.saturating_sub(1) {
        let row = &labels[fr * w..(fr + 1) * w];
        let down = &labels[(fr + 1) * w..(fr + 2) * w];
        let top = (fr - 1) * f + frame.row0;
        let rows = (top, (top + f).min(gh));
        // Labels lie inside the row's span (free cells, and obstacles enclosed by them).
        let (mut c, end) = frame.spans[fr];
        while c < end {
            let l = row[c];
            let s = c;
            while c < end && row[c] == l {
                c += 1;
            }
            if l == 0 {
                continue;
            }
            // The run is frame columns s..c: map columns from s's block to c - 1's.
            let left = (s - 1) * f + frame.col0;
            let right = ((c - 1) * f + frame.col0).min(gw);
            t.rect(l as usize, (left, right), rows);
            // Each touching pair is seen from its first cell in scan order: the cell right of
            // the run, and the cells below it (diagonals included).
            t.pair(l, row[c]);
            let below = &down[s - 1..=c];
            if below.iter().any(|&m| m != l && m != 0) {
                for &m in below {
                    t.pair(l, m);
                }
            }
        }
    }
    for &i in &image.rim {
        let i = i as usize;
        let (c, r) = (i % gw, i / gw);
        let image = &image.labels;
        let l = image[i];
        t.rect(l as usize, (c, c + 1), (r, r + 1));
        for rr in r.saturating_sub(1)..=(r + 1).min(gh - 1) {
            for cc in c.saturating_sub(1)..=(c + 1).min(gw - 1) {
                t.pair(l, image[rr * gw + cc]);
            }
        }
    }
    t
}

/// Per label `0..k` of the frame's work-cell `labels`: the deepest "inside" cell (free,
/// labelled, its 4-neighbours share its label) with its squared distance (in work cells²) to
/// the nearest cell that is not inside (first in scan order on ties; `usize::MAX` if the room
/// has none), and the room's first free cell (`usize::MAX` if none).
fn centres(
    frame: &Frame,
    labels: &[u32],
    k: usize,
    spare: Spare,
) -> (Vec<(u32, usize)>, Vec<usize>) {
    const NONE: usize = usize::MAX;
    let (w, h) = (frame.w, frame.h);
    let mut inside = spare.bools;
    inside.clear();
    inside.resize(w * h, false);
    let threads = bands::threads(w * h);
    // Labelled cells are never on the padding: the padding rows and columns are skipped and
    // every neighbour of a visited cell is inside the frame. The inside test vectorises.
    bands::rows(&mut inside, w, threads, |first, band| {
        for (j, ins) in band.chunks_exact_mut(w).enumerate() {
            let fr = first + j;
            if fr == 0 || fr + 1 >= h {
                continue;
            }
            let row = &labels[fr * w..(fr + 1) * w];
            let up = &labels[(fr - 1) * w..fr * w];
            let down = &labels[(fr + 1) * w..(fr + 2) * w];
            let free = &frame.free[fr * w..(fr + 1) * w];
            let (lo, hi) = frame.spans[fr];
            for c in lo..hi {
                let l = row[c];
                ins[c] = free[c]
                    & (l != 0)
                    & (row[c - 1] == l)
                    & (row[c + 1] == l)
                    & (up[c] == l)
                    & (down[c] == l);
            }
        }
    });
    let best = edt::deepest((w, h), &frame.spans, &inside, labels, k, spare.u32s);
    // Every room has free cells (labels only spread from free cells), so a room without an
    // inside cell (rare: a room one or two cells wide) falls back to its first free cell.
    let mut first_free = vec![NONE; k];
    if best[1..].iter().any(|b| b.1 == NONE) {
        for (i, (&l, &f)) in labels.iter().zip(&frame.free).enumerate() {
            if f && best[l as usize].1 == NONE && first_free[l as usize] == NONE {
                first_free[l as usize] = i;
            }
        }
    }
    (best, first_free)
}
