//! `roomtour plan MAP`: segment a map into rooms and plan the closed tour through them, or
//! with `--robots N` split the rooms among N robots (one closed tour each, least makespan).

use std::path::{Path, PathBuf};
use std::time::Instant;

use image::{Rgb, RgbImage};
use roomtour_behaviors::fleet::{self, Allocation, FleetProblem};
use roomtour_behaviors::inflation::{InflatedMap, InflationOptions};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::segmentation::{self, Method, Room};
use roomtour_behaviors::tour::matrix::path_matrix;
use roomtour_behaviors::tour::{Solver, TourOptions, TourPlan, plan_rooms};
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::grid::path::SearchGrid;
use serde::Serialize;

use super::CliError;

/// Options of `roomtour plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The map: a ROS map_server YAML (with its PGM/PNG image) or a bare PNG/PGM image.
    pub map: PathBuf,
    /// Where the tour starts and ends, `X,Y` in metres (map frame). Default: the map frame's
    /// origin if the robot fits there, else the centre of room 1. With `--robots`, give it once
    /// per robot; robots without their own start share the first.
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub start: Vec<[f64; 2]>,
    /// Split the rooms among this many robots: one closed tour each from its start, with the
    /// least makespan (the time the last robot is back).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub robots: u16,
    /// With `--robots`: each room's work time, in seconds per m² of its floor (inspection
    /// path and time at viewpoints), added to the driving time.
    #[arg(long, default_value_t = fleet::DEFAULT_WORK_S_PER_M2)]
    pub work_s_per_m2: f64,
    /// With `--robots`: driving speed (m/s) that turns path lengths into time.
    #[arg(long, default_value_t = roomtour_adapters::sim::RobotConfig::default().max_linear_m_s)]
    pub speed: f64,
    /// Segmentation method: voronoi (default), distance-tree, distance or morphological.
    #[arg(long, default_value_t = Method::default(), value_parser = parse_method)]
    pub method: Method,
    /// Metres per pixel of a bare image (a map YAML brings its own).
    #[arg(long, default_value_t = 0.05)]
    pub resolution: f64,
    /// Largest map accepted, in cells.
    #[arg(long, default_value_t = roomtour_behaviors::map::DEFAULT_MAX_CELLS)]
    pub max_cells: u64,
    /// Robot radius (m): the map is inflated by it before paths are searched.
    #[arg(long, default_value_t = roomtour_robot::DEFAULT_ROBOT_RADIUS_M)]
    pub robot_radius: f64,
    /// Up to this many reachable rooms the tour is exact (Held-Karp, at most 16); above, it is
    /// nearest neighbour + 2-opt + Or-opt.
    #[arg(long, default_value_t = 13, value_parser = clap::value_parser!(u8).range(0..=16))]
    pub exact_limit: u8,
    /// Write the plan as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Write a picture here: rooms in colours, the tour along its grid paths, the start.
    #[arg(long, value_name = "OUT.png")]
    pub picture: Option<PathBuf>,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

/// `X,Y` → `[X, Y]`, both finite.
fn parse_point(s: &str) -> Result<[f64; 2], String> {
    let bad = || format!("expected X,Y in metres (e.g. 1.5,-2), got {s:?}");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    let x: f64 = x.trim().parse().map_err(|_| bad())?;
    let y: f64 = y.trim().parse().map_err(|_| bad())?;
    if !(x.is_finite() && y.is_finite()) {
        return Err(bad());
    }
    Ok([x, y])
}

#[derive(Serialize)]
struct Report<'a> {
    map: String,
    method: &'static str,
    resolution: f64,
    robot_radius_m: f64,
    start: [f64; 2],
    /// Room ids in visiting order (reachable rooms only).
    order: Vec<u32>,
    tour_length_m: f64,
    /// Ids of the rooms no path reaches from the start.
    unreachable: Vec<u32>,
    solver: Solver,
    /// Index 0 the start, index i the i-th room of `rooms`; `null` = no path.
    distance_matrix_m: Vec<Vec<Option<f64>>>,
    rooms: &'a [Room],
    /// With `--robots`: the split among the robots.
    #[serde(skip_serializing_if = "Option::is_none")]
    fleet: Option<FleetReport>,
    timing_ms: Timing,
}

