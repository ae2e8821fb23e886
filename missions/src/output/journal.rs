//! The mission journal (`--journal DIR`): an append-only JSON-lines file of the mission's
//! progress (finished rooms, cleaned spots, merged detections — whatever userdata keys the
//! mission journals), each line synced to disk before the mission goes on, so that after a
//! crash or `SIGKILL` `--resume` starts from what was really finished.
//!
//! The first line is a [`Header`]: checksums of the mission, the map and the world the
//! journal belongs to; `--resume` refuses a journal whose checksums differ from the run's.
//! Every other line is `{"seq": N, "key": K, "value": V}`; the last value of each key wins. A
//! torn last line (the process died mid-write: no final newline) is dropped and reported; a
//! corrupt line elsewhere is an error.
//!
//! A [`Journal`] is made *pending* ([`Journal::pending`], [`Journal::pending_resume`]): nothing
//! on disk changes until [`Journal::open`], which `roomtour run` calls only after every input
//! was checked, so invalid input never wipes a journal.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use roomtour_core::input;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Where journaled keys go while the mission runs (shared by the journaled states).
pub type JournalSink = std::sync::Arc<std::sync::Mutex<Journal>>;

/// The journal file's name inside the journal directory.
pub const JOURNAL_FILE: &str = "journal.jsonl";
/// Largest journal accepted on resume, bytes.
pub const MAX_JOURNAL_BYTES: u64 = 256 * 1024 * 1024;
/// The journal format this build writes (the header's `roomtour_journal`).
pub const JOURNAL_VERSION: u32 = 1;

/// What can go wrong with a journal.
#[derive(Debug, Error)]
pub enum JournalError {
    /// The file could not be read, written or synced.
    #[error("journal {path}: {source}")]
    Io {
        /// The journal file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a regular file, or too big (the input policy's refusal).
    #[error("journal: {0}")]
    Input(input::ReadError),
    /// A line in the middle of the file is not a journal entry.
    #[error("journal {path}:{line}: not a journal entry: {message}")]
    Corrupt {
        /// The journal file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong (never more than a short excerpt of the line).
        message: String,
    },
    /// `--resume` was given but the directory has no journal.
    #[error("nothing to resume: {path} does not exist")]
    Missing {
        /// The journal file expected.
        path: PathBuf,
    },
    /// The journal has no header: an older roomtour wrote it, without checksums.
    #[error(
        "journal {path} has no header with the checksums of its mission, map and world (an older roomtour wrote it): it cannot be resumed safely; start afresh without --resume"
    )]
    NoHeader {
        /// The journal file.
        path: PathBuf,
    },
    /// The journal belongs to another mission, map or world.
    #[error(
        "journal {path} was written for {}: resume with the same inputs, or start afresh without --resume",
        describe_mismatch(differs)
    )]
    Mismatch {
        /// The journal file.
        path: PathBuf,
        /// What differs: (`mission` | `map` | `world`, journal's checksum, this run's).
        differs: Vec<(&'static str, String, String)>,
    },
    /// The journal path is unusable (e.g. the directory is a file).
    #[error("journal {path}: {message}")]
    Unusable {
        /// The journal directory or file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// [`Journal::record`] before [`Journal::open`] (a bug of the caller).
    #[error("journal {path}: not opened yet")]
    NotOpen {
        /// The journal file.
        path: PathBuf,
    },
}

fn describe_mismatch(differs: &[(&'static str, String, String)]) -> String {
    differs
        .iter()
        .map(|(what, theirs, ours)| {
            format!("another {what} (checksum {theirs}, this run's {ours})")
        })
        .collect::<Vec<_>>()
        .join(" and ")
}

/// The journal's first line: what it belongs to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// The journal format ([`JOURNAL_VERSION`]).
    pub roomtour_journal: u32,
    /// Checksum of the mission (its structure and parameters).
    pub mission: String,
    /// Checksum of the map (size, resolution, origin and every cell).
    pub map: String,
    /// Checksum of the simulated world (`none` off the simulator).
    pub world: String,
}

impl Header {
    /// A header of this build's format.
    pub fn new(mission: String, map: String, world: String) -> Self {
        Self {
            roomtour_journal: JOURNAL_VERSION,
            mission,
            map,
            world,
        }
    }

    /// Refuses `found` (a journal's header) unless it matches `self` (the run's).
    pub fn check(&self, path: &Path, found: Option<&Header>) -> Result<(), JournalError> {
        let Some(found) = found else {
            return Err(JournalError::NoHeader {
                path: path.to_path_buf(),
            });
        };
        let differs: Vec<_> = [
            ("mission", &found.mission, &self.mission),
            ("map", &found.map, &self.map),
            ("world", &found.world, &self.world),
        ]
        .into_iter()
        .filter(|(_, a, b)| a != b)
        .map(|(w, a, b)| (w, input::excerpt(a), b.clone()))
        .collect();
        if differs.is_empty() {
            Ok(())
        } else {
            Err(JournalError::Mismatch {
                path: path.to_path_buf(),
                differs,
            })
        }
    }
}

/// A 64-bit FNV-1a checksum of `bytes`, as 16 hex digits (stable across builds and
/// platforms; it tells inputs apart, it is no protection against forgery).
pub fn checksum(bytes: impl IntoIterator<Item = u8>) -> String {
    roomtour_behaviors::fleet::selection::fnv1a_hex(bytes)
}

/// One journal line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Position in the journal, from 0.
    pub seq: u64,
    /// The userdata key (top-level name).
    pub key: String,
    /// Its value as JSON.
    pub value: serde_json::Value,
}

/// The state a journal describes: the last value of every key.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recovered {
    /// The header, when the journal has one.
    pub header: Option<Header>,
    /// Last value per key.
    pub values: BTreeMap<String, serde_json::Value>,
    /// Entries read.
    pub entries: u64,
    /// Whether a torn last line was dropped.
    pub dropped_torn_line: bool,
    /// Bytes of the file up to the end of the last whole line.
    pub valid_len: u64,
}

