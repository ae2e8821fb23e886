//! The picture of a fleet run (`roomtour run --robots N --picture OUT.png`): the mission
//! picture of the merged rooms and dirt ([`super::picture::render`]), with each robot's path in
//! its own colour (the palette of `roomtour plan --robots`), a square of that colour beside the
//! label of every room it inspected (square, so it does not read as a dirt dot), a ring at its start, a cross where a lost robot dropped out, and
//! the robots' names in their colours in the top-left corner.

use std::path::Path;

use image::{Rgb, RgbImage};
use roomtour_adapters::sim::Fleet;
use roomtour_behaviors::drawing::font::{draw_text, fill_rect, text_height, text_width};
use roomtour_behaviors::drawing::label_scale;
use roomtour_behaviors::mission::RoomPlan;
use roomtour_core::Userdata;
use roomtour_robot::grid::OccupancyGrid;

use super::picture::{PictureError, disc, line, render};
use super::report::Report;
use crate::cli::plan::ROBOT_COLOURS;

const WHITE: Rgb<u8> = Rgb([255, 255, 255]);

/// Draws the fleet picture to `path`.
pub fn draw(
    path: &Path,
    map: &OccupancyGrid,
    userdata: &Userdata,
    fleet: &Fleet,
    report: &Report,
) -> Result<(), PictureError> {
    let mut img = render(map, userdata, None)?;
    overlay(&mut img, map, userdata, fleet, report);
    img.save(path)?;
    Ok(())
}

fn overlay(
    img: &mut RgbImage,
    map: &OccupancyGrid,
    userdata: &Userdata,
    fleet: &Fleet,
    report: &Report,
) {
    let t = map.transform();
    let to_px = |x: f64, y: f64| t.world_to_image(x, y);
    let plan = userdata.get_ref::<RoomPlan>("room_plan").ok();
    let dot_r = (0.2 / map.resolution()).max(2.0);
    let label = label_scale(map.width(), map.height());
    for (i, sim) in fleet.robots().iter().enumerate() {
        let colour = ROBOT_COLOURS[i % ROBOT_COLOURS.len()];
        let traj = sim.report().trajectory;
        for pair in traj.windows(2) {
            line(
                img,
                to_px(pair[0].x, pair[0].y),
                to_px(pair[1].x, pair[1].y),
                colour,
            );
        }
        if let Some(first) = traj.first() {
            let c = to_px(first.x, first.y);
            disc(img, c, dot_r * 1.6, colour);
            disc(img, c, dot_r * 0.8, WHITE);
        }
        let Some(robot) = report.fleet.as_ref().and_then(|f| f.robots.get(i)) else {
            continue;
        };
        for id in &robot.rooms {
            if let Some(room) = plan.and_then(|p| p.room(*id)) {
                // Right of the room's label (on the centre), clear of it.
                let (x, y) = to_px(room.centre.0, room.centre.1);
                // The label: a marker of `label + 1` px half-width, a gap, then the id.
                let label_px = (3 * label + 1 + text_width(&id.to_string(), label)) as f64;
                let half = (1.2 * dot_r).round() as i64;
                let (sx, sy) = ((x + label_px + 3.0) as i64, y as i64 - half);
                let side = (2 * half) as usize;
                fill_rect(img, sx, sy, side, side, [255, 255, 255]);
                fill_rect(img, sx + 1, sy + 1, side - 2, side - 2, colour.0);
            }
        }
        if robot.lost_at_s.is_some()
            && let Some(last) = traj.last()
        {
            let (x, y) = to_px(last.x, last.y);
            let k = dot_r * 2.0;
            line(img, (x - k, y - k), (x + k, y + k), colour);
            line(img, (x - k, y + k), (x + k, y - k), colour);
        }
    }
    // The key: each robot's name on its colour.
    let scale = 1 + map.width().max(map.height()) / 1500;
    let (mut x, y) = (4i64, 4i64);
    for (i, name) in fleet.link().names().iter().enumerate() {
        let Rgb(c) = ROBOT_COLOURS[i % ROBOT_COLOURS.len()];
        let wd = text_width(name, scale) + 8;
        let ht = text_height(scale) + 6;
        fill_rect(img, x, y, wd, ht, c);
        fill_rect(img, x + 2, y + 2, wd - 4, ht - 4, [255, 255, 255]);
        draw_text(img, x + 4, y + 3, name, scale);
        fill_rect(img, x, y + ht as i64, wd, 3 * scale, c);
        x += wd as i64 + 6;
    }
}
