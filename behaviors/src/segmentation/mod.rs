//! Room segmentation: splitting an occupancy grid's free space into rooms.
//!
//! Methods ([`Method`]):
//! * [`Method::Morphological`]: the seed's method (ipa_room_segmentation's morphological
//!   segmentation), exact but in linear time; see [`morphological`].
//! * [`Method::DistanceTree`] (the default): a door-aware watershed of the Euclidean distance
//!   map with small-room merging and furniture handling; see [`distance_tree`].
//!
//! Every method returns a [`Segmentation`]: a label per cell (0 = no room, 1..=N) and a
//! [`Room`] per label.

mod components;
pub mod distance_tree;
mod edt;
mod merge;
pub mod morphological;
mod output;
mod rooms;
mod wavefront;

use std::fmt;
use std::str::FromStr;

use roomtour_core::grid::OccupancyGrid;
use serde::{Deserialize, Serialize};

pub use distance_tree::DistanceTreeParams;
pub use morphological::MorphologicalParams;
pub use output::{OutputError, picture_png, write_labels_png, write_picture_png};
pub use rooms::{MetricBox, PixelBox, Room};

/// A segmentation method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// ipa_room_segmentation's morphological method (the seed's).
    Morphological,
    /// Door-aware watershed of the distance map (roomtour's default).
    #[default]
    DistanceTree,
}

impl Method {
    /// Every method, default first.
    pub const ALL: [Method; 2] = [Method::DistanceTree, Method::Morphological];

    /// The method's name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Morphological => "morphological",
            Method::DistanceTree => "distance-tree",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
                format!(
                    "unknown method `{s}` (expected one of: {})",
                    names.join(", ")
                )
            })
    }
}

/// Parameters of all methods (only the chosen method's are used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Morphological method.
    pub morphological: MorphologicalParams,
    /// Distance-tree method.
    pub distance_tree: DistanceTreeParams,
    /// Obstacle islands (not touching the image border) whose bounding box is at most this
    /// long on both sides count as furniture: ignored when looking for doors (m).
    pub furniture_extent_m: f64,
    /// Rooms smaller than this join the neighbour they share most border with (m²).
    pub min_room_m2: f64,
    /// Rooms sharing a border longer than this become one room (m): wider than any door.
    pub max_shared_border_m: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            morphological: MorphologicalParams::default(),
            distance_tree: DistanceTreeParams::default(),
            furniture_extent_m: 1.0,
            min_room_m2: 1.0,
            max_shared_border_m: 2.0,
        }
    }
}

/// The rooms of a map.
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// The method that made it.
    pub method: Method,
    /// Grid width in cells.
    pub width: usize,
    /// Grid height in cells.
    pub height: usize,
    /// Metres per cell.
    pub resolution: f64,
    /// Room id per cell in image order (row 0 at the top); 0 = no room.
    pub labels: Vec<u32>,
    /// One entry per room id, in id order (`rooms[i].id == i + 1`).
    pub rooms: Vec<Room>,
}

impl Segmentation {
    /// The room id of cell (`col`, `row`); 0 outside any room or outside the grid.
    pub fn label(&self, col: usize, row: usize) -> u32 {
        if col < self.width && row < self.height {
            self.labels[row * self.width + col]
        } else {
            0
        }
    }

    /// The room with id `id`.
    pub fn room(&self, id: u32) -> Option<&Room> {
        id.checked_sub(1).and_then(|i| self.rooms.get(i as usize))
    }
}

/// Segments `grid` with `method` and the default parameters.
pub fn segment(grid: &OccupancyGrid, method: Method) -> Segmentation {
    segment_with(grid, method, &Params::default())
}

/// Segments `grid` with `method` and `params`.
pub fn segment_with(grid: &OccupancyGrid, method: Method, params: &Params) -> Segmentation {
    let (w, h) = (grid.width(), grid.height());
    let res = grid.resolution();
    let free: Vec<bool> = grid.cells().iter().map(|c| c.is_free()).collect();
    let cells_of = |m2: f64| (m2 / (res * res)).ceil() as u64;
    let (labels, count) = match method {
        Method::Morphological => {
            let mut labels = morphological::seeds(w, h, &free, res, &params.morphological);
            wavefront::grow(w, h, &free, &mut labels);
            let count = pockets_to_rooms(
                w,
                h,
                &free,
                &mut labels,
                params.morphological.lower_m2 / (res * res),
            );
            (labels, count)
        }
        Method::DistanceTree => {
            let furniture = furniture_islands(w, h, &free, params.furniture_extent_m / res);
            let open: Vec<bool> = free.iter().zip(&furniture).map(|(f, i)| *f || *i).collect();
            let blocked: Vec<bool> = open.iter().map(|o| !o).collect();
            let d2 = edt::squared_distance(w, h, &blocked);
            let mut labels = distance_tree::basins(w, h, &open, &d2, res, &params.distance_tree);
            let count = labels.iter().copied().max().unwrap_or(0);
            let rules = merge::MergeRules {
                min_cells: cells_of(params.min_room_m2),
                max_shared_border: (params.max_shared_border_m / res).round() as u64,
            };
            let mut count = merge::merge_regions(w, h, &mut labels, count, rules);
            absorb_enclosed_obstacles(w, h, &open, &mut labels);
            // Regions that are only furniture (islands with no free cell) cannot be rooms.
            count = drop_rooms_without_free_cells(&free, &mut labels, count);
            (labels, count)
        }
    };
    let rooms = rooms::describe(grid, &labels, count);
    Segmentation {
        method,
        width: w,
        height: h,
        resolution: res,
        labels,
        rooms,
    }
}

