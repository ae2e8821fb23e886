//! Loading occupancy maps: ROS map_server YAML files (with a PGM or PNG image) and bare images
//! (PNG or PGM; grey, grey+alpha, RGB, RGBA) with a given resolution.
//!
//! Bare images follow the segmentation benchmark's rule: a grey value of 250 or more is free,
//! darker than 90 (map_server's default occupied threshold, 0.65) is occupied, anything between
//! (unknown areas, furniture drawn in grey) is unknown. Map YAML images follow map_server
//! (`negate`, `occupied_thresh`, `free_thresh`, `mode`).
//!
//! Every image is checked against a cell limit from its header before a pixel buffer exists.

mod error;
mod raster;
pub mod synthetic;
mod yaml;

use std::path::Path;

use roomtour_core::input::read_text;
use roomtour_core::limits::RESOLUTION_M;
use roomtour_robot::Pose2D;
use roomtour_robot::grid::{Cell, OccupancyGrid};

pub use error::MapError;
pub use raster::{GreyRule, Raster, read_raster, read_raster_bytes};
pub use yaml::{MapYaml, Mode, parse_map_yaml};

/// The default cell limit of `segment` and `plan`: 25 million cells (5000 × 5000, 250 m
/// square at 0.05 m per cell; the largest real building map used in testing has 4.74
/// million; memory per cell is measured in the README's "Limits and guarantees"). Missions
/// have their own, smaller limit ([`roomtour_core::limits::MAX_MISSION_CELLS`]).
pub const DEFAULT_MAX_CELLS: u64 = 25_000_000;

/// Largest map YAML file read, bytes (a map YAML is a few hundred bytes).
pub const MAX_MAP_YAML_BYTES: u64 = 64 * 1024;

/// Largest map image file read, bytes (an ASCII PGM of the largest accepted map stays below).
pub const MAX_MAP_IMAGE_BYTES: u64 = 512 * 1024 * 1024;

/// Grey value from which a pixel of a bare image is free.
pub const BARE_FREE_GREY: u8 = 250;

/// Grey value below which a pixel of a bare image is occupied (map_server's 0.65 threshold).
pub const BARE_OCCUPIED_GREY: u8 = 90;

/// Options for [`load_map`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadOptions {
    /// Metres per cell for bare images (a map YAML brings its own).
    pub resolution: f64,
    /// Largest accepted image, in cells.
    pub max_cells: u64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            resolution: 0.05,
            max_cells: DEFAULT_MAX_CELLS,
        }
    }
}

/// Loads a map: a `.yaml`/`.yml` file is read as a map_server description, anything else as a
/// bare PNG/PGM image with `options.resolution` and the origin at (0, 0).
pub fn load_map(path: &Path, options: &LoadOptions) -> Result<OccupancyGrid, MapError> {
    let is_yaml = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"));
    if is_yaml {
        let text = read_text(path, MAX_MAP_YAML_BYTES, "a map YAML file")?;
        let desc = parse_map_yaml(path, &text)?;
        let raster = read_raster(&desc.image, options.max_cells, GreyRule::Mean)?;
        let cells = ros_cells(&raster, &desc);
        grid(path, raster, cells, desc.resolution, desc.origin)
    } else {
        if !RESOLUTION_M.contains(options.resolution) {
            return Err(MapError::Resolution {
                path: path.to_path_buf(),
                line: None,
                column: None,
                value: options.resolution,
            });
        }
        let raster = read_raster(path, options.max_cells, GreyRule::Luma)?;
        let cells = bare_cells(&raster);
        grid(path, raster, cells, options.resolution, Pose2D::default())
    }
}

/// Loads a map_server map held in memory (e.g. built into the binary): the YAML text and the
/// bytes of its PNG/PGM image. `path` names the YAML in errors; its `image:` field is only
/// parsed (the image is `image`). Same checks and errors as [`load_map`].
pub fn load_map_bytes(
    path: &Path,
    yaml: &str,
    image: &[u8],
    options: &LoadOptions,
) -> Result<OccupancyGrid, MapError> {
    let desc = parse_map_yaml(path, yaml)?;
    let raster = read_raster_bytes(&desc.image, image, options.max_cells, GreyRule::Mean)?;
    let cells = ros_cells(&raster, &desc);
    grid(path, raster, cells, desc.resolution, desc.origin)
}

fn grid(
    path: &Path,
    raster: Raster,
    cells: Vec<Cell>,
    resolution: f64,
    origin: Pose2D,
) -> Result<OccupancyGrid, MapError> {
    OccupancyGrid::from_cells(raster.width, raster.height, cells, resolution, origin).map_err(|e| {
        MapError::Corrupt {
            path: path.to_path_buf(),
            detail: e.to_string(),
        }
    })
}

/// Cells of a bare image by the benchmark rule (alpha is ignored: the grey channel decides).
pub fn bare_cells(raster: &Raster) -> Vec<Cell> {
    raster
        .grey
        .iter()
        .map(|&g| {
            if g >= BARE_FREE_GREY {
                Cell::Free
            } else if g < BARE_OCCUPIED_GREY {
                Cell::Occupied
            } else {
                Cell::Unknown
            }
        })
        .collect()
}

/// Cells of a map_server image, as map_server computes them (alpha never changes the outcome
/// on a three-valued grid).
pub fn ros_cells(raster: &Raster, desc: &MapYaml) -> Vec<Cell> {
    raster
        .grey
        .iter()
        .map(|&g| {
            let g = if desc.negate { 255 - g } else { g };
            if desc.mode == Mode::Raw {
                // The value is the occupancy in percent; 255 (-1 as a signed byte) is unknown.
                return match g {
                    255 => Cell::Unknown,
                    v if f64::from(v) >= desc.occupied_thresh * 100.0 => Cell::Occupied,
                    v if f64::from(v) <= desc.free_thresh * 100.0 => Cell::Free,
                    _ => Cell::Unknown,
                };
            }
            let occ = (255.0 - f64::from(g)) / 255.0;
            if occ > desc.occupied_thresh {
                Cell::Occupied
            } else if occ < desc.free_thresh {
                Cell::Free
            } else {
                // Trinary: unknown. Scale: a graded value (map_server also makes transparent
                // pixels unknown) that the three-valued grid can only hold as unknown.
                Cell::Unknown
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    const YAML: &str = "image: room.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    #[test]
    fn a_map_in_memory_loads_like_the_file() {
        // 3 x 1 image: occupied, unknown, free.
        let mut pgm = b"P5\n3 1\n255\n".to_vec();
        pgm.extend([0u8, 205, 254]);
        let g =
            load_map_bytes(Path::new("room.yaml"), YAML, &pgm, &LoadOptions::default()).unwrap();
        assert_eq!(g.width(), 3);
        assert_eq!(g.cells(), &[Cell::Occupied, Cell::Unknown, Cell::Free]);
        assert!((g.resolution() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_broken_image_in_memory_is_a_typed_error_naming_it() {
        let e = load_map_bytes(
            Path::new("room.yaml"),
            YAML,
            b"P5\n3 1\n255\n\x00",
            &LoadOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, MapError::Corrupt { .. }), "{e:?}");
        assert!(e.to_string().contains("room.pgm"), "{e}");
        let e = load_map_bytes(
            Path::new("room.yaml"),
            YAML,
            b"GIF89a",
            &LoadOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, MapError::Unsupported { .. }), "{e:?}");
    }
}
