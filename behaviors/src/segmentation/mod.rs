//! Room segmentation: splitting an occupancy grid's free space into rooms.
//!
//! Methods ([`Method`]):
//! * [`Method::Morphological`]: the seed's method (ipa_room_segmentation's morphological
//!   segmentation), exact but in linear time; see [`morphological`].
//! * [`Method::DistanceTree`] (the default): a door-aware watershed of the Euclidean distance
//!   map with small-room merging and furniture handling; see [`distance_tree`].
//! * [`Method::Voronoi`]: cuts along the narrow passages of the generalized Voronoi diagram
//!   (ipa_room_segmentation's Voronoi method); see [`voronoi`].
//!
//! Every method returns a [`Segmentation`]: a label per cell (0 = no room, 1..=N) and a
//! [`Room`] per label.
//!
//! Cells are indexed with `u32` inside, and the level tree tags its slots in the top two bits:
//! grids of up to 2^30 cells (a 32768 × 32768 map, ten times the map loaders' default limit of
//! 100 million cells) are supported.

pub(crate) mod bands;
mod components;
pub mod distance_threshold;
pub mod distance_tree;
mod edt;
mod frame;
mod level_tree;
mod merge;
pub mod morphological;
mod output;
mod phases;
mod rooms;
pub mod voronoi;
mod wavefront;

use std::fmt;
use std::str::FromStr;

use roomtour_robot::grid::OccupancyGrid;
use serde::{Deserialize, Serialize};

use frame::Frame;
use phases::Laps;

pub use distance_threshold::DistanceThresholdParams;
pub use distance_tree::DistanceTreeParams;
pub use morphological::MorphologicalParams;
pub use output::{OutputError, picture_png, write_labels_png, write_picture_png};
pub use phases::PhaseTimes;
pub use rooms::{MetricBox, PixelBox, Room};
pub use voronoi::VoronoiParams;

/// A segmentation method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// ipa_room_segmentation's morphological method (the seed's).
    Morphological,
    /// Door-aware watershed of the distance map.
    DistanceTree,
    /// ipa_room_segmentation's distance method (best single distance threshold), with
    /// roomtour's furniture handling and merging.
    Distance,
    /// Cuts at the critical points of the generalized Voronoi diagram (after
    /// ipa_room_segmentation's Voronoi method), with merging and furniture handling. The
    /// default: it measures best on the benchmark maps (`docs/benchmarks.md`: the highest mean
    /// precision and recall, with and without furniture).
    #[default]
    Voronoi,
}

impl Method {
    /// Every method, default first.
    pub const ALL: [Method; 4] = [
        Method::Voronoi,
        Method::DistanceTree,
        Method::Distance,
        Method::Morphological,
    ];

    /// The method's name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Morphological => "morphological",
            Method::DistanceTree => "distance-tree",
            Method::Distance => "distance",
            Method::Voronoi => "voronoi",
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
    /// Distance-threshold method.
    pub distance: DistanceThresholdParams,
    /// Voronoi method.
    pub voronoi: VoronoiParams,
    /// Obstacle islands (not touching the image border) whose bounding box is at most this
    /// long on both sides count as furniture: ignored when looking for doors (m).
    pub furniture_extent_m: f64,
    /// Rooms smaller than this join the neighbour they share most border with (m²).
    pub min_room_m2: f64,
    /// A free area smaller than this that touches no room (a speck inside a wall) is no room
    /// (m²): less than a robot's footprint.
    pub min_isolated_m2: f64,
    /// Rooms sharing a border longer than this become one room (m): wider than any door.
    pub max_shared_border_m: f64,
    /// The distance-based methods work on cells about this long (m): a finer map is pooled
    /// by the largest whole factor that keeps work cells at most this long, a work cell being
    /// free only if all its map cells are, and the labels are carried back to the map's cells.
    /// Rooms and doors are metres wide, so 0.1 m cells find the same rooms at a quarter of
    /// the cost of 0.05 m cells; 0 works on the map's cells. The morphological method always
    /// works on the map's cells, as the seed's method does.
    pub work_cell_m: f64,
}

