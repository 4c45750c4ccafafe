//! Predictions made by anything else, read from `PRED_DIR/**/pcdNNNNpred.txt`: the rectangle file
//! format of `cpos.txt` (4 lines of `x y` per rectangle), best first.

use crate::cornell::read_rectangles;
use crate::grasp::Grasp5;
use crate::util::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every prediction file under a folder, by image id.
#[derive(Debug, Clone, Default)]
pub struct PredictionFiles {
    by_image: BTreeMap<u32, (PathBuf, Vec<Grasp5>)>,
    /// Rectangles dropped because a vertex was not finite.
    pub dropped_non_finite: usize,
    /// Rectangles dropped because they have zero area (they could never hit).
    pub dropped_zero_area: usize,
}

fn prediction_id(file_name: &str) -> Option<u32> {
    let digits = file_name.strip_prefix("pcd")?.strip_suffix("pred.txt")?;
    (digits.len() >= 4 && digits.bytes().all(|b| b.is_ascii_digit()))
        .then(|| digits.parse().ok())
        .flatten()
}

impl PredictionFiles {
    /// Reads every `pcdNNNNpred.txt` below `dir` (any depth, links followed).
    pub fn read(dir: &Path) -> Result<Self> {
        if !std::fs::metadata(dir).is_ok_and(|m| m.is_dir()) {
            return Err(Error::dataset(
                dir,
                "no such folder (expected a folder of pcdNNNNpred.txt files)",
            ));
        }
        let mut out = Self::default();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(folder) = stack.pop() {
            let mut children: Vec<PathBuf> = std::fs::read_dir(&folder)
                .map_err(|e| Error::io(&folder, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .collect();
            children.sort();
            for path in children {
                let meta = std::fs::metadata(&path).map_err(|e| Error::io(&path, e))?;
                if meta.is_dir() {
                    stack.push(path);
                    continue;
                }
                let Some(id) = path
                    .file_name()
                    .and_then(|n| n.to_str())
                    .and_then(prediction_id)
                else {
                    continue;
                };
                let file = read_rectangles(&path)?;
                out.dropped_non_finite += file.dropped_non_finite;
                out.dropped_zero_area += file.dropped_zero_area;
                if let Some((first, _)) = out.by_image.get(&id) {
                    return Err(Error::dataset(
                        &path,
                        format!(
                            "{} holds predictions for the same image already",
                            first.display()
                        ),
                    ));
                }
                out.by_image.insert(id, (path, file.rectangles));
            }
        }
        Ok(out)
    }

    /// The predictions for an image, best first; `None` when it has no file.
    pub fn get(&self, id: u32) -> Option<&[Grasp5]> {
        self.by_image.get(&id).map(|(_, r)| r.as_slice())
    }

    /// How many prediction files were read.
    pub fn len(&self) -> usize {
        self.by_image.len()
    }

    /// True when no prediction file was found.
    pub fn is_empty(&self) -> bool {
        self.by_image.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(prediction_id("pcd0100pred.txt"), Some(100));
        assert_eq!(prediction_id("pcd100pred.txt"), None);
        assert_eq!(prediction_id("pcd0100cpos.txt"), None);
    }

    #[test]
    fn reads_nested_files_and_refuses_duplicates() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("01");
        std::fs::create_dir(&sub).unwrap();
        std::fs::write(sub.join("pcd0100pred.txt"), "1 1\n5 1\n5 3\n1 3\n").unwrap();
        std::fs::write(dir.path().join("pcd0101pred.txt"), "").unwrap();
        let files = PredictionFiles::read(dir.path()).unwrap();
        assert_eq!(files.len(), 2);
        assert_eq!(files.get(100).unwrap().len(), 1);
        assert!(files.get(101).unwrap().is_empty());
        assert!(files.get(102).is_none());
        std::fs::write(dir.path().join("pcd0100pred.txt"), "").unwrap();
        let err = PredictionFiles::read(dir.path()).unwrap_err().to_string();
        assert!(err.contains("same image"), "{err}");
    }
}
