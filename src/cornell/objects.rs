//! Object ids for object-wise splits, from `z.txt`-style mapping files.
//!
//! The Cornell release ships no object ids. Where a `z.txt` is present (in the dataset folder or any
//! of its subfolders) each non-blank line is `image_id object_id [anything else]`: the image id as
//! digits (`100`, `0100`) or a file stem (`pcd0100`), the object id any token. `#` starts a comment.
//! Without a mapping, object-wise folds fall back to contiguous blocks of image ids (see
//! [`super::split`]), the approximation most published code uses, and the report says so.

use crate::util::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The object each image shows, where known.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ObjectIds {
    /// No mapping file was found.
    #[default]
    Unknown,
    /// Image id -> object id, read from these files.
    Mapped {
        /// The mapping.
        by_image: BTreeMap<u32, String>,
        /// The files it came from.
        files: Vec<PathBuf>,
    },
}

fn parse_image_id(token: &str) -> Option<u32> {
    let digits = token.strip_prefix("pcd").unwrap_or(token);
    let digits = digits.strip_suffix("r.png").unwrap_or(digits);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Parses the text of one mapping file into `by_image`; `path` names errors.
pub fn parse_object_map(
    text: &str,
    path: &Path,
    by_image: &mut BTreeMap<u32, String>,
) -> Result<()> {
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line.split_whitespace();
        let (Some(image), Some(object)) = (tokens.next(), tokens.next()) else {
            return Err(Error::parse(
                path,
                line_no,
                format!("expected `image_id object_id`, found `{line}`"),
            ));
        };
        let id = parse_image_id(image).ok_or_else(|| {
            Error::parse(
                path,
                line_no,
                format!("`{image}` is not an image id (expected digits like 0100, or pcd0100)"),
            )
        })?;
        if let Some(previous) = by_image.insert(id, object.to_string())
            && previous != object
        {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "image {id:04} is mapped to object `{previous}` already, now to `{object}`"
                ),
            ));
        }
    }
    Ok(())
}

/// Reads every mapping file; no files gives `ObjectIds::Unknown`.
pub fn read_object_files(files: &[PathBuf]) -> Result<ObjectIds> {
    if files.is_empty() {
        return Ok(ObjectIds::Unknown);
    }
    let mut by_image = BTreeMap::new();
    for path in files {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        parse_object_map(&text, path, &mut by_image)?;
    }
    Ok(ObjectIds::Mapped {
        by_image,
        files: files.to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_ids_in_either_form() {
        let mut map = BTreeMap::new();
        let text = "# image object\n0100 mug_1 extra\r\npcd0101 mug_1\n102 7\n\n";
        parse_object_map(text, Path::new("z.txt"), &mut map).unwrap();
        assert_eq!(map.len(), 3);
        assert_eq!(map[&100], "mug_1");
        assert_eq!(map[&102], "7");
    }

    #[test]
    fn conflicts_and_junk_name_the_line() {
        let mut map = BTreeMap::new();
        let err = parse_object_map("0100 a\n0100 b\n", Path::new("z.txt"), &mut map)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("z.txt:2:"), "{err}");
        let err = parse_object_map("only\n", Path::new("z.txt"), &mut BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("z.txt:1:"), "{err}");
        let err = parse_object_map("img7 3\n", Path::new("z.txt"), &mut BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert!(err.contains("not an image id"), "{err}");
    }
}
