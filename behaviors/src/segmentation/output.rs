//! Segmentation files: the label image (16-bit grey PNG, pixel = room id) and a picture for
//! people (rooms in distinct colours, their ids and centres).

use std::path::{Path, PathBuf};

use image::{ImageBuffer, Luma, Rgb, RgbImage};
use roomtour_robot::grid::{Cell, OccupancyGrid};
use thiserror::Error;

use super::Segmentation;
use crate::drawing::{draw_room_label, label_scale, room_colour};

/// A segmentation file that could not be written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// More rooms than a 16-bit label image can hold.
    #[error("{}: {rooms} rooms do not fit a 16-bit label image (at most 65535)", path.display())]
    TooManyRooms {
        /// The output file.
        path: PathBuf,
        /// Number of rooms.
        rooms: usize,
    },
    /// Encoding or writing failed.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// The encoder's or the file system's error.
        #[source]
        source: image::ImageError,
    },
}

/// Writes the label image: 16-bit grey PNG of the map's size, pixel value = room id, 0 = none.
pub fn write_labels_png(seg: &Segmentation, path: &Path) -> Result<(), OutputError> {
    if seg.rooms.len() > usize::from(u16::MAX) {
        return Err(OutputError::TooManyRooms {
            path: path.to_path_buf(),
            rooms: seg.rooms.len(),
        });
    }
    let data: Vec<u16> = seg.labels.iter().map(|&l| l as u16).collect();
    let img: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(seg.width as u32, seg.height as u32, data).ok_or_else(|| {
            OutputError::Write {
                path: path.to_path_buf(),
                source: image::ImageError::Parameter(image::error::ParameterError::from_kind(
                    image::error::ParameterErrorKind::DimensionMismatch,
                )),
            }
        })?;
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| OutputError::Write {
            path: path.to_path_buf(),
            source,
        })
}

/// Writes [`picture_png`] to `path`.
pub fn write_picture_png(
    grid: &OccupancyGrid,
    seg: &Segmentation,
    path: &Path,
) -> Result<(), OutputError> {
    picture_png(grid, seg)
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| OutputError::Write {
            path: path.to_path_buf(),
            source,
        })
}

/// The picture: rooms in distinct colours, walls black, unknown grey, unlabelled free space
/// white, and for each room its centre (a dot) and its id (digits) beside it.
pub fn picture_png(grid: &OccupancyGrid, seg: &Segmentation) -> RgbImage {
    let (w, h) = (seg.width, seg.height);
    let mut img = RgbImage::new(w as u32, h as u32);
    for (i, px) in img.pixels_mut().enumerate() {
        let l = seg.labels[i];
        let cell = grid.cells()[i];
        *px = Rgb(if l != 0 {
            let c = room_colour(l);
            if cell.is_free() { c } else { c.map(|v| v / 2) }
        } else {
            match cell {
                Cell::Free => [255, 255, 255],
                Cell::Occupied => [0, 0, 0],
                Cell::Unknown => [150, 150, 150],
            }
        });
    }
    let scale = label_scale(w, h);
    for room in &seg.rooms {
        draw_room_label(&mut img, room.centre_cell, room.id, scale);
    }
    img
}
