//! Writes a synthetic office building of any size for roomtour's mission benchmark: a ROS
//! map_server map (`NAME.yaml` + `NAME.png`) and a simulator world (`NAME-world.yaml`: one dirt
//! spot in every office and some in the corridors, the tool wagon with its marker, the start).
//!
//! ```sh
//! cargo run --release -p roomtour-behaviors --example make_office_building -- /tmp/bench
//! cargo run --release -- run missions/clean-building.yaml \
//!     --map /tmp/bench/office-building.yaml --world /tmp/bench/office-building-world.yaml
//! ```
//!
//! Options: `--corridors N` (3), `--offices-per-side N` (5): 2 × N × M offices (30 by default)
//! plus the corridor system; or `--area M2`: the roughly square layout whose floor area is at
//! least M2 square metres, or `--area-of MAP [--times K]`: K (1) times the free floor area of
//! the map MAP (the scale benchmark `scripts/bench-scale.sh` builds 1×, 3× and 10× office_g);
//! `--seed N` (1) for the layout and the dirt.

use std::error::Error;
use std::fs;
use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use roomtour_behaviors::map::synthetic::{BuildingSpec, RoomKind, building, save_grid_png};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::grid::distance::distance_to_obstacles;

/// Free space around a dirt spot, metres (so a perimeter pose can face it).
const DIRT_CLEARANCE_M: f64 = 0.45;
/// Dirt spots in the corridor system.
const CORRIDOR_DIRT: usize = 3;

struct Options {
    out: PathBuf,
    corridors: usize,
    offices_per_side: usize,
    seed: u64,
}

/// Most corridors and offices per side (a 100 × 200 layout is about 4 km² of floor, far more
/// than the simulator's cell limit).
const MAX_CORRIDORS: usize = 100;
const MAX_OFFICES_PER_SIDE: usize = 200;

/// The roughly square layout (corridors, offices per side) with at least `area_m2` of floor,
/// estimated from the spec's dimensions (offices, corridors and the hall).
fn layout_for_area(spec: &BuildingSpec, area_m2: f64) -> Option<(usize, usize)> {
    let office_w = spec.office_width_m + spec.wall_m;
    let band_h = 2.0 * (spec.office_depth_m + spec.wall_m) + spec.corridor_width_m + spec.wall_m;
    let floor = |c: usize, n: usize| {
        let (c, n) = (c as f64, n as f64);
        c * n * (2.0 * spec.office_width_m * spec.office_depth_m + office_w * spec.corridor_width_m)
            + c * band_h * spec.corridor_width_m
    };
    (1..=MAX_CORRIDORS)
        .filter_map(|c| {
            let n = (1..=MAX_OFFICES_PER_SIDE).find(|&n| floor(c, n) >= area_m2)?;
            let aspect = (n as f64 * office_w) / (c as f64 * band_h);
            Some(((c, n), (aspect.ln().abs() * 1000.0) as u64))
        })
        .min_by_key(|&(_, badness)| badness)
        .map(|(layout, _)| layout)
}

fn parse() -> Result<Options, String> {
    let mut args = std::env::args().skip(1);
    let mut o = Options {
        out: PathBuf::new(),
        corridors: 3,
        offices_per_side: 5,
        seed: 1,
    };
    let mut out = None;
    let mut area = None;
    let mut area_of = None;
    let mut times = 1.0;
    while let Some(a) = args.next() {
        let mut number = |name: &str| -> Result<u64, String> {
            args.next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("{name}: expected a number"))
        };
        match a.as_str() {
            "--corridors" => o.corridors = number("--corridors")? as usize,
            "--offices-per-side" => o.offices_per_side = number("--offices-per-side")? as usize,
            "--seed" => o.seed = number("--seed")?,
            "--area" => area = Some(number("--area")? as f64),
            "--area-of" => area_of = Some(args.next().ok_or("--area-of: expected a map")?),
            "--times" => {
                times = args
                    .next()
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|t| t.is_finite() && *t > 0.0)
                    .ok_or("--times: expected a positive number")?;
            }
            _ if a.starts_with("--") => return Err(format!("unknown option {a}")),
            _ => out = Some(PathBuf::from(a)),
        }
    }
    o.out = out.ok_or(
        "usage: make_office_building OUT_DIR [--corridors N] [--offices-per-side N] [--area M2 | --area-of MAP [--times K]] [--seed N]",
    )?;
    if let Some(map) = area_of {
        let grid = load_map(std::path::Path::new(&map), &LoadOptions::default())
            .map_err(|e| e.to_string())?;
        let res = grid.resolution();
        area = Some(times * grid.free_count() as f64 * res * res);
    }
    if let Some(a) = area {
        (o.corridors, o.offices_per_side) = layout_for_area(&spec(&o), a).ok_or(format!(
            "--area {a}: more floor than {MAX_CORRIDORS} corridors of {MAX_OFFICES_PER_SIDE} offices"
        ))?;
    }
    if !(1..=MAX_CORRIDORS).contains(&o.corridors)
        || !(1..=MAX_OFFICES_PER_SIDE).contains(&o.offices_per_side)
    {
        return Err(format!(
            "expected 1..={MAX_CORRIDORS} corridors and 1..={MAX_OFFICES_PER_SIDE} offices per side"
        ));
    }
    Ok(o)
}

