//! Generates a furnished synthetic building, splits it into rooms with every method and writes
//! the map and the default method's picture.
//!
//! ```sh
//! cargo run --release -p roomtour-behaviors --example segment_building -- OUT_DIR
//! ```
//! writes `OUT_DIR/building.png` (the map, usable with `roomtour segment`) and
//! `OUT_DIR/segmentation.png`.

use std::path::PathBuf;

use roomtour_behaviors::map::synthetic::{BuildingSpec, building, save_grid_png};
use roomtour_behaviors::segmentation::{Method, segment, write_picture_png};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&out)?;
    let spec = BuildingSpec {
        furniture: true,
        ..BuildingSpec::default()
    };
    let b = building(&spec)?;
    save_grid_png(&b.grid, &out.join("building.png"))?;
    println!(
        "building: {} rooms ({} offices + corridors)",
        b.rooms.len(),
        b.rooms.len() - 1
    );
    for method in Method::ALL {
        let seg = segment(&b.grid, method);
        println!("{method}: {} rooms", seg.rooms.len());
        if method == Method::default() {
            write_picture_png(&b.grid, &seg, &out.join("segmentation.png"))?;
        }
    }
    Ok(())
}
