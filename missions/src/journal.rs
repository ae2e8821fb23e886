//! The mission journal (`--journal DIR`): an append-only JSON-lines file of the mission's
//! progress (finished rooms, cleaned spots, merged detections — whatever userdata keys the
//! mission journals), each line synced to disk before the mission goes on, so that after a
//! crash or `SIGKILL` `--resume` starts from what was really finished.
//!
//! A line is `{"seq": N, "key": K, "value": V}`; the last value of each key wins. A torn last
//! line (the process died mid-write) is ignored; a corrupt line elsewhere is an error.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The journal file's name inside the journal directory.
pub const JOURNAL_FILE: &str = "journal.jsonl";
/// Largest journal accepted on resume, bytes.
pub const MAX_JOURNAL_BYTES: u64 = 256 * 1024 * 1024;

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
    /// A line in the middle of the file is not a journal entry.
    #[error("journal {path}:{line}: not a journal entry: {message}")]
    Corrupt {
        /// The journal file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The journal is larger than any real mission writes.
    #[error("journal {path} is {bytes} bytes, more than the {MAX_JOURNAL_BYTES} accepted")]
    TooBig {
        /// The journal file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
    },
    /// `--resume` was given but the directory has no journal.
    #[error("nothing to resume: {path} does not exist")]
    Missing {
        /// The journal file expected.
        path: PathBuf,
    },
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
    /// Last value per key.
    pub values: BTreeMap<String, serde_json::Value>,
    /// Entries read.
    pub entries: u64,
    /// Whether a torn last line was dropped.
    pub dropped_torn_line: bool,
    /// Bytes of the file up to the end of the last whole entry.
    pub valid_len: u64,
}

/// An open journal that appends and syncs.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
    next_seq: u64,
    last: BTreeMap<String, serde_json::Value>,
}

impl Journal {
    /// The journal file inside `dir`.
    pub fn path_in(dir: &Path) -> PathBuf {
        dir.join(JOURNAL_FILE)
    }

    /// Starts a fresh journal in `dir` (creating it; an old journal is replaced).
    pub fn create(dir: &Path) -> Result<Self, JournalError> {
        let path = Self::path_in(dir);
        let io = |source| JournalError::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(true)
            .open(&path)
            .map_err(io)?;
        file.sync_all().map_err(io)?;
        sync_dir(dir);
        Ok(Self {
            path,
            file,
            next_seq: 0,
            last: BTreeMap::new(),
        })
    }

    /// Opens the journal in `dir` to go on with it, returning what it recorded.
    pub fn resume(dir: &Path) -> Result<(Self, Recovered), JournalError> {
        let path = Self::path_in(dir);
        if !path.exists() {
            return Err(JournalError::Missing { path });
        }
        let recovered = read(&path)?;
        let io = |source| JournalError::Io {
            path: path.clone(),
            source,
        };
        let file = OpenOptions::new().append(true).open(&path).map_err(io)?;
        if recovered.dropped_torn_line {
            // Cut the torn line off so that the next entry starts on a clean line.
            file.set_len(recovered.valid_len).map_err(io)?;
            file.sync_all().map_err(io)?;
        }
        let journal = Self {
            path: path.clone(),
            file,
            next_seq: recovered.entries,
            last: recovered.values.clone(),
        };
        Ok((journal, recovered))
    }

    /// Appends `key = value` and syncs it to disk, unless the journal already holds exactly
    /// this value for the key. Returns whether a line was written.
    pub fn record(&mut self, key: &str, value: &serde_json::Value) -> Result<bool, JournalError> {
        if self.last.get(key) == Some(value) {
            return Ok(false);
        }
        let entry = Entry {
            seq: self.next_seq,
            key: key.to_string(),
            value: value.clone(),
        };
        let mut line = serde_json::to_vec(&entry).map_err(|e| JournalError::Io {
            path: self.path.clone(),
            source: std::io::Error::other(e),
        })?;
        line.push(b'\n');
        let io = |source| JournalError::Io {
            path: self.path.clone(),
            source,
        };
        self.file.write_all(&line).map_err(io)?;
        self.file.sync_data().map_err(io)?;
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

/// Reads a journal file.
pub fn read(path: &Path) -> Result<Recovered, JournalError> {
    let io = |source| JournalError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(io)?;
    let bytes = file.metadata().map_err(io)?.len();
    if bytes > MAX_JOURNAL_BYTES {
        return Err(JournalError::TooBig {
            path: path.to_path_buf(),
            bytes,
        });
    }
    let mut lines: Vec<Vec<u8>> = Vec::new();
    for line in BufReader::new(file).split(b'\n') {
        let line = line.map_err(io)?;
        lines.push(line);
    }
    let mut out = Recovered::default();
    let n = lines.len();
    let mut offset = 0u64;
    for (i, line) in lines.iter().enumerate() {
        // Every line but a torn last one ended with '\n'.
        let end = (offset + line.len() as u64 + 1).min(bytes);
        let text = String::from_utf8_lossy(line);
        if text.trim().is_empty() {
            offset = end;
            out.valid_len = end;
            continue;
        }
        match serde_json::from_str::<Entry>(&text) {
            Ok(e) => {
                out.values.insert(e.key, e.value);
                out.entries += 1;
                offset = end;
                out.valid_len = end;
            }
            // Only the very last line can be torn by a crash.
            Err(_) if i + 1 == n => out.dropped_torn_line = true,
            Err(e) => {
                return Err(JournalError::Corrupt {
                    path: path.to_path_buf(),
                    line: i + 1,
                    message: e.to_string(),
                });
            }
        }
    }
    Ok(out)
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

    #[test]
    fn last_value_wins_and_duplicates_are_skipped() {
        let dir = tmp("last");
        let mut j = Journal::create(&dir).unwrap();
        assert!(j.record("rooms", &json!([1])).unwrap());
        assert!(!j.record("rooms", &json!([1])).unwrap());
        assert!(j.record("rooms", &json!([1, 2])).unwrap());
        assert!(j.record("dirt", &json!({"a": 1})).unwrap());
        drop(j);
        let (mut j, r) = Journal::resume(&dir).unwrap();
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
        let mut j = Journal::create(&dir).unwrap();
        j.record("k", &json!(1)).unwrap();
        drop(j);
        let path = Journal::path_in(&dir);
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"{\"seq\":1,\"key\":\"k\",\"val").unwrap();
        drop(f);
        let (mut j, r) = Journal::resume(&dir).unwrap();
        assert!(r.dropped_torn_line);
        assert_eq!(r.values["k"], json!(1));
        j.record("k", &json!(2)).unwrap();
        assert_eq!(read(&path).unwrap().values["k"], json!(2));
        std::fs::write(&path, "garbage\n{\"seq\":0,\"key\":\"k\",\"value\":1}\n").unwrap();
        assert!(matches!(
            read(&path),
            Err(JournalError::Corrupt { line: 1, .. })
        ));
    }

    #[test]
    fn resume_without_journal_says_so() {
        let dir = tmp("missing");
        assert!(matches!(
            Journal::resume(&dir),
            Err(JournalError::Missing { .. })
        ));
    }
}
