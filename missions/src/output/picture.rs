//! The mission picture (`--picture OUT.png`): the map with the rooms coloured and numbered,
//! the robot's path, the start, the dirt spots, and below the map a legend naming every mark:
//! the path (dark blue line), the start (black ring, white centre), dirt cleaned (green dot),
//! cleaning failed (red dot), found but not cleaned (orange dot), never found (magenta cross),
//! rooms the mission could not reach (hatched), rooms not inspected to the end (grey), walls and
//! furniture (dark), unknown space (mid grey), the viewpoints the robot inspected from (teal
//! dots) and the reachable floor of inspected rooms the camera never saw (red).

use std::collections::HashMap;
use std::path::Path;

use image::{Rgb, RgbImage};
use roomtour_adapters::sim::Simulator;
use roomtour_behaviors::drawing::font::{draw_text, fill_rect, text_height, text_width};
use roomtour_behaviors::drawing::{draw_room_label, label_scale, room_colour};
use roomtour_behaviors::mission::{
    DirtLedger, DirtStatus, PoseStatus, RoomLedger, RoomPlan, RoomStatus,
};
use roomtour_core::Userdata;
use roomtour_robot::grid::{Cell, OccupancyGrid};

/// Why the picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// The map is larger than a picture should be.
    #[error("map of {0}x{1} cells is too large to draw")]
    TooLarge(usize, usize),
    /// The file could not be written.
    #[error(transparent)]
    Image(#[from] image::ImageError),
}

/// Largest map drawn, cells.
const MAX_CELLS: usize = 40_000_000;

const PATH: Rgb<u8> = Rgb([10, 20, 110]);
const CLEANED: Rgb<u8> = Rgb([0, 160, 0]);
const FAILED: Rgb<u8> = Rgb([220, 0, 0]);
const NOT_CLEANED: Rgb<u8> = Rgb([255, 140, 0]);
const NOT_FOUND: Rgb<u8> = Rgb([220, 0, 220]);
const VIEWPOINT: Rgb<u8> = Rgb([0, 130, 130]);
/// Reachable floor of an inspected room that the camera never saw.
const UNSEEN: [u8; 3] = [235, 30, 30];
const WALL: [u8; 3] = [40, 40, 40];
const UNKNOWN: [u8; 3] = [170, 170, 170];
/// Stripes of an unreachable room.
const HATCH: [u8; 3] = [80, 80, 80];
/// Fill of a room the mission did not finish (pending or cut short).
const UNFINISHED: [u8; 3] = [215, 215, 215];

/// How a room is filled, from its status in the ledger.
#[derive(Clone, Copy)]
enum Fill {
    Colour(u32),
    Hatched(u32),
    Unfinished,
}

impl Fill {
    /// The colour of pixel (`x`, `y`) of a room filled this way.
    fn at(self, x: usize, y: usize) -> [u8; 3] {
        match self {
            Fill::Colour(id) => pale(room_colour(id)),
            // Diagonal stripes, 2 of every 6 pixels: visible at any zoom, the room colour shows.
            Fill::Hatched(_) if (x + y) % 6 < 2 => HATCH,
            // Id 0 is the legend's sample: stripes on white, no room's colour.
            Fill::Hatched(0) => [250, 250, 250],
            Fill::Hatched(id) => pale(room_colour(id)),
            Fill::Unfinished => UNFINISHED,
        }
    }
}

/// The segmentation picture's room colour, halfway to white: the dark path must stand out on
/// every room.
fn pale(c: [u8; 3]) -> [u8; 3] {
    c.map(|v| ((u16::from(v) + 255) / 2) as u8)
}

/// Draws the picture of a finished mission to `path`.
pub fn draw(
    path: &Path,
    map: &OccupancyGrid,
    userdata: &Userdata,
    sim: Option<&Simulator>,
) -> Result<(), PictureError> {
    render(map, userdata, sim)?.save(path)?;
    Ok(())
}

