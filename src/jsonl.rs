//! The one implementation of simgrasp's append-only JSON Lines files (`batch --results`, a synth
//! set's `synth.jsonl`): one self-contained record per line, appended whole as each unit of work
//! finishes, so a killed run resumes where it stopped and a finished one adds nothing.
//!
//! - **Reading**: a missing file holds no records. A last line without its newline (a run killed
//!   while writing it) is cut from the file, so that unit of work runs again. Blank lines are
//!   skipped. Any other line that is not a record is an error naming the file and the line.
//! - **Appending**: each record is serialised to one line and written, newline included, by one
//!   `write_all` on a file opened for appending, then flushed; appends from many threads go through
//!   one lock, so lines never interleave.

use crate::error::{Error, Result};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The records of the file at `path` (see the module docs); `what` names a record in errors
/// ("a trial record").
pub fn read<T: DeserializeOwned>(path: &Path, what: &str) -> Result<Vec<T>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(path, e)),
    };
    let complete = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
    if complete.len() != text.len() {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| Error::write(path, e))?;
        file.set_len(complete.len() as u64)
            .map_err(|e| Error::write(path, e))?;
    }
    complete
        .lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            serde_json::from_str(line)
                .map_err(|e| Error::parse(path, i + 1, format!("not {what}: {e}")))
        })
        .collect()
}

/// Appends whole records to a JSON Lines file (see the module docs).
pub struct Appender {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

impl Appender {
    /// Opens `path` for appending, creating it when missing.
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::write(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// Creates (or empties) `path` and opens it for appending: a file written from scratch.
    pub fn create(path: &Path) -> Result<Self> {
        let file = std::fs::File::create(path).map_err(|e| Error::write(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// Appends `record` as one line.
    pub fn append<T: Serialize>(&self, record: &T) -> Result<()> {
        let mut line = serde_json::to_string(record)
            .map_err(|e| Error::serialise(self.path.display().to_string(), e))?;
        line.push('\n');
        let mut file = self
            .file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        file.write_all(line.as_bytes())
            .and_then(|()| file.flush())
            .map_err(|e| Error::write(&self.path, e))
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
    }
}
