//! The ROS map_server map description (`image`, `resolution`, `origin`, `negate`,
//! `occupied_thresh`, `free_thresh`, `mode`).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_saphyr::Spanned;

use super::MapError;
use roomtour_core::limits::{ANGLE_RAD, COORDINATE_M, RESOLUTION_M, Range};
use roomtour_robot::Pose2D;

/// How map_server turns pixel values into occupancy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Free, occupied or unknown by the two thresholds (the default).
    Trinary,
    /// Like trinary, but values between the thresholds are graded; roomtour's three-valued grid
    /// stores them as unknown.
    Scale,
    /// Pixel values are occupancy values: 0 free, 100 occupied (and above), 255 unknown.
    Raw,
}

/// A validated map YAML.
#[derive(Debug, Clone, PartialEq)]
pub struct MapYaml {
    /// The image, resolved against the YAML's folder.
    pub image: PathBuf,
    /// Metres per pixel.
    pub resolution: f64,
    /// Pose of the image's lower-left corner in the map frame.
    pub origin: Pose2D,
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy probability above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free.
    pub free_thresh: f64,
    /// Pixel interpretation.
    pub mode: Mode,
}

/// Any YAML value, so that type errors can be reported per field by name.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum Raw {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Seq(Vec<Raw>),
    Other(serde::de::IgnoredAny),
}

impl Raw {
    fn kind(&self) -> &'static str {
        match self {
            Raw::Bool(_) => "a boolean",
            Raw::Int(_) | Raw::Float(_) => "a number",
            Raw::Str(_) => "a string",
            Raw::Seq(_) => "a list",
            Raw::Other(_) => "a mapping or null",
        }
    }

    fn number(&self) -> Option<f64> {
        match self {
            Raw::Int(i) => Some(*i as f64),
            Raw::Float(f) => Some(*f),
            _ => None,
        }
    }
}

#[derive(Debug, Deserialize)]
struct RawYaml {
    image: Option<Spanned<Raw>>,
    resolution: Option<Spanned<Raw>>,
    origin: Option<Spanned<Raw>>,
    negate: Option<Spanned<Raw>>,
    occupied_thresh: Option<Spanned<Raw>>,
    free_thresh: Option<Spanned<Raw>>,
    mode: Option<Spanned<Raw>>,
}

/// Parses and validates a map YAML's text; `path` is used for messages and to resolve `image`.
pub fn parse_map_yaml(path: &Path, text: &str) -> Result<MapYaml, MapError> {
    // `.nan` and `.inf` reach the range checks, which name the field.
    let options = serde_saphyr::options! {
        non_finite_float_policy: serde_saphyr::options::NonFiniteFloatPolicy::PassThrough,
    };
    let raw: RawYaml = serde_saphyr::from_str_with_options(text, options).map_err(|e| {
        MapError::Yaml {
            path: path.to_path_buf(),
            // Without the snippet: the file's lines are not echoed.
            message: e.without_snippet().to_string(),
        }
    })?;
    let field = |field: &'static str, v: Option<&Spanned<Raw>>, message: String| MapError::Field {
        path: path.to_path_buf(),
        line: v.map(|s| s.referenced.line()),
        column: v.map(|s| s.referenced.column()),
        field,
        message,
    };
    let number = |name: &'static str, v: &Option<Spanned<Raw>>| -> Result<Option<f64>, MapError> {
        match v {
            None => Ok(None),
            Some(s) => s.value.number().map(Some).ok_or_else(|| {
                field(
                    name,
                    Some(s),
                    format!("expected a number, found {}", s.value.kind()),
                )
            }),
        }
    };
    let in_range = |name: &'static str, v: &Spanned<Raw>, x: f64, range: &Range| {
        range
            .check(x)
            .map_err(|e| field(name, Some(v), e.to_string()))
    };

    let image = match &raw.image {
        Some(Spanned {
            value: Raw::Str(s), ..
        }) if !s.trim().is_empty() => s.trim().to_string(),
        Some(s) => {
            return Err(field(
                "image",
                Some(s),
                format!("expected the image file name, found {}", s.value.kind()),
            ));
        }
        None => return Err(field("image", None, "missing (the map image file)".into())),
    };
    let image = path.parent().unwrap_or(Path::new(".")).join(image);

    let resolution = number("resolution", &raw.resolution)?
        .ok_or_else(|| field("resolution", None, "missing (metres per pixel)".into()))?;
    if !RESOLUTION_M.contains(resolution) {
        return Err(MapError::Resolution {
            path: path.to_path_buf(),
            line: raw.resolution.as_ref().map(|s| s.referenced.line()),
            column: raw.resolution.as_ref().map(|s| s.referenced.column()),
            value: resolution,
        });
    }

    let origin = match &raw.origin {
        None => Pose2D::default(),
        Some(s) => {
            let bad = || {
                field(
                    "origin",
                    Some(s),
                    format!(
                        "expected [x, y, yaw] (three numbers), found {}",
                        s.value.kind()
                    ),
                )
            };
            match &s.value {
                Raw::Seq(items) if items.len() == 2 || items.len() == 3 => {
                    let mut v = [0.0; 3];
                    for (i, (slot, item)) in v.iter_mut().zip(items).enumerate() {
                        let x = item.number().ok_or_else(bad)?;
                        let range = if i == 2 { &ANGLE_RAD } else { &COORDINATE_M };
                        *slot = in_range("origin", s, x, range)?;
                    }
                    Pose2D::new(v[0], v[1], v[2])
                }
                _ => return Err(bad()),
            }
        }
    };

    let negate = match &raw.negate {
        None => false,
        Some(s) => match &s.value {
            Raw::Bool(b) => *b,
            Raw::Int(0) => false,
            Raw::Int(1) => true,
            other => {
                return Err(field(
                    "negate",
                    Some(s),
                    format!("expected 0, 1, true or false, found {}", other.kind()),
                ));
            }
        },
    };

    let occupied_thresh = number("occupied_thresh", &raw.occupied_thresh)?.unwrap_or(0.65);
    let free_thresh = number("free_thresh", &raw.free_thresh)?.unwrap_or(0.196);
    for (name, v, s) in [
        ("occupied_thresh", occupied_thresh, &raw.occupied_thresh),
        ("free_thresh", free_thresh, &raw.free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(field(
                name,
                s.as_ref(),
                format!("expected a probability between 0 and 1, got {v}"),
            ));
        }
    }
    if free_thresh > occupied_thresh {
        return Err(field(
            "free_thresh",
            raw.free_thresh.as_ref(),
            format!("must not exceed occupied_thresh ({occupied_thresh}), got {free_thresh}"),
        ));
    }

    let mode = match &raw.mode {
        None => Mode::Trinary,
        Some(s) => match &s.value {
            Raw::Str(m) if m == "trinary" => Mode::Trinary,
            Raw::Str(m) if m == "scale" => Mode::Scale,
            Raw::Str(m) if m == "raw" => Mode::Raw,
            other => {
                return Err(field(
                    "mode",
                    Some(s),
                    format!(
                        "expected trinary, scale or raw, found {}",
                        match other {
                            Raw::Str(m) => format!("\"{m}\""),
                            o => o.kind().to_string(),
                        }
                    ),
                ));
            }
        },
    };

    Ok(MapYaml {
        image,
        resolution,
        origin,
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}