/// A journal that appends and syncs, once opened.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    /// Set by [`Journal::open`].
    file: Option<File>,
    /// What `--resume` read (`None`: a fresh journal).
    resumed: Option<Recovered>,
    next_seq: u64,
    last: BTreeMap<String, serde_json::Value>,
}

impl Journal {
    /// The journal file inside `dir`.
    pub fn path_in(dir: &Path) -> PathBuf {
        dir.join(JOURNAL_FILE)
    }

    /// A fresh journal in `dir`, not opened yet (nothing on disk changes until
    /// [`Journal::open`] replaces an old journal). Refuses paths that cannot work.
    pub fn pending(dir: &Path) -> Result<Self, JournalError> {
        let path = Self::path_in(dir);
        check_usable(dir, &path)?;
        Ok(Self {
            path,
            file: None,
            resumed: None,
            next_seq: 0,
            last: BTreeMap::new(),
        })
    }

    /// Reads the journal in `dir` to go on with it; nothing on disk changes until
    /// [`Journal::open`]. Check [`Recovered::header`] first ([`Header::check`]).
    pub fn pending_resume(dir: &Path) -> Result<(Self, Recovered), JournalError> {
        let path = Self::path_in(dir);
        if !path.exists() {
            return Err(JournalError::Missing { path });
        }
        check_usable(dir, &path)?;
        let recovered = read(&path)?;
        let journal = Self {
            path: path.clone(),
            file: None,
            resumed: Some(recovered.clone()),
            next_seq: recovered.entries,
            last: recovered.values.clone(),
        };
        Ok((journal, recovered))
    }

