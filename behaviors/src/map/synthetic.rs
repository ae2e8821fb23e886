//! Synthetic buildings of known layout: offices on both sides of corridors, the corridors
//! joined by a hall on the left, one door per office, optional furniture. Tests and the demo
//! missions use them because every room's extent is known exactly.

use roomtour_robot::Pose2D;
use roomtour_robot::grid::{Cell, GridError, OccupancyGrid};

/// The layout of a synthetic building (lengths in metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildingSpec {
    /// Number of corridors (each with a row of offices above and below).
    pub corridors: usize,
    /// Offices along each side of a corridor.
    pub offices_per_side: usize,
    /// Mean office width along the corridor; each office varies by up to ±20 %.
    pub office_width_m: f64,
    /// Office depth, from the corridor wall to the outer wall.
    pub office_depth_m: f64,
    /// Width of the corridors and of the hall that joins them.
    pub corridor_width_m: f64,
    /// Door width.
    pub door_width_m: f64,
    /// Wall thickness.
    pub wall_m: f64,
    /// Metres per cell.
    pub resolution: f64,
    /// Whether offices get a desk, chairs and a cabinet.
    pub furniture: bool,
    /// Seed of the office widths, door positions and furniture.
    pub seed: u64,
}

impl Default for BuildingSpec {
    /// Two corridors with four offices on each side: 16 offices plus the corridor system.
    fn default() -> Self {
        Self {
            corridors: 2,
            offices_per_side: 4,
            office_width_m: 4.0,
            office_depth_m: 4.5,
            corridor_width_m: 2.0,
            door_width_m: 0.9,
            wall_m: 0.15,
            resolution: 0.05,
            furniture: false,
            seed: 1,
        }
    }
}

/// What a room of a synthetic building is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoomKind {
    /// An office with one door to its corridor.
    Office,
    /// The corridors and the hall joining them (one connected room).
    Corridors,
}

/// The truth about one room of a synthetic building.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueRoom {
    /// Office or corridor system.
    pub kind: RoomKind,
    /// Floor cells of the room (free or furniture), excluding door openings.
    pub cells: Vec<(usize, usize)>,
    /// Floor area in m² (cells × resolution²), furniture included.
    pub area_m2: f64,
    /// Cells of the door opening(s) in the walls next to this room (offices only).
    pub door_cells: usize,
}

/// A synthetic building: its grid and its rooms.
#[derive(Debug, Clone, PartialEq)]
pub struct Building {
    /// The occupancy grid (outside and walls occupied, furniture occupied).
    pub grid: OccupancyGrid,
    /// Offices first (top row of the first corridor left to right, then its bottom row, …),
    /// the corridor system last.
    pub rooms: Vec<TrueRoom>,
}

/// A small deterministic generator (SplitMix64), so layouts do not depend on a crate's version.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `lo..=hi`.
    fn range(&mut self, lo: usize, hi: usize) -> usize {
        if hi <= lo {
            lo
        } else {
            lo + (self.next() % (hi - lo + 1) as u64) as usize
        }
    }
}