/// Labels the free pockets that no room reached: each 8-connected pocket of more than
/// `min_cells` cells becomes a room, smaller ones stay 0. Returns the number of labels, after
/// renumbering all labels 1.. in order of first appearance.
fn pockets_to_rooms(w: usize, h: usize, free: &[bool], labels: &mut [u32], min_cells: f64) -> u32 {
    let pocket: Vec<bool> = free
        .iter()
        .zip(labels.iter())
        .map(|(f, l)| *f && *l == 0)
        .collect();
    let (pockets, sizes) = components::label_components(w, h, &pocket);
    let base = labels.iter().copied().max().unwrap_or(0);
    for (l, p) in labels.iter_mut().zip(&pockets) {
        if *p != 0 && f64::from(sizes[*p as usize]) > min_cells {
            *l = base + *p;
        }
    }
    renumber(labels)
}

/// Renumbers labels 1.. in order of first appearance; returns the count.
fn renumber(labels: &mut [u32]) -> u32 {
    let max = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut map = vec![0u32; max + 1];
    let mut next = 0;
    for l in labels.iter_mut() {
        if *l != 0 {
            if map[*l as usize] == 0 {
                next += 1;
                map[*l as usize] = next;
            }
            *l = map[*l as usize];
        }
    }
    next
}

/// Non-free 8-connected islands that do not touch the image border and whose bounding box is
/// at most `extent` cells on both sides.
fn furniture_islands(w: usize, h: usize, free: &[bool], extent: f64) -> Vec<bool> {
    let blocked: Vec<bool> = free.iter().map(|f| !f).collect();
    let (comp, sizes) = components::label_components(w, h, &blocked);
    let k = sizes.len();
    let mut bbox = vec![[usize::MAX, usize::MAX, 0, 0]; k];
    let mut border = vec![false; k];
    for r in 0..h {
        for c in 0..w {
            let l = comp[r * w + c] as usize;
            if l == 0 {
                continue;
            }
            let b = &mut bbox[l];
            b[0] = b[0].min(c);
            b[1] = b[1].min(r);
            b[2] = b[2].max(c);
            b[3] = b[3].max(r);
            if r == 0 || c == 0 || r + 1 == h || c + 1 == w {
                border[l] = true;
            }
        }
    }
    let small: Vec<bool> = (0..k)
        .map(|l| {
            l != 0
                && !border[l]
                && ((bbox[l][2] - bbox[l][0] + 1) as f64) <= extent
                && ((bbox[l][3] - bbox[l][1] + 1) as f64) <= extent
        })
        .collect();
    comp.iter().map(|&l| small[l as usize]).collect()
}

/// Gives each non-free island that is enclosed by exactly one room (it touches no other room,
/// no unlabelled free cell and not the image border) that room's label: furniture, pillars
/// and similar obstacles belong to the room around them.
fn absorb_enclosed_obstacles(w: usize, h: usize, open: &[bool], labels: &mut [u32]) {
    let blocked: Vec<bool> = (0..w * h).map(|i| !open[i] && labels[i] == 0).collect();
    let (comp, sizes) = components::label_components(w, h, &blocked);
    const MIXED: u32 = u32::MAX;
    let mut around = vec![0u32; sizes.len()];
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            let l = comp[i] as usize;
            if l == 0 {
                continue;
            }
            if r == 0 || c == 0 || r + 1 == h || c + 1 == w {
                around[l] = MIXED;
                continue;
            }
            wavefront::for_neighbours(w, h, r, c, |j| {
                if comp[j] == 0 {
                    let m = if labels[j] == 0 { MIXED } else { labels[j] };
                    around[l] = match around[l] {
                        0 => m,
                        x if x == m => x,
                        _ => MIXED,
                    };
                }
            });
        }
    }
    for i in 0..w * h {
        let l = comp[i] as usize;
        if l != 0 && around[l] != 0 && around[l] != MIXED {
            labels[i] = around[l];
        }
    }
}

/// Clears labels that cover no free cell and renumbers; returns the count.
fn drop_rooms_without_free_cells(free: &[bool], labels: &mut [u32], count: u32) -> u32 {
    let mut has_free = vec![false; count as usize + 1];
    for (l, f) in labels.iter().zip(free) {
        if *f {
            has_free[*l as usize] = true;
        }
    }
    for l in labels.iter_mut() {
        if !has_free[*l as usize] {
            *l = 0;
        }
    }
    renumber(labels)
}