/// The `fleet` part of the plan JSON.
#[derive(Serialize)]
struct FleetReport {
    speed_m_s: f64,
    work_s_per_m2: f64,
    robots: Vec<RobotReport>,
    makespan_s: f64,
    /// One robot (from the first start) doing every room: its finish time.
    one_robot_s: f64,
    /// `makespan_s / one_robot_s`.
    ratio_to_one_robot: f64,
    /// Ids of rooms no robot reaches.
    unreachable: Vec<u32>,
    solver: fleet::FleetSolver,
}

/// One robot in [`FleetReport`].
#[derive(Serialize)]
struct RobotReport {
    start: [f64; 2],
    /// Room ids in visiting order.
    order: Vec<u32>,
    travel_m: f64,
    finish_s: f64,
}

/// A fleet split with what drawing it needs.
struct FleetPlan {
    starts: Vec<[f64; 2]>,
    allocation: Allocation,
    one_robot_s: f64,
    speed: f64,
    work_s_per_m2: f64,
    /// Free cell of every node: robot starts, then rooms.
    cells: Vec<Option<(usize, usize)>>,
}

impl FleetPlan {
    /// Prints each robot's rooms and the makespan against one robot's.
    fn print(&self, rooms: &[Room]) {
        for (r, t) in self.allocation.tours.iter().enumerate() {
            let ids: Vec<u32> = t.rooms.iter().map(|&i| rooms[i].id).collect();
            println!(
                "robot {}: {} rooms, {} ({:.1} m, back after {:.0} s)",
                r + 1,
                ids.len(),
                join(&ids),
                t.travel_m,
                t.finish_s
            );
        }
        println!(
            "makespan {:.0} s with {} robots; one robot {:.0} s (ratio {:.2})",
            self.allocation.makespan_s,
            self.starts.len(),
            self.one_robot_s,
            self.allocation.makespan_s / self.one_robot_s
        );
    }

    fn report(&self, rooms: &[Room]) -> FleetReport {
        let a = &self.allocation;
        FleetReport {
            speed_m_s: self.speed,
            work_s_per_m2: self.work_s_per_m2,
            robots: a
                .tours
                .iter()
                .zip(&self.starts)
                .map(|(t, &start)| RobotReport {
                    start,
                    order: t.rooms.iter().map(|&i| rooms[i].id).collect(),
                    travel_m: t.travel_m,
                    finish_s: t.finish_s,
                })
                .collect(),
            makespan_s: a.makespan_s,
            one_robot_s: self.one_robot_s,
            ratio_to_one_robot: a.makespan_s / self.one_robot_s,
            unreachable: a.unreachable.iter().map(|&i| rooms[i].id).collect(),
            solver: a.solver,
        }
    }
}

