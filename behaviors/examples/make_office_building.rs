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
//! plus the corridor system; `--seed N` (1) for the layout and the dirt.

use std::error::Error;
use std::fs;
use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use roomtour_behaviors::map::synthetic::{BuildingSpec, RoomKind, building, save_grid_png};
use roomtour_core::grid::OccupancyGrid;
use roomtour_core::grid::distance::distance_to_obstacles;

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

fn parse() -> Result<Options, String> {
    let mut args = std::env::args().skip(1);
    let mut o = Options {
        out: PathBuf::new(),
        corridors: 3,
        offices_per_side: 5,
        seed: 1,
    };
    let mut out = None;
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
            _ if a.starts_with("--") => return Err(format!("unknown option {a}")),
            _ => out = Some(PathBuf::from(a)),
        }
    }
    o.out = out.ok_or(
        "usage: make_office_building OUT_DIR [--corridors N] [--offices-per-side N] [--seed N]",
    )?;
    if !(1..=10).contains(&o.corridors) || !(1..=20).contains(&o.offices_per_side) {
        return Err("expected 1..=10 corridors and 1..=20 offices per side".into());
    }
    Ok(o)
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
    let spec = BuildingSpec {
        corridors: o.corridors,
        offices_per_side: o.offices_per_side,
        furniture: true,
        seed: o.seed,
        ..BuildingSpec::default()
    };
    let b = building(&spec)?;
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
        "{offices} offices + corridors, {} m × {} m, {} dirt spots: {} {} {}",
        grid.width() as f64 * res,
        grid.height() as f64 * res,
        dirt.len(),
        map.display(),
        image.display(),
        world.display()
    );
    Ok(())
}