/// The picture of a finished mission: the map (its size in pixels, one cell per pixel) with the
/// legend strip below it (the picture is widened if the map is too narrow for the legend).
pub fn render(
    map: &OccupancyGrid,
    userdata: &Userdata,
    sim: Option<&Simulator>,
) -> Result<RgbImage, PictureError> {
    let (w, h) = (map.width(), map.height());
    if w.saturating_mul(h) > MAX_CELLS || w == 0 || h == 0 {
        return Err(PictureError::TooLarge(w, h));
    }
    let plan = userdata.get_ref::<RoomPlan>("room_plan").ok();
    let ledger = userdata.get_ref::<RoomLedger>("rooms").ok();
    let statuses: HashMap<u32, RoomStatus> = ledger
        .map(|l| l.rooms.iter().map(|r| (r.id, r.status)).collect())
        .unwrap_or_default();
    let fill = |id: u32| match statuses.get(&id) {
        Some(RoomStatus::Unreachable) => Fill::Hatched(id),
        Some(RoomStatus::Pending | RoomStatus::Visiting) => Fill::Unfinished,
        _ => Fill::Colour(id),
    };
    let scale = label_scale(w, h).max(2);
    let legend = Legend::new(scale);
    let (lw, lh) = legend.size(w);
    let width = w.max(lw);
    let mut img = RgbImage::from_pixel(width as u32, (h + lh) as u32, Rgb([255, 255, 255]));
    for row in 0..h {
        for col in 0..w {
            let c = match map.get(col, row) {
                Some(Cell::Free) => {
                    let id = plan.map_or(0, |p| p.labels.at_cell(col, row));
                    if id == 0 {
                        [250, 250, 250]
                    } else {
                        fill(id).at(col, row)
                    }
                }
                Some(Cell::Occupied) => WALL,
                _ => UNKNOWN,
            };
            img.put_pixel(col as u32, row as u32, Rgb(c));
        }
    }
    for room in ledger.iter().flat_map(|l| &l.rooms) {
        for &[row, col, len] in room.coverage.iter().flat_map(|c| &c.unseen) {
            for c in col..col.saturating_add(len) {
                if (c as usize) < w && (row as usize) < h {
                    img.put_pixel(c, row, Rgb(UNSEEN));
                }
            }
        }
    }
    let t = map.transform();
    let to_px = |x: f64, y: f64| t.world_to_image(x, y);
    if let Some(sim) = sim {
        let traj = sim.report().trajectory;
        for pair in traj.windows(2) {
            let a = to_px(pair[0].x, pair[0].y);
            let b = to_px(pair[1].x, pair[1].y);
            line(&mut img, a, b, PATH);
        }
    }
    let view_r = (0.08 / map.resolution()).max(1.5);
    for room in ledger.iter().flat_map(|l| &l.rooms) {
        for p in room
            .poses
            .iter()
            .filter(|p| p.status == PoseStatus::Reached)
        {
            disc(&mut img, to_px(p.pose.x, p.pose.y), view_r, VIEWPOINT);
        }
    }
    // Ids over the path (they must stay readable), under the dirt and the start.
    if let Some(p) = plan {
        let label = label_scale(w, h);
        for room in &p.rooms {
            let (cx, cy) = to_px(room.centre.0, room.centre.1);
            if cx >= 0.0 && cy >= 0.0 && (cx as usize) < w && (cy as usize) < h {
                draw_room_label(&mut img, [cx as usize, cy as usize], room.id, label);
            }
        }
    }
    let dot_r = (0.2 / map.resolution()).max(2.0);
    if let Some(p) = plan {
        start_mark(&mut img, to_px(p.start.x, p.start.y), dot_r);
    }
    if let Ok(dirt) = userdata.get_ref::<DirtLedger>("dirt") {
        for s in &dirt.spots {
            disc(&mut img, to_px(s.x, s.y), dot_r, dirt_colour(s.status));
        }
        if let Some(sim) = sim {
            for d in sim.ground_truth().dirt {
                let found = dirt
                    .spots
                    .iter()
                    .any(|s| (s.x - d.x).hypot(s.y - d.y) <= crate::output::report::FOUND_RADIUS_M);
                if !found {
                    cross(&mut img, to_px(d.x, d.y), dot_r * 1.5, NOT_FOUND);
                }
            }
        }
    }
    legend.draw(&mut img, h, width, dot_r.min(3.0 * scale as f64));
    Ok(img)
}

