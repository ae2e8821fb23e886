//! Why a map could not be loaded.

use std::io;
use std::path::PathBuf;

use roomtour_core::limits::RESOLUTION_M;
use thiserror::Error;

/// `:LINE:COLUMN` (or `:LINE`) when known.
fn at(line: Option<u64>, column: Option<u64>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

/// A map file that could not be turned into an occupancy grid. Every variant names the file.
#[derive(Debug, Error)]
pub enum MapError {
    /// The file is missing or cannot be read.
    #[error("{}: cannot read the file: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: io::Error,
    },
    /// The YAML is not well formed (the message carries line and column).
    #[error("{}: invalid YAML: {message}", path.display())]
    Yaml {
        /// The YAML file.
        path: PathBuf,
        /// The parser's located message.
        message: String,
    },
    /// The file is not a regular file or is larger than a map file may be (the input policy
    /// of [`roomtour_core::input`]; the message names the file and the limit).
    #[error(transparent)]
    Input(roomtour_core::input::ReadError),
    /// A field of the map YAML is missing or has a wrong value.
    #[error("{}{}: field `{field}`: {message}", path.display(), at(*line, *column))]
    Field {
        /// The YAML file.
        path: PathBuf,
        /// 1-based line of the value, when known.
        line: Option<u64>,
        /// 1-based column of the value, when known.
        column: Option<u64>,
        /// The field's name.
        field: &'static str,
        /// What was expected.
        message: String,
    },
    /// The resolution is outside [`roomtour_core::limits::RESOLUTION_M`] (or not a number).
    #[error("{}{}: field `resolution`: {}", path.display(), at(*line, *column), RESOLUTION_M.check(*value).err().map(|e| e.to_string()).unwrap_or_default())]
    Resolution {
        /// The file the resolution belongs to.
        path: PathBuf,
        /// 1-based line of the value, when it comes from a file.
        line: Option<u64>,
        /// 1-based column of the value, when it comes from a file.
        column: Option<u64>,
        /// The rejected value.
        value: f64,
    },
    /// The file is not a PNG, PGM (P5/P2) or map YAML.
    #[error("{}: unsupported map format: {detail}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        detail: String,
    },
    /// The image header announces more cells than the configured limit.
    #[error("{}: image of {width} x {height} cells exceeds the limit of {limit} cells", path.display())]
    TooLarge {
        /// The image file.
        path: PathBuf,
        /// Width from the header.
        width: u64,
        /// Height from the header.
        height: u64,
        /// The configured cell limit.
        limit: u64,
    },
    /// The image data is broken (bad header, truncated pixel data, decoder error).
    #[error("{}: corrupt image: {detail}", path.display())]
    Corrupt {
        /// The image file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
}

impl From<roomtour_core::input::ReadError> for MapError {
    /// An operating-system error stays [`MapError::Read`]; the policy's refusals are
    /// [`MapError::Input`].
    fn from(e: roomtour_core::input::ReadError) -> Self {
        match e {
            roomtour_core::input::ReadError::Io { path, source } => MapError::Read { path, source },
            other => MapError::Input(other),
        }
    }
}
