//! The disk cache of mesh decompositions: the convex parts' point sets (see `shapes.rs`)
//! kept beside the mesh file as `NAME.EXT.decomp-KEY.bin`, so a library of hundreds of meshes
//! decomposes once, not in every process.
//!
//! **The key** (FNV-1a, 16 hex digits) covers everything the parts depend on: the mesh file's
//! bytes, the scale, the decomposition's parameters (given by the decomposition: its cell size,
//! shell depth and thinnest part), [`FORMAT`] and the parry3d version that builds the hulls; a changed mesh or
//! an upgrade makes a new key, and the old file is simply no longer read. The file also holds
//! its key, checked on reading.
//!
//! **The parts are the same bits**: the file keeps each part's centre and its points about it
//! exactly (f32), from which the hull is built as it was the first time; the mass properties come
//! from the mesh itself. A batch run from the cache gives the same results as one that
//! decomposed.
//!
//! Written atomically (a temporary file renamed), so parallel processes that decompose the same
//! mesh cannot tear it; a folder that cannot be written only costs the time (a warning says so).
//! A file that does not read back (truncated, another format) is ignored and made again.

use crate::util::error::{Error, Result};
use rapier3d::math::Vector;
use std::path::{Path, PathBuf};

/// The layout of the files (and of the decomposition's output): part of the key.
pub const FORMAT: u32 = 1;
/// The parry3d release the hulls are built with (checked against Cargo.lock by a test).
pub const PARRY_VERSION: &str = "0.31.1";
const MAGIC: &[u8; 8] = b"SGDECOMP";

/// One convex part before its hull is taken: its centre in the object frame and its points
/// about that centre (what the hull is built from, so a part rebuilt from them is the same bits).
pub type PointSet = (Vector, Vec<Vector>);

/// The cache key of the mesh at `path` scaled by `scale`, decomposed with `parameters`.
fn key(path: &Path, scale: [f64; 3], parameters: &[f64]) -> Result<u64> {
    let mut bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    for v in scale.iter().chain(parameters) {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    bytes.extend_from_slice(&FORMAT.to_le_bytes());
    bytes.extend_from_slice(PARRY_VERSION.as_bytes());
    Ok(crate::util::rng::fnv1a(bytes))
}

/// The cache file of the mesh at `path` for `key`.
pub fn cache_path(path: &Path, key: u64) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "mesh".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!("{name}.decomp-{key:016x}.bin"))
}

/// The cache file the mesh at `path` scaled by `scale` has (or would have).
pub fn cache_file(path: &Path, scale: [f64; 3], parameters: &[f64]) -> Result<PathBuf> {
    Ok(cache_path(path, key(path, scale, parameters)?))
}

/// The cached point sets of the mesh at `path`, or `None` when there is no valid cache file.
pub fn read(path: &Path, scale: [f64; 3], parameters: &[f64]) -> Result<Option<Vec<PointSet>>> {
    let key = key(path, scale, parameters)?;
    let Ok(bytes) = std::fs::read(cache_path(path, key)) else {
        return Ok(None);
    };
    Ok(decode(&bytes, key))
}

/// Writes the point sets of the mesh at `path` to its cache file, best effort.
pub fn write(path: &Path, scale: [f64; 3], parameters: &[f64], sets: &[PointSet]) {
    let result = key(path, scale, parameters).and_then(|key| {
        crate::util::fsutil::write_atomic(&cache_path(path, key), &encode(sets, key))
    });
    if let Err(e) = result {
        tracing::warn!(
            "could not keep the decomposition of {} on disk ({e}): it will be made again next time",
            path.display()
        );
    }
}

fn encode(sets: &[PointSet], key: u64) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&(sets.len() as u32).to_le_bytes());
    let push = |v: &Vector, out: &mut Vec<u8>| {
        for c in [v.x, v.y, v.z] {
            out.extend_from_slice(&c.to_le_bytes());
        }
    };
    for (centre, points) in sets {
        push(centre, &mut out);
        out.extend_from_slice(&(points.len() as u32).to_le_bytes());
        for p in points {
            push(p, &mut out);
        }
    }
    out
}

/// Reads little-endian numbers off the front of a byte slice.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, rest) = self.bytes.split_at_checked(N)?;
        self.bytes = rest;
        head.try_into().ok()
    }

    fn u32(&mut self) -> Option<u32> {
        self.take().map(u32::from_le_bytes)
    }

    fn vector(&mut self) -> Option<Vector> {
        let mut c = [0f32; 3];
        for v in &mut c {
            *v = f32::from_le_bytes(self.take()?);
        }
        Some(Vector::new(c[0], c[1], c[2]))
    }
}

fn decode(bytes: &[u8], key: u64) -> Option<Vec<PointSet>> {
    let mut r = Reader { bytes };
    if &r.take::<8>()? != MAGIC || u64::from_le_bytes(r.take()?) != key {
        return None;
    }
    let count = r.u32()? as usize;
    let mut sets = Vec::with_capacity(count.min(1 << 16));
    for _ in 0..count {
        let centre = r.vector()?;
        let n = r.u32()? as usize;
        let mut points = Vec::with_capacity(n.min(1 << 16));
        for _ in 0..n {
            points.push(r.vector()?);
        }
        sets.push((centre, points));
    }
    r.bytes.is_empty().then_some(sets)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parry_version_is_the_one_cargo_lock_builds() {
        let lock = include_str!("../../Cargo.lock");
        let at = lock
            .find("name = \"parry3d\"\nversion = \"")
            .expect("parry3d in Cargo.lock");
        let version = lock[at..].lines().nth(1).unwrap();
        assert_eq!(version, format!("version = \"{PARRY_VERSION}\""));
    }

    #[test]
    fn a_file_reads_back_to_the_same_bits_and_a_damaged_one_is_ignored() {
        let sets: Vec<PointSet> = vec![
            (
                Vector::new(0.1, -0.2, 0.3),
                vec![Vector::new(1e-3, 2e-3, -3e-3); 5],
            ),
            (
                Vector::new(0.0, 0.0, 0.0),
                vec![Vector::new(f32::MIN_POSITIVE, 0.5, 7.0)],
            ),
        ];
        let bytes = encode(&sets, 42);
        // 8 magic + 8 key + 4 count, then per part 12 + 4 + 12 per point.
        assert_eq!(bytes.len(), 20 + (16 + 5 * 12) + (16 + 12));
        let back = decode(&bytes, 42).unwrap();
        assert_eq!(back.len(), 2);
        for ((c, p), (c2, p2)) in sets.iter().zip(&back) {
            assert_eq!(
                c.to_array().map(f32::to_bits),
                c2.to_array().map(f32::to_bits)
            );
            assert_eq!(p.len(), p2.len());
        }
        assert!(decode(&bytes, 43).is_none(), "another key");
        assert!(decode(&bytes[..bytes.len() - 1], 42).is_none(), "truncated");
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(decode(&longer, 42).is_none(), "trailing bytes");
    }
}