impl Params {
    /// Map cells per work cell along each axis for a map of `resolution` m per cell (≥ 1).
    pub fn work_factor(&self, resolution: f64) -> usize {
        // The small slack keeps 0.1 / 0.05 at 2 whatever the rounding of either value.
        let f = (self.work_cell_m / resolution + 1e-6).floor();
        if f.is_finite() && f >= 1.0 {
            f.min(64.0) as usize
        } else {
            1
        }
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            morphological: MorphologicalParams::default(),
            distance_tree: DistanceTreeParams::default(),
            distance: DistanceThresholdParams::default(),
            voronoi: VoronoiParams::default(),
            furniture_extent_m: 1.0,
            min_room_m2: 1.0,
            min_isolated_m2: 0.2,
            max_shared_border_m: 2.0,
            work_cell_m: 0.1,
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
    /// Metres per work cell: the cell size the method segmented on (see
    /// [`Params::work_cell_m`]); `resolution` where the method worked on the map's cells.
    pub work_resolution: f64,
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
    segment_timed(grid, method, params).0
}

/// Segments `grid` with `method` and `params`, and says how long each phase took.
pub fn segment_timed(
    grid: &OccupancyGrid,
    method: Method,
    params: &Params,
) -> (Segmentation, PhaseTimes) {
    let mut laps = Laps::start();
    let (gw, gh) = (grid.width(), grid.height());
    let res = grid.resolution();
    let factor = match method {
        Method::Morphological => 1,
        _ => params.work_factor(res),
    };
    let work_res = res * factor as f64;
    let empty = Segmentation {
        method,
        width: gw,
        height: gh,
        resolution: res,
        work_resolution: work_res,
        labels: Vec::new(),
        rooms: Vec::new(),
    };
    let Some(frame) = Frame::new(grid, factor) else {
        let labels = vec![0; gw * gh];
        return (Segmentation { labels, ..empty }, laps.finish());
    };
    laps.lap("frame");
    let cells_of = |m2: f64| (m2 / (work_res * work_res)).ceil() as u64;
    let (labels, count, spare) = match method {
        Method::Morphological => {
            let (mut labels, u32s) =
                morphological::seeds(&frame, res, &params.morphological, &mut laps);
            laps.lap("paint");
            wavefront::grow(&frame.nb, frame.span_ranges(), &frame.free, &mut labels);
            laps.lap("grow");
            let min_pocket = params.morphological.lower_m2 / (res * res);
            let count = pockets_to_rooms(&frame, &frame.free, &mut labels, min_pocket);
            // The wavefront's scratch is bytes, not flags: no bool buffer to hand on.
            let bools = Vec::new();
            (labels, count, Spare { u32s, bools })
        }
        Method::DistanceTree | Method::Distance | Method::Voronoi => {
            distance_labels(&frame, method, work_res, params, cells_of, &mut laps)
        }
    };
    laps.lap("labels");
    let (rooms, labels) = if frame.factor == 1 {
        // Work cells are map cells: the facts need only the frame's labels, whose memory
        // then becomes the image's (no second image-sized buffer).
        let image = frame::Image {
            labels: Vec::new(),
            rim: Vec::new(),
            count,
        };
        let rooms = rooms::describe(grid, &frame, &labels, &image, spare);
        laps.lap("rooms");
        let labels = frame.unpad(labels, gw, gh);
        laps.lap("to_image");
        (rooms, labels)
    } else {
        // Slivers of free map cells that pooling closed are rooms on the same terms as
        // isolated free areas on the map's cells.
        let min_sliver = (params.min_isolated_m2 / (res * res)).ceil() as u64;
        let image = frame.to_image(grid, &labels, count, min_sliver);
        laps.lap("to_image");
        let rooms = rooms::describe(grid, &frame, &labels, &image, spare);
        laps.lap("rooms");
        (rooms, image.labels)
    };
    let seg = Segmentation {
        labels,
        rooms,
        ..empty
    };
    (seg, laps.finish())
}

/// Buffers of the frame's size that a segmentation method no longer needs, for the room facts
/// to reuse (memory already in use costs no page faults; a large part of a segmentation's time
/// in a new process is the kernel handing out fresh pages).
#[derive(Default)]
pub(crate) struct Spare {
    /// Room for `u32`s, any length and values.
    pub u32s: Vec<u32>,
    /// Room for `bool`s, any length and values (possibly none).
    pub bools: Vec<bool>,
}

/// The distance-based methods: furniture islands opened, distance map, regions, merging,
/// enclosed obstacles absorbed.
fn distance_labels(
    frame: &Frame,
    method: Method,
    res: f64,
    params: &Params,
    cells_of: impl Fn(f64) -> u64,
    laps: &mut Laps,
) -> (Vec<u32>, u32, Spare) {
    let (w, h) = (frame.w, frame.h);
    let islands = components::islands(w, h, &frame.free);
    // Furniture: islands whose bounding box is small on both sides. Pooling can make an
    // island up to one work cell longer (a block that it only partly covers at each end).
    let slack = if frame.factor > 1 { 1.0 } else { 0.0 };
    let extent = params.furniture_extent_m / res + slack;
    let furniture: Vec<bool> = islands
        .bbox
        .iter()
        .enumerate()
        .map(|(k, b)| {
            k != 0 && ((b[2] - b[0] + 1) as f64) <= extent && ((b[3] - b[1] + 1) as f64) <= extent
        })
        .collect();
    let open: Vec<bool> = frame
        .free
        .iter()
        .zip(&islands.id)
        .map(|(f, &id)| *f || furniture[id as usize])
        .collect();
    laps.lap("furniture");
    let d2 = edt::squared_distance_open(w, h, &open);
    laps.lap("edt");
    let mut labels = match method {
        Method::Distance => {
            let mut seeds = distance_threshold::seeds(frame, &open, &d2, res, &params.distance);
            wavefront::grow(&frame.nb, frame.span_ranges(), &open, &mut seeds);
            seeds
        }
        Method::Voronoi => voronoi::regions(frame, &open, &d2, res, &params.voronoi),
        _ => distance_tree::basins(&frame.nb, &open, &d2, res, &params.distance_tree),
    };
    laps.lap("regions");
    let min_pocket = params.min_room_m2 / (res * res);
    let count = pockets_to_rooms(frame, &open, &mut labels, min_pocket);
    let rules = merge::MergeRules {
        min_cells: cells_of(params.min_room_m2),
        min_isolated_cells: cells_of(params.min_isolated_m2),
        // Only the distance tree and the Voronoi cuts put boundaries into doors; a wavefront
        // boundary between two seeds may cross open floor, so its length says nothing.
        max_shared_border: if method == Method::Distance {
            u64::MAX
        } else {
            (params.max_shared_border_m / res).round() as u64
        },
        max_border_share: if method == Method::Voronoi {
            params.voronoi.max_border_share
        } else {
            f64::INFINITY
        },
    };
    laps.lap("pockets");
    let count = merge::merge_regions(w, h, &mut labels, count, rules);
    laps.lap("merge");
    absorb_enclosed_obstacles(frame, &islands, &open, &d2, &mut labels, count);
    // Regions that are only furniture (islands with no free cell) cannot be rooms.
    let count = drop_rooms_without_free_cells(frame, &mut labels, count);
    (
        labels,
        count,
        Spare {
            u32s: d2,
            bools: open,
        },
    )
}

/// Labels the pockets of `open` cells (all inside the frame's spans) that no room reached:
/// each 8-connected pocket of more than `min_cells` cells becomes a room, smaller ones stay 0.
/// Returns the number of labels, after renumbering all labels 1.. in order of first
/// appearance.
fn pockets_to_rooms(frame: &Frame, open: &[bool], labels: &mut [u32], min_cells: f64) -> u32 {
    let (w, h) = (frame.w, frame.h);
    // The pockets' runs, found without a mask of their own.
    let (runs, row_start, mut sets) =
        components::connected_runs(w, h, |r| frame.spans[r], |i| open[i] && labels[i] == 0);
    if !runs.is_empty() {
        let mut size = vec![0u64; runs.len()];
        for (k, &(s, e)) in runs.iter().enumerate() {
            size[sets.find(k as u32) as usize] += u64::from(e - s + 1);
        }
        // New labels above the existing ones, in scan order of each pocket's first run.
        let mut next = max_label(frame, labels);
        let mut id_of_root = vec![0u32; runs.len()];
        for r in 0..h {
            let row_runs = row_start[r]..row_start[r + 1];
            for (k, &(s, e)) in runs
                .iter()
                .enumerate()
                .take(row_runs.end)
                .skip(row_runs.start)
            {
                let root = sets.find(k as u32) as usize;
                if size[root] as f64 <= min_cells {
                    continue;
                }
                if id_of_root[root] == 0 {
                    next += 1;
                    id_of_root[root] = next;
                }
                let (s, e) = (s as usize, e as usize);
                labels[r * w + s..=r * w + e].fill(id_of_root[root]);
            }
        }
    }
    renumber(frame, labels)
}

/// The largest label (0 if none) of `labels`, all of which lie inside the frame's spans.
fn max_label(frame: &Frame, labels: &[u32]) -> u32 {
    frame
        .span_ranges()
        .filter_map(|cells| labels[cells].iter().copied().max())
        .max()
        .unwrap_or(0)
}

/// Renumbers labels (all inside the frame's spans) 1.. in order of first appearance; returns
/// the count.
fn renumber(frame: &Frame, labels: &mut [u32]) -> u32 {
    let max = max_label(frame, labels) as usize;
    let mut map = vec![0u32; max + 1];
    let mut next = 0;
    for cells in frame.span_ranges() {
        for l in &mut labels[cells] {
            if *l != 0 {
                if map[*l as usize] == 0 {
                    next += 1;
                    map[*l as usize] = next;
                }
                *l = map[*l as usize];
            }
        }
    }
    next
}

/// Gives each obstacle island that is enclosed by exactly one room (every open cell next to
/// it has that room's label) that room's label: furniture, pillars and similar obstacles
/// belong to the room around them. Islands are never on the frame's outer ring.
fn absorb_enclosed_obstacles(
    frame: &Frame,
    islands: &components::Islands,
    open: &[bool],
    d2: &[u32],
    labels: &mut [u32],
    count: u32,
) {
    const MIXED: u32 = u32::MAX;
    let k = islands.bbox.len();
    if k <= 1 || count == 0 {
        return;
    }
    let mut around = vec![0u32; k];
    for i in 0..open.len() {
        // Only open cells next to a closed cell (squared distance 1 or 2) touch an island.
        if !open[i] || d2[i] > 2 {
            continue;
        }
        let m = if labels[i] == 0 { MIXED } else { labels[i] };
        for &o in &frame.nb {
            let id = islands.id[i.wrapping_add_signed(o)] as usize;
            if id != 0 && !open[i.wrapping_add_signed(o)] {
                around[id] = match around[id] {
                    0 => m,
                    x if x == m => x,
                    _ => MIXED,
                };
            }
        }
    }
    // Only islands with one room around them change; most maps have few or none.
    if around.iter().all(|&a| a == 0 || a == MIXED) {
        return;
    }
    for (i, &id) in islands.id.iter().enumerate() {
        let a = around[id as usize];
        if id != 0 && !open[i] && a != 0 && a != MIXED {
            labels[i] = a;
        }
    }
}

/// Clears labels that cover no free cell and renumbers; returns the count.
fn drop_rooms_without_free_cells(frame: &Frame, labels: &mut [u32], count: u32) -> u32 {
    let mut has_free = vec![false; count as usize + 1];
    for (l, f) in labels.iter().zip(&frame.free) {
        if *f {
            has_free[*l as usize] = true;
        }
    }
    // Labels are already 1..=count in order of first appearance (merging renumbers them and
    // an absorbed island comes after the room cell above it): nothing to do if no room goes.
    if has_free[1..].iter().all(|&f| f) {
        return count;
    }
    for l in labels.iter_mut() {
        if !has_free[*l as usize] {
            *l = 0;
        }
    }
    renumber(frame, labels)
}
