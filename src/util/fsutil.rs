//! File helpers: atomic writes (a reader never sees half a file) with errors that name the path.

use crate::util::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let file_name = path
        .file_name()
        .ok_or_else(|| Error::invalid(path.display().to_string(), "not a file path"))?;
    // One temporary name per call (process and call number), so two threads writing the same
    // file cannot truncate each other's temporary file: the last rename wins, whole.
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".{}.tmp{}-{call}",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        Error::write(path, source)
    })
}

/// Writes `bytes` to a new file `path`, whole or not at all, refusing (exit 2) a file that exists,
/// even one another run made a moment ago: a temporary file, then a hard link that fails on an
/// existing name.
pub fn write_new(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(
        ".{}.new{}",
        name.unwrap_or_default(),
        std::process::id()
    ));
    let written = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    let linked = written.and_then(|()| std::fs::hard_link(&tmp, path));
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(Error::invalid(
            path.display().to_string(),
            "exists: choose another file (it is not overwritten)",
        )),
        Err(e) => Err(Error::write(path, e)),
    }
}

/// FNV-1a of the file's bytes, as 16 hex digits: a content fingerprint.
pub fn file_hash(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok(format!("{:016x}", crate::util::rng::fnv1a(bytes)))
}

/// Creates `dir` and its parents.
pub fn create_dir_all(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))
}

/// Writes an image as PNG, with an error that names the file.
pub fn write_png<P, C>(path: &Path, image: &image::ImageBuffer<P, C>) -> Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    image.save(path).map_err(|e| Error::Image {
        path: path.to_path_buf(),
        message: format!("could not write PNG: {e}"),
    })
}

/// An RGB image as PNG bytes (for pages that inline their pictures).
pub fn png_bytes(image: &image::RgbImage) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| Error::Render {
            message: format!("encoding a PNG: {e}"),
        })?;
    Ok(bytes)
}

/// `name` safe as a file stem or a path part: every character outside `[A-Za-z0-9_-]` as `_`.
pub fn safe_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Checks, before long work starts, that a file can later be written at `path`: its folder
/// exists and `path` is not a folder (so a typo does not lose a finished run's results).
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::invalid(
            path.display().to_string(),
            format!("the folder {} does not exist", dir.display()),
        ));
    }
    if path.is_dir() {
        return Err(Error::invalid(
            path.display().to_string(),
            "is a folder, not a file",
        ));
    }
    Ok(())
}

/// Checks, before long work starts, that `dir` is a folder or can be made one: neither it nor
/// the nearest of its ancestors that exists is a file (`--out FILE/x` is refused at once, not
/// after an epoch of training).
pub fn check_folder_makeable(dir: &Path) -> Result<()> {
    let mut existing = dir;
    while !existing.exists() {
        match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => existing = p,
            _ => return Ok(()),
        }
    }
    if existing.is_dir() {
        return Ok(());
    }
    let why = if existing == dir {
        "is a file, not a folder".to_string()
    } else {
        format!("cannot be made: {} is a file", existing.display())
    };
    Err(Error::invalid(dir.display().to_string(), why))
}

/// Writes `value` as pretty-printed JSON to `path`, atomically (a serialisation failure is a
/// `Serialise` error, a failed write a `Write` error: neither is the input's fault).
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::serialise(path.display().to_string(), e))?;
    write_atomic(path, text.as_bytes())
}

/// Where a file that ships with simgrasp (`relative` to the project root: a model, a gripper)
/// may be, in order: under `SIMGRASP_HOME` when it is set (the Python package sets it to the
/// data it carries, so an installed wheel never reads the checkout it was built from), the tree
/// the running binary sits in (`ROOT/target/release/simgrasp`, as in a checkout and in
/// deploy/Dockerfile's image), then the tree simgrasp was built from.
pub fn shipped_candidates(relative: &str) -> Vec<std::path::PathBuf> {
    let mut candidates = Vec::new();
    if let Some(home) = std::env::var_os("SIMGRASP_HOME") {
        candidates.push(Path::new(&home).join(relative));
        return candidates;
    }
    if let Ok(exe) = std::env::current_exe()
        && let Some(root) = exe.parent().and_then(Path::parent).and_then(Path::parent)
    {
        candidates.push(root.join(relative));
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    if !candidates.contains(&built) {
        candidates.push(built);
    }
    candidates
}
