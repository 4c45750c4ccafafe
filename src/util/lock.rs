//! An exclusive lock for a command that writes a file or folder others may write at once: the
//! advisory `flock` the results files' appender takes too, so a second run is refused at once
//! instead of both exiting 0 with one's work lost.

use crate::util::error::{Error, Result};
use std::path::Path;

/// Takes `file`'s exclusive lock for the run writing `path`, or refuses (naming `path`) when
/// another run holds it. The results files' appender and [`WriteLock`] both lock through it.
pub fn lock_exclusive(file: &std::fs::File, path: &Path) -> Result<()> {
    match file.try_lock() {
        Ok(()) => Ok(()),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::dataset(
            path,
            "is being written by another simgrasp run (it holds the file's lock): wait for it to finish, or write elsewhere",
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::write(path, e)),
    }
}

/// Held while a run writes; released when dropped (or when the process ends, however it ends).
#[derive(Debug)]
pub struct WriteLock {
    _file: std::fs::File,
}

impl WriteLock {
    /// Locks the existing file or folder `path` (a folder is locked as itself: no lock file is
    /// left in it), or refuses when another run holds it.
    pub fn take(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        lock_exclusive(&file, path)?;
        Ok(Self { _file: file })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_one_file_is_refused_until_the_first_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("scene.ron");
        std::fs::write(&path, "x").unwrap();
        let first = WriteLock::take(&path).unwrap();
        assert!(
            WriteLock::take(dir.path()).is_ok(),
            "the folder is another lock"
        );
        let err = WriteLock::take(&path).unwrap_err();
        assert!(err.is_user_input());
        assert!(
            err.to_string()
                .contains("is being written by another simgrasp run"),
            "{err}"
        );
        drop(first);
        assert!(WriteLock::take(&path).is_ok());
    }
}