    /// Opens the journal for writing: a fresh one is created (replacing an old one) with
    /// `header` as its first line; a resumed one is appended to (its torn last line cut off).
    pub fn open(&mut self, header: &Header) -> Result<(), JournalError> {
        let path = self.path.clone();
        let io = |source| JournalError::Io {
            path: path.clone(),
            source,
        };
        let file = match &self.resumed {
            None => {
                if let Some(dir) = path.parent() {
                    std::fs::create_dir_all(dir).map_err(io)?;
                }
                let mut file = OpenOptions::new()
                    .create(true)
                    .write(true)
                    .truncate(true)
                    .open(&path)
                    .map_err(io)?;
                let mut line =
                    serde_json::to_vec(header).map_err(|e| io(std::io::Error::other(e)))?;
                line.push(b'\n');
                file.write_all(&line).map_err(io)?;
                file.sync_all().map_err(io)?;
                if let Some(dir) = path.parent() {
                    sync_dir(dir);
                }
                file
            }
            Some(r) => {
                let file = OpenOptions::new().append(true).open(&path).map_err(io)?;
                if r.dropped_torn_line {
                    // Cut the torn line off so that the next entry starts on a clean line.
                    file.set_len(r.valid_len).map_err(io)?;
                    file.sync_all().map_err(io)?;
                }
                file
            }
        };
        self.file = Some(file);
        Ok(())
    }

    /// Starts a fresh journal in `dir` at once (creating it; an old journal is replaced).
    pub fn create(dir: &Path, header: &Header) -> Result<Self, JournalError> {
        let mut j = Self::pending(dir)?;
        j.open(header)?;
        Ok(j)
    }

    /// Opens the journal in `dir` at once to go on with it, returning what it recorded
    /// (refused unless its header matches `header`).
    pub fn resume(dir: &Path, header: &Header) -> Result<(Self, Recovered), JournalError> {
        let (mut j, r) = Self::pending_resume(dir)?;
        header.check(&j.path, r.header.as_ref())?;
        j.open(header)?;
        Ok((j, r))
    }

    /// Appends `key = value` and syncs it to disk, unless the journal already holds exactly
    /// this value for the key. Returns whether a line was written.
    pub fn record(&mut self, key: &str, value: &serde_json::Value) -> Result<bool, JournalError> {
        if self.last.get(key) == Some(value) {
            return Ok(false);
        }
        let io = |source| JournalError::Io {
            path: self.path.clone(),
            source,
        };
        let Some(file) = self.file.as_mut() else {
            return Err(JournalError::NotOpen {
                path: self.path.clone(),
            });
        };
        let entry = Entry {
            seq: self.next_seq,
            key: key.to_string(),
            value: value.clone(),
        };
        let mut line = serde_json::to_vec(&entry).map_err(|e| io(std::io::Error::other(e)))?;
        line.push(b'\n');
        file.write_all(&line).map_err(io)?;
        file.sync_data().map_err(io)?;
        self.next_seq += 1;
        self.last.insert(key.to_string(), value.clone());
        Ok(true)
    }

    /// The journal file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The last recorded value of `key`.
    pub fn last(&self, key: &str) -> Option<&serde_json::Value> {
        self.last.get(key)
    }
}

/// Refuses a journal directory that is not a directory, or a journal that is not a regular
/// file (a FIFO would block, a device would never end).
fn check_usable(dir: &Path, path: &Path) -> Result<(), JournalError> {
    if let Ok(meta) = std::fs::metadata(dir)
        && !meta.is_dir()
    {
        return Err(JournalError::Unusable {
            path: dir.to_path_buf(),
            message: "not a directory".into(),
        });
    }
    if let Ok(meta) = std::fs::metadata(path)
        && !meta.is_file()
    {
        return Err(JournalError::Unusable {
            path: path.to_path_buf(),
            message: "not a regular file".into(),
        });
    }
    Ok(())
}

