//! The one policy for reading input files (maps, map images, worlds, missions, includes,
//! journals, traces): only regular files (after following symlinks), never more than a
//! stated number of bytes, and the limit named in the error. A FIFO, a device such as
//! `/dev/zero` or a directory is refused before it is opened, so no read can block or run
//! without end.
//!
//! Also here: [`excerpt`], the short, escaped rendering of untrusted text that error
//! messages quote.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Longest quote of untrusted input an error message carries, characters.
pub const EXCERPT_CHARS: usize = 60;

/// Why an input file was not read.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The path does not lead to a regular file (a FIFO, device, socket or directory).
    #[error("{}: not a regular file ({kind}); only regular files are read", path.display())]
    NotRegular {
        /// The path given.
        path: PathBuf,
        /// What it is instead.
        kind: &'static str,
    },
    /// The file is larger than its kind of input may be.
    #[error("{}: {bytes} bytes is more than the {limit} bytes {what} may have", path.display())]
    TooBig {
        /// The file.
        path: PathBuf,
        /// Its size (or the bytes read before stopping).
        bytes: u64,
        /// The limit.
        limit: u64,
        /// The kind of input, e.g. "a world file".
        what: &'static str,
    },
    /// The file is not UTF-8 text.
    #[error("{}: not UTF-8 text", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
    },
    /// The operating system refused (missing file, no permission, I/O error).
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
}

impl ReadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            ReadError::NotRegular { path, .. }
            | ReadError::TooBig { path, .. }
            | ReadError::NotUtf8 { path }
            | ReadError::Io { path, .. } => path,
        }
    }
}

/// What a file type is, for messages.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a file"
}

/// Opens `path` for reading if it is a regular file of at most `limit` bytes; returns the
/// file and its size. The type is checked before opening (opening a FIFO would block) and
/// again on the open file (the path may have changed in between).
pub fn open_regular(path: &Path, limit: u64, what: &'static str) -> Result<(File, u64), ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(&meta),
        });
    }
    let file = File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(&meta),
        });
    }
    if meta.len() > limit {
        return Err(ReadError::TooBig {
            path: path.to_path_buf(),
            bytes: meta.len(),
            limit,
            what,
        });
    }
    Ok((file, meta.len()))
}

/// Reads a whole regular file of at most `limit` bytes (`what` names the kind of input in
/// the error, e.g. "a world file"). A file that grows while it is read is still cut at the
/// limit.
pub fn read_bytes(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, ReadError> {
    let (file, len) = open_regular(path, limit, what)?;
    let mut buf = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(|source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    if buf.len() as u64 > limit {
        return Err(ReadError::TooBig {
            path: path.to_path_buf(),
            bytes: buf.len() as u64,
            limit,
            what,
        });
    }
    Ok(buf)
}

/// [`read_bytes`] for UTF-8 text.
pub fn read_text(path: &Path, limit: u64, what: &'static str) -> Result<String, ReadError> {
    let bytes = read_bytes(path, limit, what)?;
    String::from_utf8(bytes).map_err(|_| ReadError::NotUtf8 {
        path: path.to_path_buf(),
    })
}

/// At most [`EXCERPT_CHARS`] characters of `text` for an error message, with control
/// characters escaped (so that NUL, ESC or a newline never reach a terminal raw) and `…`
/// when it was cut.
pub fn excerpt(text: &str) -> String {
    excerpt_of(text, EXCERPT_CHARS)
}

/// [`excerpt`] cut after `max_chars` characters instead.
pub fn excerpt_of(text: &str, max_chars: usize) -> String {
    let mut out = String::new();
    for (n, c) in text.chars().enumerate() {
        if n == max_chars {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The first control character in `text`, if any (names shown on terminals and in graph
/// output must have none).
pub fn control_char(text: &str) -> Option<char> {
    text.chars().find(|c| c.is_control())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("roomtour-input-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn regular_files_are_read_within_the_limit() {
        let d = tmp("regular");
        let f = d.join("a.txt");
        std::fs::write(&f, "hello").unwrap();
        assert_eq!(read_text(&f, 5, "a test file").unwrap(), "hello");
        let e = read_text(&f, 4, "a test file").unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::TooBig {
                    bytes: 5,
                    limit: 4,
                    ..
                }
            ),
            "{e}"
        );
        assert!(
            e.to_string().contains("4 bytes a test file may have"),
            "{e}"
        );
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(matches!(
            read_text(&f, 10, "x"),
            Err(ReadError::NotUtf8 { .. })
        ));
    }

    #[test]
    fn directories_devices_and_missing_files_are_refused() {
        let d = tmp("kinds");
        let e = read_bytes(&d, 10, "x").unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        #[cfg(unix)]
        {
            let e = read_bytes(Path::new("/dev/zero"), 10, "x").unwrap_err();
            assert!(
                matches!(
                    e,
                    ReadError::NotRegular {
                        kind: "a character device",
                        ..
                    }
                ),
                "{e}"
            );
            // A symlink to a device is refused too (metadata follows links).
            let link = d.join("zero.yaml");
            std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
            assert!(matches!(
                read_bytes(&link, 10, "x"),
                Err(ReadError::NotRegular { .. })
            ));
        }
        assert!(matches!(
            read_bytes(&d.join("missing"), 10, "x"),
            Err(ReadError::Io { .. })
        ));
    }

    #[test]
    fn excerpts_are_short_and_escaped() {
        assert_eq!(excerpt("ab\u{1b}[2J\n\0"), "ab\\u{1b}[2J\\n\\u{0}");
        let long = "x".repeat(10_000);
        let e = excerpt(&long);
        assert_eq!(e.chars().count(), EXCERPT_CHARS + 1);
        assert!(e.ends_with('…'));
        assert_eq!(control_char("a\tb"), Some('\t'));
        assert_eq!(control_char("fine name"), None);
    }
}
