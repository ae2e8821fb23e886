//! Decoding map images (PNG through the `image` crate, PGM P5/P2 with our own parser) into grey
//! values, checking the cell limit from the header before any pixel buffer is allocated.

use std::io::{BufRead, BufReader, Cursor, Seek};
use std::path::Path;

use image::ImageDecoder;
use image::codecs::png::PngDecoder;

use super::MapError;

/// How colour channels are folded into one grey value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GreyRule {
    /// ITU-R 601 luma (what image tools and the segmentation benchmark use for bare images).
    Luma,
    /// Plain mean of the colour channels (what ROS map_server does).
    Mean,
}

/// A decoded map image: 8-bit grey values (and alpha, when the file has it) in image order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Raster {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Grey value per pixel, row 0 at the top.
    pub grey: Vec<u8>,
    /// Alpha per pixel (255 = opaque), if the image has an alpha channel.
    pub alpha: Option<Vec<u8>>,
}

/// Reads a PNG or PGM file, refusing images of more than `max_cells` pixels before decoding.
pub fn read_raster(path: &Path, max_cells: u64, rule: GreyRule) -> Result<Raster, MapError> {
    let (file, _) =
        roomtour_core::input::open_regular(path, super::MAX_MAP_IMAGE_BYTES, "a map image")?;
    read_raster_from(path, BufReader::new(file), max_cells, rule)
}

/// Like [`read_raster`], from an image already in memory (e.g. one built into the binary);
/// `path` only names it in errors.
pub fn read_raster_bytes(
    path: &Path,
    bytes: &[u8],
    max_cells: u64,
    rule: GreyRule,
) -> Result<Raster, MapError> {
    read_raster_from(path, Cursor::new(bytes), max_cells, rule)
}

fn read_raster_from<R: BufRead + Seek>(
    path: &Path,
    mut reader: R,
    max_cells: u64,
    rule: GreyRule,
) -> Result<Raster, MapError> {
    let magic = reader
        .fill_buf()
        .map_err(|source| MapError::Read {
            path: path.to_path_buf(),
            source,
        })?
        .iter()
        .take(8)
        .copied()
        .collect::<Vec<u8>>();
    if magic.starts_with(b"\x89PNG\r\n\x1a\n") {
        read_png(path, reader, max_cells, rule)
    } else if magic.starts_with(b"P5") || magic.starts_with(b"P2") {
        read_pgm(path, reader, max_cells)
    } else {
        let detail = if magic.starts_with(b"P") && magic.len() >= 2 {
            format!(
                "netpbm type {} (only greyscale PGM P5/P2 is supported)",
                String::from_utf8_lossy(&magic[..2])
            )
        } else {
            "not a PNG or PGM image (expected a map YAML, .png or .pgm)".to_string()
        };
        Err(MapError::Unsupported {
            path: path.to_path_buf(),
            detail,
        })
    }
}

fn check_limit(path: &Path, width: u64, height: u64, max_cells: u64) -> Result<(), MapError> {
    if width == 0 || height == 0 {
        return Err(MapError::Corrupt {
            path: path.to_path_buf(),
            detail: format!("image has no pixels ({width} x {height})"),
        });
    }
    if width.saturating_mul(height) > max_cells {
        return Err(MapError::TooLarge {
            path: path.to_path_buf(),
            width,
            height,
            limit: max_cells,
        });
    }
    Ok(())
}

fn read_png<R: BufRead + Seek>(
    path: &Path,
    reader: R,
    max_cells: u64,
    rule: GreyRule,
) -> Result<Raster, MapError> {
    let corrupt = |e: image::ImageError| MapError::Corrupt {
        path: path.to_path_buf(),
        detail: e.to_string(),
    };
    let decoder = PngDecoder::new(reader).map_err(corrupt)?;
    let (w, h) = decoder.dimensions();
    check_limit(path, u64::from(w), u64::from(h), max_cells)?;
    let color = decoder.color_type();
    let mut buf = vec![0u8; usize::try_from(decoder.total_bytes()).unwrap_or(usize::MAX)];
    decoder.read_image(&mut buf).map_err(corrupt)?;
    let (width, height) = (w as usize, h as usize);
    let channels = usize::from(color.channel_count());
    let wide = color.bytes_per_pixel() as usize / channels == 2;
    // Sample `c` of pixel `i` as 8 bits (16-bit PNGs are big-endian; keep the high byte).
    let sample = |i: usize, c: usize| -> u8 {
        if wide {
            buf[(i * channels + c) * 2]
        } else {
            buf[i * channels + c]
        }
    };
    let n = width * height;
    let has_alpha = color.has_alpha();
    let colour = channels - usize::from(has_alpha);
    let mut grey = Vec::with_capacity(n);
    for i in 0..n {
        let g = if colour >= 3 {
            let (r, g, b) = (
                u32::from(sample(i, 0)),
                u32::from(sample(i, 1)),
                u32::from(sample(i, 2)),
            );
            match rule {
                GreyRule::Luma => (r * 299 + g * 587 + b * 114 + 500) / 1000,
                GreyRule::Mean => (r + g + b) / 3,
            }
        } else {
            u32::from(sample(i, 0))
        };
        grey.push(g.min(255) as u8);
    }
    let alpha = has_alpha.then(|| (0..n).map(|i| sample(i, colour)).collect());
    Ok(Raster {
        width,
        height,
        grey,
        alpha,
    })
}