fn dirt_colour(status: DirtStatus) -> Rgb<u8> {
    match status {
        DirtStatus::Cleaned => CLEANED,
        DirtStatus::Failed => FAILED,
        DirtStatus::Unprocessed | DirtStatus::Unreached => NOT_CLEANED,
    }
}

/// One mark the legend explains.
#[derive(Clone, Copy)]
enum Mark {
    Path,
    Start,
    Dot(Rgb<u8>),
    Cross,
    RoomId,
    Swatch(Fill),
    Solid([u8; 3]),
}

/// The legend strip: rows of (mark, words), wrapped to the picture's width.
struct Legend {
    scale: usize,
    entries: Vec<(Mark, &'static str)>,
}

impl Legend {
    fn new(scale: usize) -> Self {
        Self {
            scale,
            entries: vec![
                (Mark::RoomId, "room id"),
                (Mark::Path, "robot path"),
                (Mark::Start, "start"),
                (Mark::Dot(CLEANED), "dirt cleaned"),
                (Mark::Dot(FAILED), "dirt: cleaning failed"),
                (Mark::Dot(NOT_CLEANED), "dirt found, not cleaned"),
                (Mark::Cross, "dirt never found"),
                (Mark::Dot(VIEWPOINT), "viewpoint"),
                (Mark::Solid(UNSEEN), "floor not seen"),
                (Mark::Swatch(Fill::Hatched(0)), "room unreachable"),
                (Mark::Swatch(Fill::Unfinished), "room not inspected"),
                (Mark::Solid(WALL), "wall, furniture"),
                (Mark::Solid(UNKNOWN), "unknown"),
            ],
        }
    }

    /// Side of a mark's square, pixels.
    fn icon(&self) -> usize {
        7 * self.scale
    }

    fn gap(&self) -> usize {
        4 * self.scale
    }

    fn entry_width(&self, text: &str) -> usize {
        self.icon() + self.scale * 2 + text_width(text, self.scale)
    }

    fn row_height(&self) -> usize {
        self.icon() + 2 * self.scale
    }

    /// Top-left corners of the entries (relative to the strip) for a strip `width` wide.
    fn layout(&self, width: usize) -> Vec<(usize, usize)> {
        let (mut x, mut y) = (self.gap(), self.gap());
        let mut at = Vec::new();
        for (_, text) in &self.entries {
            let ew = self.entry_width(text);
            if x > self.gap() && x + ew + self.gap() > width {
                x = self.gap();
                y += self.row_height();
            }
            at.push((x, y));
            x += ew + 2 * self.gap();
        }
        at
    }

    /// (least width, height) of the strip under a map `map_width` wide.
    fn size(&self, map_width: usize) -> (usize, usize) {
        let widest = self
            .entries
            .iter()
            .map(|(_, t)| self.entry_width(t))
            .max()
            .unwrap_or(0);
        let width = map_width.max(widest + 2 * self.gap());
        let rows_end = self
            .layout(width)
            .last()
            .map_or(0, |&(_, y)| y + self.row_height());
        (width, rows_end + self.gap())
    }