/// Reads a journal file (a regular file of at most [`MAX_JOURNAL_BYTES`]), one line at a
/// time.
pub fn read(path: &Path) -> Result<Recovered, JournalError> {
    let io = |source| JournalError::Io {
        path: path.to_path_buf(),
        source,
    };
    let (file, _) =
        input::open_regular(path, MAX_JOURNAL_BYTES, "a journal").map_err(|e| match e {
            input::ReadError::Io { path, source } => JournalError::Io { path, source },
            other => JournalError::Input(other),
        })?;
    let mut out = Recovered::default();
    // Never more than the limit, even if the file grows while it is read.
    let mut reader = BufReader::new(std::io::Read::take(file, MAX_JOURNAL_BYTES));
    let mut line = Vec::new();
    let mut offset = 0u64;
    let mut number = 0usize;
    // A bad line is an error unless it turns out to be the torn last one.
    let mut bad: Option<(usize, String)> = None;
    loop {
        line.clear();
        let n = reader.read_until(b'\n', &mut line).map_err(io)?;
        if n == 0 {
            break;
        }
        number += 1;
        if let Some((at, message)) = bad.take() {
            return Err(JournalError::Corrupt {
                path: path.to_path_buf(),
                line: at,
                message,
            });
        }
        let complete = line.last() == Some(&b'\n');
        let text = String::from_utf8_lossy(&line);
        if text.trim().is_empty() {
            if complete {
                offset += n as u64;
                out.valid_len = offset;
            }
            continue;
        }
        if number == 1
            && out.header.is_none()
            && let Ok(h) = serde_json::from_str::<Header>(&text)
        {
            if h.roomtour_journal != JOURNAL_VERSION {
                return Err(JournalError::Corrupt {
                    path: path.to_path_buf(),
                    line: 1,
                    message: format!(
                        "journal format {} (this roomtour reads {JOURNAL_VERSION})",
                        h.roomtour_journal
                    ),
                });
            }
            out.header = Some(h);
            offset += n as u64;
            out.valid_len = offset;
            continue;
        }
        match serde_json::from_str::<Entry>(&text) {
            Ok(e) if complete => {
                out.values.insert(e.key, e.value);
                out.entries += 1;
                offset += n as u64;
                out.valid_len = offset;
            }
            // Without its newline even a parsable line may be cut short: torn.
            Ok(_) => out.dropped_torn_line = true,
            Err(_) if !complete => out.dropped_torn_line = true,
            Err(e) => bad = Some((number, short_error(&e, &text))),
        }
    }
    if let Some((at, message)) = bad {
        return Err(JournalError::Corrupt {
            path: path.to_path_buf(),
            line: at,
            message,
        });
    }
    Ok(out)
}

/// serde's message and a short excerpt of the line (a line may be hundreds of megabytes).
fn short_error(e: &serde_json::Error, line: &str) -> String {
    format!(
        "{e} (the line starts \"{}\")",
        input::excerpt(line.trim_end())
    )
}

