//! The mission picture (`--picture OUT.png`): the map with the rooms coloured, the robot's
//! path, the start (a black ring with a white centre), and the dirt spots (cleaned green,
//! failed red, found but not cleaned orange; true spots the robot never found as magenta
//! crosses).

use std::path::Path;

use image::{Rgb, RgbImage};
use roomtour_adapters::sim::Simulator;
use roomtour_behaviors::mission::{DirtLedger, DirtStatus, RoomPlan};
use roomtour_core::Userdata;
use roomtour_core::grid::{Cell, OccupancyGrid};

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

/// A pleasant colour for room `id` (golden-angle hues).
fn room_colour(id: u32) -> Rgb<u8> {
    let h = (f64::from(id) * 137.508) % 360.0;
    let (s, v) = (0.45, 0.95);
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let to = |f: f64| ((f + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    Rgb([to(r), to(g), to(b)])
}

/// Draws the picture of a finished mission to `path`.
pub fn draw(
    path: &Path,
    map: &OccupancyGrid,
    userdata: &Userdata,
    sim: Option<&Simulator>,
) -> Result<(), PictureError> {
    let (w, h) = (map.width(), map.height());
    if w.saturating_mul(h) > MAX_CELLS || w == 0 || h == 0 {
        return Err(PictureError::TooLarge(w, h));
    }
    let plan = userdata.get_ref::<RoomPlan>("room_plan").ok();
    let mut img = RgbImage::new(w as u32, h as u32);
    for row in 0..h {
        for col in 0..w {
            let c = match map.get(col, row) {
                Some(Cell::Free) => {
                    let id = plan.map_or(0, |p| p.labels.at_cell(col, row));
                    if id == 0 {
                        Rgb([250, 250, 250])
                    } else {
                        room_colour(id)
                    }
                }
                Some(Cell::Occupied) => Rgb([40, 40, 40]),
                _ => Rgb([170, 170, 170]),
            };
            img.put_pixel(col as u32, row as u32, c);
        }
    }
    let t = map.transform();
    let to_px = |x: f64, y: f64| {
        let (c, r) = t.world_to_image(x, y);
        (c, r)
    };
    if let Some(sim) = sim {
        let traj = sim.report().trajectory;
        for pair in traj.windows(2) {
            let a = to_px(pair[0].x, pair[0].y);
            let b = to_px(pair[1].x, pair[1].y);
            line(&mut img, a, b, Rgb([20, 60, 200]));
        }
    }
    let dot_r = (0.15 / map.resolution()).max(2.0);
    if let Some(p) = plan {
        let at = to_px(p.start.x, p.start.y);
        disc(&mut img, at, dot_r * 2.5, Rgb([0, 0, 0]));
        disc(&mut img, at, dot_r * 1.2, Rgb([255, 255, 255]));
    }
    if let Ok(dirt) = userdata.get_ref::<DirtLedger>("dirt") {
        for s in &dirt.spots {
            let colour = match s.status {
                DirtStatus::Cleaned => Rgb([0, 170, 0]),
                DirtStatus::Failed => Rgb([220, 0, 0]),
                _ => Rgb([255, 140, 0]),
            };
            disc(&mut img, to_px(s.x, s.y), dot_r, colour);
        }
        if let Some(sim) = sim {
            for d in sim.ground_truth().dirt {
                let found = dirt
                    .spots
                    .iter()
                    .any(|s| (s.x - d.x).hypot(s.y - d.y) <= crate::report::FOUND_RADIUS_M);
                if !found {
                    let (cx, cy) = to_px(d.x, d.y);
                    let k = dot_r * 1.5;
                    line(
                        &mut img,
                        (cx - k, cy - k),
                        (cx + k, cy + k),
                        Rgb([220, 0, 220]),
                    );
                    line(
                        &mut img,
                        (cx - k, cy + k),
                        (cx + k, cy - k),
                        Rgb([220, 0, 220]),
                    );
                }
            }
        }
    }
    img.save(path)?;
    Ok(())
}

fn put(img: &mut RgbImage, x: f64, y: f64, c: Rgb<u8>) {
    if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, c);
    }
}

fn line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), c: Rgb<u8>) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).clamp(1, 100_000);
    for i in 0..=steps {
        let f = i as f64 / steps as f64;
        put(img, a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f, c);
    }
}

fn disc(img: &mut RgbImage, (cx, cy): (f64, f64), r: f64, c: Rgb<u8>) {
    let ri = r.ceil() as i64;
    for dy in -ri..=ri {
        for dx in -ri..=ri {
            if ((dx * dx + dy * dy) as f64) <= r * r {
                put(img, cx + dx as f64, cy + dy as f64, c);
            }
        }
    }
}