/// The building the options describe.
fn spec(o: &Options) -> BuildingSpec {
    BuildingSpec {
        corridors: o.corridors,
        offices_per_side: o.offices_per_side,
        furniture: true,
        seed: o.seed,
        ..BuildingSpec::default()
    }
}

/// The map_server YAML of an image written next to it.
fn map_yaml(image: &str, grid: &OccupancyGrid) -> String {
    let o = grid.origin();
    format!(
        "image: {image}\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        grid.resolution(),
        o.x,
        o.y
    )
}

fn main() -> Result<(), Box<dyn Error>> {
    let o = parse()?;
    let b = building(&spec(&o))?;
    let grid = &b.grid;
    let clearance = distance_to_obstacles(grid);
    let res = grid.resolution();
    let clear = |c: (usize, usize)| clearance.get_m(c.0, c.1, res).unwrap_or(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let mut pick = |cells: &[(usize, usize)], need: f64| -> Option<(f64, f64)> {
        let ok: Vec<(usize, usize)> = cells
            .iter()
            .copied()
            .filter(|&c| grid.is_free(c.0, c.1) && clear(c) >= need)
            .collect();
        (!ok.is_empty()).then(|| {
            let c = ok[rng.gen_range(0..ok.len())];
            grid.cell_center(c.0, c.1)
        })
    };
    let corridor = b
        .rooms
        .iter()
        .find(|r| r.kind == RoomKind::Corridors)
        .ok_or("the building has no corridor system")?;
    // Start and wagon: the corridor cells with the most room, far apart.
    let mut open: Vec<(usize, usize)> = corridor
        .cells
        .iter()
        .copied()
        .filter(|&c| grid.is_free(c.0, c.1))
        .collect();
    open.sort_by(|a, b| clear(*b).total_cmp(&clear(*a)).then(a.cmp(b)));
    let start = *open.first().ok_or("the corridors have no free cell")?;
    let start = grid.cell_center(start.0, start.1);
    let wagon = open
        .iter()
        .map(|c| grid.cell_center(c.0, c.1))
        .find(|w| (w.0 - start.0).hypot(w.1 - start.1) >= 5.0)
        .ok_or("no place for the wagon 5 m from the start")?;
    let mut dirt = Vec::new();
    for room in b.rooms.iter().filter(|r| r.kind == RoomKind::Office) {
        dirt.extend(pick(&room.cells, DIRT_CLEARANCE_M));
    }
    for _ in 0..CORRIDOR_DIRT {
        dirt.extend(pick(&corridor.cells, DIRT_CLEARANCE_M));
    }
    dirt.retain(|d| (d.0 - wagon.0).hypot(d.1 - wagon.1) > 1.5);

    fs::create_dir_all(&o.out)?;
    let image = o.out.join("office-building.png");
    save_grid_png(grid, &image)?;
    let map = o.out.join("office-building.yaml");
    fs::write(&map, map_yaml("office-building.png", grid))?;
    let mut w = format!(
        "# A synthetic office building's world (make_office_building, seed {}).\nseed: {}\n",
        o.seed, o.seed
    );
    w += &format!("start: {{x: {:.2}, y: {:.2}, yaw: 0}}\n", start.0, start.1);
    w += &format!(
        "wagon: {{x: {:.2}, y: {:.2}, yaw: 0, tools: [vacuum, mop]}}\n",
        wagon.0, wagon.1
    );
    w += "robot:\n  initial_tool: mop\n  cleaning_tool: vacuum\ndirt:\n";
    for (x, y) in &dirt {
        w += &format!("  - {{x: {x:.2}, y: {y:.2}}}\n");
    }
    w += &format!(
        "markers:\n  - {{label: marker/wagon, x: {:.2}, y: {:.2}, yaw: 0}}\n",
        wagon.0, wagon.1
    );
    let world = o.out.join("office-building-world.yaml");
    fs::write(&world, w)?;
    let offices = b.rooms.len() - 1;
    println!(
        "{offices} offices + corridors ({} × {}), {:.2} m × {:.2} m, {:.0} m² free, {} dirt spots: {} {} {}",
        o.corridors,
        o.offices_per_side,
        grid.width() as f64 * res,
        grid.height() as f64 * res,
        grid.free_count() as f64 * res * res,
        dirt.len(),
        map.display(),
        image.display(),
        world.display()
    );
    Ok(())
}