/// Splits `rooms` among robots at `starts` (`--robots`), and prints the split.
fn plan_fleet(
    args: &Args,
    map: &InflatedMap,
    rooms: &[Room],
    starts: &[[f64; 2]],
    single: &TourPlan,
    opts: TourOptions,
) -> Result<FleetPlan, CliError> {
    let input = |e: String| {
        CliError::Input(format!(
            "{}: cannot split the rooms: {e}",
            args.map.display()
        ))
    };
    if !(args.work_s_per_m2.is_finite() && args.work_s_per_m2 >= 0.0) {
        return Err(CliError::Input(format!(
            "--work-s-per-m2 must be a number of seconds >= 0, got {}",
            args.work_s_per_m2
        )));
    }
    if !(args.speed.is_finite() && args.speed > 0.0) {
        return Err(CliError::Input(format!(
            "--speed must be a number of m/s > 0, got {}",
            args.speed
        )));
    }
    let mut points: Vec<(f64, f64)> = starts.iter().map(|s| (s[0], s[1])).collect();
    points.extend(rooms.iter().map(|r| (r.centre[0], r.centre[1])));
    let pm = path_matrix(map, &points, opts.matrix).map_err(|e| input(e.to_string()))?;
    if let Some(r) = (0..starts.len()).find(|&r| pm.cells[r].is_none()) {
        return Err(input(format!(
            "robot {} start ({}, {}) has no free cell of the inflated map near it",
            r + 1,
            starts[r][0],
            starts[r][1]
        )));
    }
    let work: Vec<f64> = rooms
        .iter()
        .map(|r| r.area_m2 * args.work_s_per_m2)
        .collect();
    let one_robot_s =
        single.length_m / args.speed + single.order.iter().map(|&i| work[i]).sum::<f64>();
    let problem = FleetProblem::new(pm.matrix, starts.len(), work, args.speed)
        .map_err(|e| input(e.to_string()))?;
    let allocation = fleet::allocate(&problem, fleet::exact::MAX_ROOMS);
    Ok(FleetPlan {
        starts: starts.to_vec(),
        allocation,
        one_robot_s,
        speed: args.speed,
        work_s_per_m2: args.work_s_per_m2,
        cells: pm.cells,
    })
}

#[derive(Serialize)]
struct Timing {
    segment: f64,
    inflate: f64,
    plan: f64,
}

/// Runs `roomtour plan`.
pub fn run(args: &Args) -> Result<(), CliError> {
    if !(args.robot_radius.is_finite() && args.robot_radius >= 0.0) {
        return Err(CliError::Input(format!(
            "--robot-radius must be a number of metres >= 0, got {}",
            args.robot_radius
        )));
    }
    let options = LoadOptions {
        resolution: args.resolution,
        max_cells: args.max_cells,
    };
    let grid = load_map(&args.map, &options).map_err(|e| CliError::Input(e.to_string()))?;

    let t = Instant::now();
    let seg = segmentation::segment(&grid, args.method);
    let segment_ms = ms(t);
    if seg.rooms.is_empty() {
        return Err(CliError::Input(format!(
            "{}: no rooms found in the map (no free space?)",
            args.map.display()
        )));
    }

    let t = Instant::now();
    let inflation = InflationOptions {
        robot_radius: args.robot_radius,
        unknown_is_obstacle: true,
    };
    let map = InflatedMap::new(&grid, inflation).map_err(|e| CliError::Input(e.to_string()))?;
    let inflate_ms = ms(t);

    let robots = usize::from(args.robots);
    if args.start.len() > robots {
        return Err(CliError::Input(format!(
            "{} --start points given for {robots} robot(s); expected at most one per robot",
            args.start.len()
        )));
    }
    let start = match args.start.first() {
        Some(&s) => s,
        None if map.is_free(0.0, 0.0) => [0.0, 0.0],
        None => seg.rooms[0].centre,
    };
    let t = Instant::now();
    let mut opts = TourOptions::for_resolution(grid.resolution());
    opts.exact_limit = usize::from(args.exact_limit);
    let plan = plan_rooms(&map, (start[0], start[1]), &seg, opts).map_err(|e| {
        CliError::Input(format!("{}: cannot plan the tour: {e}", args.map.display()))
    })?;
    let plan_ms = ms(t);

    let id = |i: usize| seg.rooms[i].id;
    let order: Vec<u32> = plan.order.iter().map(|&i| id(i)).collect();
    let unreachable: Vec<u32> = plan.unreachable.iter().map(|&i| id(i)).collect();
    let fleet = if robots > 1 {
        let starts: Vec<[f64; 2]> = (0..robots)
            .map(|r| args.start.get(r).copied().unwrap_or(start))
            .collect();
        Some(plan_fleet(args, &map, &seg.rooms, &starts, &plan, opts)?)
    } else {
        None
    };
    if let Some(path) = &args.picture {
        let img = match &fleet {
            Some(f) => fleet_picture(&grid, &seg, &map, f)?,
            None => picture(&grid, &seg, &map, &plan)?,
        };
        img.save(path)
            .map_err(|e| CliError::Failed(format!("{}: cannot write: {e}", path.display())))?;
    }
    let report = Report {
        map: args.map.display().to_string(),
        method: args.method.name(),
        resolution: grid.resolution(),
        robot_radius_m: args.robot_radius,
        start,
        order: order.clone(),
        tour_length_m: plan.length_m,
        unreachable: unreachable.clone(),
        solver: plan.solver,
        distance_matrix_m: plan
            .matrix
            .rows()
            .into_iter()
            .map(|r| r.into_iter().map(|d| d.is_finite().then_some(d)).collect())
            .collect(),
        rooms: &seg.rooms,
        fleet: fleet.as_ref().map(|f| f.report(&seg.rooms)),
        timing_ms: Timing {
            segment: segment_ms,
            inflate: inflate_ms,
            plan: plan_ms,
        },
    };
    if let Some(path) = &args.json {
        write_json(path, &report)?;
    }
    println!(
        "{}: {} rooms, tour {} ({:.1} m, {}){}",
        args.map.display(),
        seg.rooms.len(),
        join(&order),
        plan.length_m,
        match plan.solver {
            Solver::Exact => "exact",
            Solver::Heuristic => "heuristic",
        },
        if unreachable.is_empty() {
            String::new()
        } else {
            format!("; unreachable: {}", join(&unreachable))
        }
    );
    if let Some(f) = &fleet {
        f.print(&seg.rooms);
    }
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1000.0
}

