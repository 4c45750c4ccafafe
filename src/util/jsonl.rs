//! The one implementation of simgrasp's append-only JSON Lines files (`batch --results`, a synth
//! set's `synth.jsonl`, `trial --record`): one self-contained record per line, appended whole as
//! each unit of work finishes, so a killed run resumes where it stopped and a finished one adds
//! nothing.
//!
//! - **One writer**: [`Appender::open`] takes an exclusive advisory lock on the file (`flock`) for
//!   as long as the appender lives; a second writer is refused at once, naming the file. Open the
//!   appender before reading the records a run resumes from, so nobody appends in between. On a
//!   network file system the lock is only as good as the server's locking (NFSv4 honours it across
//!   machines; others may lock per machine only): keep one file per shard there.
//! - **Reading**: a missing file holds no records. A last line without its newline (a run killed
//!   while writing it) is cut from the file, so that unit of work runs again, but only when it
//!   starts as a record does (`{`) and every whole line is a record: any other file is refused
//!   as it is. Blank lines are skipped. Any other line that is not a record is an error naming
//!   the file and the line.
//! - **Appending**: each record is serialised to one line and written, newline included, by one
//!   `write_all` on a file opened for appending; appends from many threads go through one lock, so
//!   lines never interleave. The file is flushed to the disk (`fdatasync`) at most once a second
//!   and when the appender is finished or dropped: a crash of the process loses nothing written, a
//!   power cut at most the last second of lines (and a torn last line, which reading cuts).
//! - **Numbers**: a figure that was not measured is `None` in the record and `null` in the file
//!   (`crate::util::measured`); serde_json writes any non-finite number as `null` too.
//! - **Settings**: a record carries the settings that made it and [`settings_hash`] of them; a
//!   resume or merge names the first setting that differs ([`first_difference`]).

use crate::util::error::{Error, Result};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often an appender flushes its file to the disk at most.
pub const SYNC_INTERVAL: Duration = Duration::from_secs(1);

/// The records of the file at `path` (see the module docs); `what` names a record in errors
/// ("a trial record").
pub fn read<T: DeserializeOwned>(path: &Path, what: &str) -> Result<Vec<T>> {
    Ok(read_numbered(path, what)?
        .into_iter()
        .map(|(_, record)| record)
        .collect())
}

/// The records of the file at `path` with their line numbers (from 1), as [`read`].
pub fn read_numbered<T: DeserializeOwned>(path: &Path, what: &str) -> Result<Vec<(usize, T)>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(path, e)),
    };
    let complete = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
    let records = complete
        .lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            serde_json::from_str(line)
                .map(|record| (i + 1, record))
                .map_err(|e| Error::parse(path, i + 1, format!("not {what}: {e}")))
        })
        .collect::<Result<Vec<_>>>()?;
    let torn = &text[complete.len()..];
    if !torn.trim().is_empty() {
        // Only a record's start is cut (a run killed while writing it), and only from a file
        // whose whole lines are records: anything else is not this kind of file, left as it is.
        let line = complete.lines().count() + 1;
        if !torn.trim_start().starts_with('{') {
            return Err(Error::parse(
                path,
                line,
                format!(
                    "not {what} (a last line without its newline that is no record's start: the file is left as it is)"
                ),
            ));
        }
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| Error::write(path, e))?;
        file.set_len(complete.len() as u64)
            .map_err(|e| Error::write(path, e))?;
    }
    Ok(records)
}

/// FNV-1a of `settings`' JSON, as hex: the `settings_hash` a record carries beside its settings.
pub fn settings_hash<T: Serialize>(settings: &T) -> String {
    let json = serde_json::to_vec(settings).expect("settings serialise");
    format!("{:016x}", crate::util::rng::fnv1a(json))
}

/// The first leaf where the JSON of two settings differs, with its dotted path (`projection.approach`):
/// `(path, a's value, b's value)`; top-level fields named in `skip` are not compared.
pub fn first_difference<T: Serialize>(
    a: &T,
    b: &T,
    skip: &[&str],
) -> Option<(String, String, String)> {
    use serde_json::Value;
    fn leaf(path: &str, a: &Value, b: &Value) -> Option<(String, String, String)> {
        match (a, b) {
            (Value::Object(a), Value::Object(b)) => a.iter().find_map(|(key, value)| {
                leaf(
                    &format!("{path}.{key}"),
                    value,
                    b.get(key).unwrap_or(&Value::Null),
                )
            }),
            _ if a == b => None,
            _ => Some((path.to_string(), a.to_string(), b.to_string())),
        }
    }
    let value = |s: &T| serde_json::to_value(s).expect("settings serialise");
    let (Value::Object(a), Value::Object(b)) = (value(a), value(b)) else {
        return None;
    };
    a.iter()
        .filter(|(key, _)| !skip.contains(&key.as_str()))
        .find_map(|(key, value)| leaf(key, value, b.get(key).unwrap_or(&Value::Null)))
}

/// `records` as the lines an [`Appender`] writes for them, in the order given (to rewrite a
/// finished file in a fixed order).
pub fn lines<T: Serialize>(records: &[T]) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    for record in records {
        let line = serde_json::to_string(record).map_err(|e| Error::serialise("a record", e))?;
        out.extend_from_slice(line.as_bytes());
        out.push(b'\n');
    }
    Ok(out)
}