/// Reads PGM header tokens (skipping whitespace and `#` comments) one byte at a time.
struct PgmHeader<'a, R: BufRead> {
    reader: &'a mut R,
    path: &'a Path,
}

impl<R: BufRead> PgmHeader<'_, R> {
    fn byte(&mut self) -> Result<Option<u8>, MapError> {
        let mut b = [0u8; 1];
        match self.reader.read(&mut b) {
            Ok(0) => Ok(None),
            Ok(_) => Ok(Some(b[0])),
            Err(source) => Err(MapError::Read {
                path: self.path.to_path_buf(),
                source,
            }),
        }
    }

    /// The next decimal number; consumes exactly one whitespace byte after it.
    fn number(&mut self, what: &str) -> Result<u64, MapError> {
        let corrupt = |detail: String| MapError::Corrupt {
            path: self.path.to_path_buf(),
            detail,
        };
        let mut c = self.byte()?;
        loop {
            match c {
                Some(b'#') => {
                    while !matches!(c, None | Some(b'\n') | Some(b'\r')) {
                        c = self.byte()?;
                    }
                }
                Some(b) if b.is_ascii_whitespace() => c = self.byte()?,
                _ => break,
            }
        }
        let mut value: u64 = 0;
        let mut digits = 0;
        while let Some(b) = c {
            if !b.is_ascii_digit() {
                break;
            }
            value = value
                .checked_mul(10)
                .and_then(|v| v.checked_add(u64::from(b - b'0')))
                .ok_or_else(|| corrupt(format!("PGM {what} is too large")))?;
            digits += 1;
            c = self.byte()?;
        }
        match c {
            _ if digits == 0 => Err(corrupt(format!(
                "PGM header: expected the {what} as a number{}",
                if c.is_none() {
                    ", found the end of the file"
                } else {
                    ""
                }
            ))),
            Some(b) if !b.is_ascii_whitespace() => Err(corrupt(format!(
                "PGM header: unexpected byte {b:#04x} after the {what}"
            ))),
            _ => Ok(value),
        }
    }
}

fn read_pgm<R: BufRead>(path: &Path, mut reader: R, max_cells: u64) -> Result<Raster, MapError> {
    let corrupt = |detail: String| MapError::Corrupt {
        path: path.to_path_buf(),
        detail,
    };
    let mut magic = [0u8; 2];
    reader
        .read_exact(&mut magic)
        .map_err(|source| MapError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    let binary = &magic == b"P5";
    let (width, height, maxval) = {
        let mut header = PgmHeader {
            reader: &mut reader,
            path,
        };
        let w = header.number("width")?;
        let h = header.number("height")?;
        // Check before reading maxval: no pixel buffer is allocated until the size is accepted.
        check_limit(path, w, h, max_cells)?;
        let m = header.number("maxval")?;
        (w as usize, h as usize, m)
    };
    if maxval == 0 || maxval > 65535 {
        return Err(corrupt(format!(
            "PGM maxval must be 1..=65535, got {maxval}"
        )));
    }
    let n = width * height;
    let scale = |v: u64| -> u8 { ((v.min(maxval) * 255 + maxval / 2) / maxval) as u8 };
    let mut grey = Vec::with_capacity(n);
    if binary {
        let bytes_per = if maxval > 255 { 2 } else { 1 };
        let mut data = vec![0u8; n * bytes_per];
        reader.read_exact(&mut data).map_err(|_| {
            corrupt(format!(
                "PGM pixel data is truncated: expected {} bytes for {width} x {height}",
                n * bytes_per
            ))
        })?;
        if bytes_per == 1 {
            grey.extend(data.iter().map(|&v| scale(u64::from(v))));
        } else {
            grey.extend(
                data.chunks_exact(2)
                    .map(|p| scale(u64::from(u16::from_be_bytes([p[0], p[1]])))),
            );
        }
    } else {
        let mut header = PgmHeader {
            reader: &mut reader,
            path,
        };
        for i in 0..n {
            let v = header.number("pixel value").map_err(|e| match e {
                MapError::Corrupt { .. } => corrupt(format!(
                    "PGM (P2) pixel data is truncated or broken at pixel {i} of {n}"
                )),
                other => other,
            })?;
            if v > maxval {
                return Err(corrupt(format!(
                    "PGM (P2) pixel {i} is {v}, above maxval {maxval}"
                )));
            }
            grey.push(scale(v));
        }
    }
    Ok(Raster {
        width,
        height,
        grey,
        alpha: None,
    })
}