/// Builds the building described by `spec`.
pub fn building(spec: &BuildingSpec) -> Result<Building, GridError> {
    let px = |m: f64| ((m / spec.resolution).round() as usize).max(1);
    let wall = px(spec.wall_m);
    let corr = px(spec.corridor_width_m);
    let depth = px(spec.office_depth_m);
    let door = px(spec.door_width_m);
    let mut rng = SplitMix(spec.seed);
    let widths: Vec<usize> = (0..spec.offices_per_side.max(1))
        .map(|_| {
            let mean = px(spec.office_width_m);
            rng.range(mean * 4 / 5, mean * 6 / 5).max(door + 4)
        })
        .collect();
    let x_hall = wall;
    let x_rooms = x_hall + corr + wall;
    let width = x_rooms + widths.iter().map(|w| w + wall).sum::<usize>();
    let bands = spec.corridors.max(1);
    let band_h = depth + wall + corr + wall + depth + wall;
    let height = wall + bands * band_h;

    let mut cells = vec![Cell::Occupied; width * height];
    let carve = |cells: &mut Vec<Cell>, x0: usize, y0: usize, w: usize, h: usize| {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                cells[y * width + x] = Cell::Free;
            }
        }
    };
    let mut rooms = Vec::new();
    let mut corridor_cells = Vec::new();
    let hall_top = wall + depth + wall;
    let hall_bottom = wall + (bands - 1) * band_h + depth + wall + corr;
    carve(&mut cells, x_hall, hall_top, corr, hall_bottom - hall_top);
    for b in 0..bands {
        let top = wall + b * band_h;
        let corr_y = top + depth + wall;
        carve(&mut cells, x_hall, corr_y, width - wall - x_hall, corr);
        for (row_y, door_y) in [(top, top + depth), (corr_y + corr + wall, corr_y + corr)] {
            let mut x = x_rooms;
            for &w in &widths {
                carve(&mut cells, x, row_y, w, depth);
                let dx = x + rng.range(2, w - door - 2);
                carve(&mut cells, dx, door_y, door, wall);
                let room_cells: Vec<(usize, usize)> = (row_y..row_y + depth)
                    .flat_map(|y| (x..x + w).map(move |xx| (xx, y)))
                    .collect();
                rooms.push(TrueRoom {
                    kind: RoomKind::Office,
                    area_m2: room_cells.len() as f64 * spec.resolution * spec.resolution,
                    cells: room_cells,
                    door_cells: door * wall,
                });
                if spec.furniture {
                    furnish(
                        &mut cells,
                        width,
                        &mut rng,
                        x,
                        row_y,
                        w,
                        depth,
                        px,
                        door_y == row_y + depth,
                    );
                }
                x += w + wall;
            }
        }
    }
    for y in 0..height {
        for x in 0..width {
            let inside_hall = x >= x_hall && x < x_hall + corr && y >= hall_top && y < hall_bottom;
            let inside_corr = (0..bands).any(|b| {
                let cy = wall + b * band_h + depth + wall;
                y >= cy && y < cy + corr && x >= x_hall && x < width - wall
            });
            if inside_hall || inside_corr {
                corridor_cells.push((x, y));
            }
        }
    }
    rooms.push(TrueRoom {
        kind: RoomKind::Corridors,
        area_m2: corridor_cells.len() as f64 * spec.resolution * spec.resolution,
        cells: corridor_cells,
        door_cells: 0,
    });
    let grid = OccupancyGrid::from_cells(width, height, cells, spec.resolution, Pose2D::default())?;
    Ok(Building { grid, rooms })
}

/// A desk with four chair legs near the middle of the office and a cabinet against the outer
/// wall, all clear of the door side so the office stays one open space.
#[allow(clippy::too_many_arguments)]
fn furnish(
    cells: &mut [Cell],
    width: usize,
    rng: &mut SplitMix,
    x: usize,
    y: usize,
    w: usize,
    h: usize,
    px: impl Fn(f64) -> usize,
    door_below: bool,
) {
    let mut block = |x0: usize, y0: usize, bw: usize, bh: usize| {
        for yy in y0..y0 + bh {
            for xx in x0..x0 + bw {
                cells[yy * width + xx] = Cell::Occupied;
            }
        }
    };
    let (dw, dh) = (px(1.2).min(w / 3), px(0.6).min(h / 4));
    let dx = x + rng.range(w / 3, w - w / 3 - dw);
    let dy = y + h / 2 - dh / 2;
    block(dx, dy, dw, dh);
    let leg = px(0.05).max(1);
    for (lx, ly) in [(0, 0), (px(0.4), 0), (0, px(0.4)), (px(0.4), px(0.4))] {
        block(dx + dw / 2 + lx - px(0.2), dy + dh + px(0.3) + ly, leg, leg);
    }
    let cw = px(0.8).min(w / 3);
    let cy = if door_below { y } else { y + h - px(0.4) };
    block(x + w - cw, cy, cw, px(0.4));
}

/// Writes `grid` as an 8-bit grey PNG: free 255, occupied 0, unknown 205 (a bare map image
/// that [`super::load_map`] reads back to the same cells).
pub fn save_grid_png(
    grid: &OccupancyGrid,
    path: &std::path::Path,
) -> Result<(), image::ImageError> {
    let data: Vec<u8> = grid
        .cells()
        .iter()
        .map(|c| match c {
            Cell::Free => 255,
            Cell::Occupied => 0,
            Cell::Unknown => 205,
        })
        .collect();
    image::GrayImage::from_raw(grid.width() as u32, grid.height() as u32, data)
        .ok_or_else(|| {
            image::ImageError::Parameter(image::error::ParameterError::from_kind(
                image::error::ParameterErrorKind::DimensionMismatch,
            ))
        })?
        .save_with_format(path, image::ImageFormat::Png)
}