fn join(ids: &[u32]) -> String {
    if ids.is_empty() {
        return "(none)".into();
    }
    ids.iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(" → ")
}

fn write_json(path: &Path, report: &Report<'_>) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(report)
        .map_err(|e| CliError::Failed(format!("cannot encode the plan: {e}")))?;
    std::fs::write(path, text + "\n")
        .map_err(|e| CliError::Failed(format!("{}: cannot write: {e}", path.display())))
}

/// The segmentation picture with the tour drawn along its grid paths, the start as a ring and
/// unreachable room centres crossed out.
fn picture(
    grid: &OccupancyGrid,
    seg: &segmentation::Segmentation,
    map: &InflatedMap,
    plan: &TourPlan,
) -> Result<RgbImage, CliError> {
    let mut img = segmentation::picture_png(grid, seg);
    // Lines about 0.15 m (3 px at 0.05 m/px) wide, at least one pixel.
    let thick = ((0.1 / grid.resolution()).round() as i64).max(1);
    let legs = plan
        .paths(map)
        .map_err(|e| CliError::Failed(format!("cannot trace the tour: {e}")))?;
    let ink = Rgb([20, 20, 20]);
    for leg in &legs {
        for &(c, r) in &leg.cells {
            dot(&mut img, c as i64, r as i64, thick, ink);
        }
    }
    let red = Rgb([220, 30, 30]);
    if let Some((c, r)) = plan.cells[0] {
        let radius = ((0.35 / grid.resolution()).round() as i64).max(3);
        ring(&mut img, c as i64, r as i64, radius, thick + 1, red);
    }
    for &i in &plan.unreachable {
        let [x, y] = seg.rooms[i].centre;
        if let Some((c, r)) = grid.cell_at(x, y) {
            let arm = ((0.3 / grid.resolution()).round() as i64).max(3);
            for k in -arm..=arm {
                dot(&mut img, c as i64 + k, r as i64 + k, thick, red);
                dot(&mut img, c as i64 + k, r as i64 - k, thick, red);
            }
        }
    }
    Ok(img)
}

/// Each robot's colour in fleet pictures (plan and run), by robot index.
pub(crate) const ROBOT_COLOURS: [Rgb<u8>; 8] = [
    Rgb([20, 20, 20]),
    Rgb([200, 30, 30]),
    Rgb([20, 80, 220]),
    Rgb([0, 140, 60]),
    Rgb([230, 120, 0]),
    Rgb([140, 40, 170]),
    Rgb([0, 150, 160]),
    Rgb([150, 100, 40]),
];