/// Syncs a directory so that a newly created file's entry survives a crash (best effort:
/// not every platform can open directories).
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use serde_json::json;

    fn tmp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("roomtour-journal-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn header() -> Header {
        Header::new("m1".into(), "map1".into(), "w1".into())
    }

    #[test]
    fn last_value_wins_and_duplicates_are_skipped() {
        let dir = tmp("last");
        let mut j = Journal::create(&dir, &header()).unwrap();
        assert!(j.record("rooms", &json!([1])).unwrap());
        assert!(!j.record("rooms", &json!([1])).unwrap());
        assert!(j.record("rooms", &json!([1, 2])).unwrap());
        assert!(j.record("dirt", &json!({"a": 1})).unwrap());
        drop(j);
        let (mut j, r) = Journal::resume(&dir, &header()).unwrap();
        assert_eq!(r.header, Some(header()));
        assert_eq!(r.entries, 3);
        assert_eq!(r.values["rooms"], json!([1, 2]));
        assert!(j.record("rooms", &json!([1, 2, 3])).unwrap());
        let r = read(&Journal::path_in(&dir)).unwrap();
        assert_eq!(r.values["rooms"], json!([1, 2, 3]));
        assert_eq!(r.entries, 4);
    }

    #[test]
    fn torn_last_line_is_dropped_but_corruption_inside_is_an_error() {
        let dir = tmp("torn");
        let mut j = Journal::create(&dir, &header()).unwrap();
        j.record("k", &json!(1)).unwrap();
        drop(j);
        let path = Journal::path_in(&dir);
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"{\"seq\":1,\"key\":\"k\",\"val").unwrap();
        drop(f);
        let (mut j, r) = Journal::resume(&dir, &header()).unwrap();
        assert!(r.dropped_torn_line);
        assert_eq!(r.values["k"], json!(1));
        j.record("k", &json!(2)).unwrap();
        let again = read(&path).unwrap();
        assert_eq!(again.values["k"], json!(2));
        assert!(!again.dropped_torn_line);
        std::fs::write(&path, "garbage\n{\"seq\":0,\"key\":\"k\",\"value\":1}\n").unwrap();
        assert!(matches!(
            read(&path),
            Err(JournalError::Corrupt { line: 1, .. })
        ));
        // A bad last line that ends with its newline was not torn by a crash: corrupt.
        std::fs::write(&path, "{\"seq\":0,\"key\":\"k\",\"value\":1}\nbad\n").unwrap();
        assert!(matches!(
            read(&path),
            Err(JournalError::Corrupt { line: 2, .. })
        ));
    }

    #[test]
    fn resume_without_journal_says_so() {
        let dir = tmp("missing");
        assert!(matches!(
            Journal::resume(&dir, &header()),
            Err(JournalError::Missing { .. })
        ));
    }

    #[test]
    fn a_pending_journal_changes_nothing_on_disk() {
        let dir = tmp("pending");
        let mut j = Journal::create(&dir, &header()).unwrap();
        j.record("k", &json!(1)).unwrap();
        drop(j);
        let path = Journal::path_in(&dir);
        let before = std::fs::read(&path).unwrap();
        let mut p = Journal::pending(&dir).unwrap();
        assert!(matches!(
            p.record("k", &json!(2)),
            Err(JournalError::NotOpen { .. })
        ));
        drop(p);
        let (p, _) = Journal::pending_resume(&dir).unwrap();
        drop(p);
        assert_eq!(std::fs::read(&path).unwrap(), before);
    }

    #[test]
    fn resume_refuses_another_mission_map_or_world_and_old_journals() {
        let dir = tmp("mismatch");
        drop(Journal::create(&dir, &header()).unwrap());
        let other = Header::new("m1".into(), "map2".into(), "w2".into());
        let e = Journal::resume(&dir, &other).unwrap_err().to_string();
        assert!(
            e.contains("another map (checksum map1, this run's map2)")
                && e.contains("another world")
                && !e.contains("another mission"),
            "{e}"
        );
        // A journal of an older build (no header) is refused, not trusted.
        std::fs::write(
            Journal::path_in(&dir),
            "{\"seq\":0,\"key\":\"k\",\"value\":1}\n",
        )
        .unwrap();
        let r = read(&Journal::path_in(&dir)).unwrap();
        assert_eq!((r.header, r.entries), (None, 1));
        assert!(matches!(
            Journal::resume(&dir, &header()),
            Err(JournalError::NoHeader { .. })
        ));
    }

    #[test]
    fn a_huge_corrupt_line_is_quoted_only_in_part() {
        let dir = tmp("huge");
        std::fs::create_dir_all(&dir).unwrap();
        let path = Journal::path_in(&dir);
        let mut text = format!("{{\"seq\":0,\"key\":\"{}", "x".repeat(2_000_000));
        text.push_str("\n{\"seq\":1,\"key\":\"k\",\"value\":1}\n");
        std::fs::write(&path, text).unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.len() < 400, "{} bytes: {}", e.len(), &e[..400]);
        assert!(e.contains(":1:"), "{e}");
    }

    #[test]
    fn checksums_are_stable() {
        assert_eq!(checksum(*b""), "cbf29ce484222325");
        assert_eq!(checksum(*b"a"), "af63dc4c8601ec8c");
        assert_ne!(checksum(*b"ab"), checksum(*b"ba"));
    }
}