    /// Draws the strip from row `top` down, `width` wide; dirt dots of radius `dot_r`.
    fn draw(&self, img: &mut RgbImage, top: usize, width: usize, dot_r: f64) {
        fill_rect(img, 0, top as i64, width, self.scale.max(1) / 2 + 1, WALL);
        let icon = self.icon();
        for ((mark, text), (x, y)) in self.entries.iter().zip(self.layout(width)) {
            let (x, y) = (x, top + y);
            let centre = ((x + icon / 2) as f64, (y + icon / 2) as f64);
            match *mark {
                Mark::Path => {
                    for k in 0..2 {
                        let yy = centre.1 + k as f64;
                        line(img, (x as f64, yy), ((x + icon) as f64, yy), PATH);
                    }
                }
                Mark::Start => start_mark(img, centre, icon as f64 / 5.0),
                Mark::Dot(c) => disc(img, centre, dot_r.max(icon as f64 / 4.0), c),
                Mark::Cross => cross(img, centre, icon as f64 / 3.0, NOT_FOUND),
                Mark::RoomId => {
                    // A sample id in a framed box, at the legend's text scale.
                    let s = self.scale as i64;
                    fill_rect(img, x as i64, y as i64, icon, icon, [255, 255, 255]);
                    draw_text(img, x as i64 + 2 * s, y as i64 + s, "7", self.scale);
                    frame(img, x, y, icon, [0, 0, 0]);
                }
                Mark::Swatch(f) => {
                    for yy in y..y + icon {
                        for xx in x..x + icon {
                            put(img, xx as f64, yy as f64, Rgb(f.at(xx, yy)));
                        }
                    }
                    frame(img, x, y, icon, WALL);
                }
                Mark::Solid(c) => {
                    fill_rect(img, x as i64, y as i64, icon, icon, c);
                    frame(img, x, y, icon, WALL);
                }
            }
            let tx = x + icon + 2 * self.scale;
            let ty = y + (icon - text_height(self.scale)) / 2;
            draw_text(img, tx as i64, ty as i64, text, self.scale);
        }
    }
}

/// A one-pixel square outline.
fn frame(img: &mut RgbImage, x: usize, y: usize, side: usize, c: [u8; 3]) {
    let (x, y) = (x as i64, y as i64);
    fill_rect(img, x, y, side, 1, c);
    fill_rect(img, x, y + side as i64 - 1, side, 1, c);
    fill_rect(img, x, y, 1, side, c);
    fill_rect(img, x + side as i64 - 1, y, 1, side, c);
}

fn start_mark(img: &mut RgbImage, at: (f64, f64), r: f64) {
    disc(img, at, r * 2.5, Rgb([0, 0, 0]));
    disc(img, at, r * 1.2, Rgb([255, 255, 255]));
}

fn cross(img: &mut RgbImage, (cx, cy): (f64, f64), k: f64, c: Rgb<u8>) {
    for d in [0.0, 1.0] {
        line(img, (cx - k + d, cy - k), (cx + k + d, cy + k), c);
        line(img, (cx - k + d, cy + k), (cx + k + d, cy - k), c);
    }
}

fn put(img: &mut RgbImage, x: f64, y: f64, c: Rgb<u8>) {
    if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, c);
    }
}

pub(crate) fn line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), c: Rgb<u8>) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).clamp(1, 100_000);
    for i in 0..=steps {
        let f = i as f64 / steps as f64;
        put(img, a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f, c);
    }
}