/// The segmentation picture with each robot's tour in its colour along its grid paths, the
/// robots' starts as rings and each room's centre as a dot of its robot's colour.
fn fleet_picture(
    grid: &OccupancyGrid,
    seg: &segmentation::Segmentation,
    map: &InflatedMap,
    fleet: &FleetPlan,
) -> Result<RgbImage, CliError> {
    let mut img = segmentation::picture_png(grid, seg);
    let thick = ((0.1 / grid.resolution()).round() as i64).max(1);
    let search = SearchGrid::new(map);
    let robots = fleet.starts.len();
    for (r, t) in fleet.allocation.tours.iter().enumerate() {
        let colour = ROBOT_COLOURS[r % ROBOT_COLOURS.len()];
        let mut nodes = vec![r];
        nodes.extend(t.rooms.iter().map(|&i| robots + i));
        nodes.push(r);
        for leg in nodes.windows(2) {
            let (Some(a), Some(b)) = (fleet.cells[leg[0]], fleet.cells[leg[1]]) else {
                continue;
            };
            let path = search.astar(a, b).map_err(|e| {
                CliError::Failed(format!("cannot trace robot {}'s tour: {e}", r + 1))
            })?;
            // A white edge keeps the line apart from room colours close to the robot's.
            for &(c, row) in &path.cells {
                dot(
                    &mut img,
                    c as i64,
                    row as i64,
                    thick + 1,
                    Rgb([255, 255, 255]),
                );
            }
            for &(c, row) in &path.cells {
                dot(&mut img, c as i64, row as i64, thick, colour);
            }
        }
        for &i in &t.rooms {
            if let Some((c, row)) = fleet.cells[robots + i] {
                dot(&mut img, c as i64, row as i64, 3 * thick, colour);
            }
        }
    }
    let radius = ((0.35 / grid.resolution()).round() as i64).max(3);
    for r in 0..robots {
        if let Some((c, row)) = fleet.cells[r] {
            // Robots sharing a start get nested rings.
            let shared = (0..r).filter(|&q| fleet.cells[q] == fleet.cells[r]).count() as i64;
            let colour = ROBOT_COLOURS[r % ROBOT_COLOURS.len()];
            ring(
                &mut img,
                c as i64,
                row as i64,
                radius + shared * (thick + 2),
                thick + 1,
                colour,
            );
        }
    }
    Ok(img)
}

/// A filled square of half-width `half` (pixels) centred on (`c`, `r`), clipped to the image.
fn dot(img: &mut RgbImage, c: i64, r: i64, half: i64, colour: Rgb<u8>) {
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    for y in (r - half + 1).max(0)..(r + half).min(h) {
        for x in (c - half + 1).max(0)..(c + half).min(w) {
            img.put_pixel(x as u32, y as u32, colour);
        }
    }
}

/// A ring of outer radius `radius` and width `width` centred on (`c`, `r`).
fn ring(img: &mut RgbImage, c: i64, r: i64, radius: i64, width: i64, colour: Rgb<u8>) {
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let inner = (radius - width).max(0);
    for y in (r - radius).max(0)..(r + radius + 1).min(h) {
        for x in (c - radius).max(0)..(c + radius + 1).min(w) {
            let d2 = (x - c).pow(2) + (y - r).pow(2);
            if d2 <= radius * radius && d2 >= inner * inner {
                img.put_pixel(x as u32, y as u32, colour);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;

    #[test]
    fn points_parse() {
        assert_eq!(parse_point("1.5,-2"), Ok([1.5, -2.0]));
        assert_eq!(parse_point(" 3 , 4 "), Ok([3.0, 4.0]));
        for bad in ["1", "a,b", "1,inf", "1;2", ""] {
            assert!(parse_point(bad).is_err(), "{bad}");
        }
    }
}