/// Appends whole records to a JSON Lines file, holding its lock (see the module docs).
pub struct Appender {
    path: PathBuf,
    file: Mutex<Synced>,
}

/// The file and when it was last flushed to the disk.
struct Synced {
    file: std::fs::File,
    last_sync: Instant,
}

impl Appender {
    /// Opens `path` for appending, creating it when missing, and locks it; another writer holding
    /// the lock is an error naming the file.
    pub fn open(path: &Path) -> Result<Self> {
        crate::util::fsutil::check_writable(path)?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::write(path, e))?;
        Self::locked(path, file)
    }

    /// Creates (or empties) `path`, locked, and opens it for appending: a file written from
    /// scratch.
    pub fn create(path: &Path) -> Result<Self> {
        crate::util::fsutil::check_writable(path)?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::write(path, e))?;
        let appender = Self::locked(path, file)?;
        appender
            .lock()
            .file
            .set_len(0)
            .map_err(|e| Error::write(path, e))?;
        Ok(appender)
    }

    /// Refuses a file a running writer holds (its exclusive lock): a reader must not read, or
    /// cut the torn last line of, a file still being written.
    pub fn check_not_being_written(path: &Path) -> Result<()> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        match file.try_lock_shared() {
            Ok(()) => Ok(()),
            Err(std::fs::TryLockError::WouldBlock) => Err(Error::dataset(
                path,
                "is still being written (a running simgrasp holds the file's lock): merge it when that run has finished",
            )),
            Err(std::fs::TryLockError::Error(e)) => Err(Error::io(path, e)),
        }
    }

    fn locked(path: &Path, file: std::fs::File) -> Result<Self> {
        crate::util::lock::lock_exclusive(&file, path)?;
        Ok(Self {
            path: path.to_path_buf(),
            file: Mutex::new(Synced {
                file,
                last_sync: Instant::now(),
            }),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Synced> {
        self.file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Appends `record` as one line.
    pub fn append<T: Serialize>(&self, record: &T) -> Result<()> {
        let line = lines(std::slice::from_ref(record))?;
        let mut out = self.lock();
        out.file
            .write_all(&line)
            .map_err(|e| Error::write(&self.path, e))?;
        if out.last_sync.elapsed() >= SYNC_INTERVAL {
            out.file
                .sync_data()
                .map_err(|e| Error::write(&self.path, e))?;
            out.last_sync = Instant::now();
        }
        Ok(())
    }

    /// Flushes everything appended to the disk and releases the file.
    pub fn finish(self) -> Result<()> {
        self.lock()
            .file
            .sync_data()
            .map_err(|e| Error::write(&self.path, e))
    }
}

impl Drop for Appender {
    fn drop(&mut self) {
        // Best effort: `finish` reports a failure, a drop (an error path) cannot.
        let _ = self.lock().file.sync_data();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct R {
        n: u32,
    }

    #[test]
    fn a_torn_tail_is_cut_blank_lines_skipped_and_bad_lines_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.jsonl");
        assert!(read::<R>(&path, "a record").unwrap().is_empty());
        let out = Appender::open(&path).unwrap();
        out.append(&R { n: 1 }).unwrap();
        out.append(&R { n: 2 }).unwrap();
        drop(out);
        // A run killed while writing its third line, and a blank line before it.
        let mut text = std::fs::read_to_string(&path).unwrap();
        let whole = text.len();
        text.push_str("\n{\"n\": 3");
        std::fs::write(&path, &text).unwrap();
        assert_eq!(
            read::<R>(&path, "a record").unwrap(),
            vec![R { n: 1 }, R { n: 2 }]
        );
        // The tail was cut: the file ends with the blank line's newline.
        assert_eq!(std::fs::read_to_string(&path).unwrap().len(), whole + 1);
        std::fs::write(&path, "{\"n\": 1}\nnot json\n").unwrap();
        let err = read::<R>(&path, "a record").unwrap_err().to_string();
        assert!(
            err.contains("r.jsonl:2:") && err.contains("not a record"),
            "{err}"
        );
        // Not a results file (a scene given as --results): nothing is cut, whatever its end.
        for other in [
            "(\n    name: \"box\",\n)",
            "{\"n\": 1}\nnot json\n{\"n\": 3",
        ] {
            std::fs::write(&path, other).unwrap();
            assert!(read::<R>(&path, "a record").is_err(), "{other}");
            assert_eq!(std::fs::read_to_string(&path).unwrap(), other);
        }
    }

    #[test]
    fn one_writer_at_a_time() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.jsonl");
        let first = Appender::open(&path).unwrap();
        let second = Appender::open(&path).err().expect("the file is locked");
        assert!(
            second.to_string().contains("another simgrasp run"),
            "{second}"
        );
        assert!(Appender::create(&path).is_err());
        first.append(&R { n: 7 }).unwrap();
        first.finish().unwrap();
        let again = Appender::open(&path).unwrap();
        again.append(&R { n: 8 }).unwrap();
        drop(again);
        assert_eq!(
            read::<R>(&path, "a record").unwrap(),
            vec![R { n: 7 }, R { n: 8 }]
        );
    }
}