pub(crate) fn disc(img: &mut RgbImage, (cx, cy): (f64, f64), r: f64, c: Rgb<u8>) {
    let ri = r.ceil() as i64;
    for dy in -ri..=ri {
        for dx in -ri..=ri {
            if ((dx * dx + dy * dy) as f64) <= r * r {
                put(img, cx + dx as f64, cy + dy as f64, c);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use roomtour_behaviors::mission::{BoxM, PlannedRoom, RoomCoverage, RoomLabels, RoomRecord};
    use roomtour_behaviors::states::keys::{DIRT, ROOM_PLAN, ROOMS};
    use roomtour_robot::Pose2D;

    const W: usize = 60;
    const H: usize = 40;

    /// A 3 m × 2 m box, walls around, room 1 on the left half and room 2 on the right.
    fn fixture(room2: RoomStatus) -> (OccupancyGrid, Userdata) {
        let cells: Vec<Cell> = (0..W * H)
            .map(|i| {
                let (c, r) = (i % W, i / W);
                if c == 0 || r == 0 || c == W - 1 || r == H - 1 {
                    Cell::Occupied
                } else {
                    Cell::Free
                }
            })
            .collect();
        let map = OccupancyGrid::from_cells(W, H, cells, 0.05, Pose2D::new(0.0, 0.0, 0.0)).unwrap();
        let labels: Vec<u32> = (0..W * H)
            .map(|i| if i % W < W / 2 { 1 } else { 2 })
            .collect();
        let room = |id: u32, x: f64| PlannedRoom {
            id,
            centre: (x, 1.0),
            area_m2: 3.0,
            bbox: BoxM {
                min_x: x - 0.7,
                min_y: 0.0,
                max_x: x + 0.7,
                max_y: 2.0,
            },
            neighbours: vec![3 - id],
        };
        let plan = RoomPlan {
            rooms: vec![room(1, 0.75), room(2, 2.25)],
            start: Pose2D::new(1.5, 1.0, 0.0),
            labels: RoomLabels::new(W, H, *map.transform(), labels).unwrap(),
            ..RoomPlan::default()
        };
        let mut ledger = RoomLedger::from_plan(&plan);
        ledger.rooms = vec![
            RoomRecord {
                status: RoomStatus::Inspected,
                coverage: Some(RoomCoverage {
                    seen: 10,
                    total: 12,
                    unseen: vec![[5, 5, 2]],
                }),
                ..RoomRecord::new(1)
            },
            RoomRecord {
                status: room2,
                ..RoomRecord::new(2)
            },
        ];
        let mut dirt = DirtLedger::default();
        dirt.observe(0.5, 0.5, Some(1), 0.3);
        dirt.spots[0].status = DirtStatus::Cleaned;
        let ud = Userdata::new()
            .with(&ROOM_PLAN, plan)
            .with(&ROOMS, ledger)
            .with(&DIRT, dirt);
        (map, ud)
    }

    fn count(
        img: &RgbImage,
        rows: std::ops::Range<u32>,
        cols: std::ops::Range<u32>,
        c: [u8; 3],
    ) -> usize {
        rows.flat_map(|r| cols.clone().map(move |col| (col, r)))
            .filter(|&(col, r)| img.get_pixel(col, r).0 == c)
            .count()
    }

    #[test]
    fn picture_has_ids_a_legend_and_hatched_unreachable_rooms() {
        let (map, ud) = fixture(RoomStatus::Unreachable);
        let img = render(&map, &ud, None).unwrap();
        // The legend strip lies below the map; the tiny map is widened to fit the legend.
        assert!(
            img.height() as usize > H + 20,
            "{}x{}",
            img.width(),
            img.height()
        );
        assert!(img.width() as usize > W);
        let (w, h) = (W as u32, H as u32);
        // Room 2 (right half) is hatched, room 1 is not.
        assert!(count(&img, 1..h - 1, w / 2..w - 1, HATCH) > 100);
        // Room 1's unseen floor (row 5, columns 5 and 6) is red, nothing else of the map is.
        assert_eq!(count(&img, 5..6, 5..7, UNSEEN), 2);
        assert_eq!(count(&img, 0..h, 0..w, UNSEEN), 2);
        assert_eq!(count(&img, 1..h - 1, 1..w / 2, HATCH), 0);
        // Room 1's id is written beside its centre (15, 20): black digit pixels on white.
        assert!(count(&img, 14..26, 16..w / 2, [0, 0, 0]) >= 5);
        // The cleaned spot is drawn on the map.
        assert!(count(&img, 0..h, 0..w, CLEANED.0) > 5);
        // The legend shows every mark and its words (black text).
        let strip = h..img.height();
        let all = 0..img.width();
        for c in [
            PATH.0,
            CLEANED.0,
            FAILED.0,
            NOT_CLEANED.0,
            NOT_FOUND.0,
            HATCH,
            UNFINISHED,
        ] {
            assert!(
                count(&img, strip.clone(), all.clone(), c) > 3,
                "{c:?} missing"
            );
        }
        assert!(count(&img, strip, all, [0, 0, 0]) > 500);
    }

    #[test]
    fn unfinished_rooms_are_grey_and_not_hatched() {
        let (map, ud) = fixture(RoomStatus::Pending);
        let img = render(&map, &ud, None).unwrap();
        let (w, h) = (W as u32, H as u32);
        assert_eq!(count(&img, 1..h - 1, 1..w - 1, HATCH), 0);
        assert!(count(&img, 1..h - 1, w / 2..w - 1, UNFINISHED) > 400);
    }

    #[test]
    fn a_huge_map_is_refused() {
        let map = OccupancyGrid::from_cells(
            MAX_CELLS / 1000 + 1,
            1000,
            vec![Cell::Unknown; (MAX_CELLS / 1000 + 1) * 1000],
            0.05,
            Pose2D::new(0.0, 0.0, 0.0),
        )
        .unwrap();
        assert!(matches!(
            render(&map, &Userdata::new(), None),
            Err(PictureError::TooLarge(..))
        ));
    }
}
