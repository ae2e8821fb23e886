//! `roomtour segment MAP`: split a map into rooms.

use std::path::PathBuf;
use std::time::Instant;

use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::segmentation::{self, Method};
use serde::Serialize;

use super::CliError;

/// Options of `roomtour segment`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The map: a ROS map_server YAML (with its PGM/PNG image) or a bare PNG/PGM image.
    pub map: PathBuf,
    /// Segmentation method: voronoi (default), distance-tree, distance or morphological.
    #[arg(long, default_value_t = Method::default(), value_parser = parse_method)]
    pub method: Method,
    /// Work-cell size of the distance-based methods in metres: finer maps are pooled to cells
    /// about this long (0 = the map's own cells; morphological always uses them).
    #[arg(long, default_value_t = 0.1, value_name = "M", value_parser = parse_work_cell)]
    pub work_cell: f64,
    /// Metres per pixel of a bare image (a map YAML brings its own).
    #[arg(long, default_value_t = 0.05)]
    pub resolution: f64,
    /// Largest map accepted, in cells.
    #[arg(long, default_value_t = roomtour_behaviors::map::DEFAULT_MAX_CELLS)]
    pub max_cells: u64,
    /// Write the label image here (16-bit grey PNG, pixel = room id, 0 = no room).
    #[arg(long, value_name = "OUT.png")]
    pub labels: Option<PathBuf>,
    /// Write a picture here (rooms in colours, with ids and centres).
    #[arg(long, value_name = "OUT.png")]
    pub picture: Option<PathBuf>,
    /// Write the rooms as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

fn parse_work_cell(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(m) if m.is_finite() && m >= 0.0 => Ok(m),
        _ => Err(format!(
            "`{s}` is not a work-cell size (expected metres ≥ 0, e.g. 0.1)"
        )),
    }
}

#[derive(Serialize)]
struct Report<'a> {
    method: &'static str,
    map: String,
    resolution: f64,
    /// The size of the cells the method worked on (m).
    work_cell_m: f64,
    width: usize,
    height: usize,
    rooms: &'a [segmentation::Room],
    timing_ms: Timing,
}

#[derive(Serialize)]
struct Timing {
    segment: f64,
}

/// Runs `roomtour segment`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let options = LoadOptions {
        resolution: args.resolution,
        max_cells: args.max_cells,
    };
    let grid = load_map(&args.map, &options).map_err(|e| CliError::Input(e.to_string()))?;
    let params = segmentation::Params {
        work_cell_m: args.work_cell,
        ..Default::default()
    };
    let started = Instant::now();
    let seg = segmentation::segment_with(&grid, args.method, &params);
    let segment_ms = started.elapsed().as_secs_f64() * 1000.0;

    if let Some(path) = &args.labels {
        segmentation::write_labels_png(&seg, path).map_err(|e| CliError::Failed(e.to_string()))?;
    }
    if let Some(path) = &args.picture {
        segmentation::write_picture_png(&grid, &seg, path)
            .map_err(|e| CliError::Failed(e.to_string()))?;
    }
    let report = Report {
        method: args.method.name(),
        map: args.map.display().to_string(),
        resolution: grid.resolution(),
        work_cell_m: seg.work_resolution,
        width: grid.width(),
        height: grid.height(),
        rooms: &seg.rooms,
        timing_ms: Timing {
            segment: segment_ms,
        },
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::Failed(format!("cannot encode the JSON report: {e}")))?;
        std::fs::write(path, text + "\n")
            .map_err(|e| CliError::Failed(format!("{}: cannot write: {e}", path.display())))?;
    }
    println!(
        "{}: {} rooms ({}, {:.1} ms)",
        args.map.display(),
        seg.rooms.len(),
        args.method,
        segment_ms
    );
    Ok(())
}
