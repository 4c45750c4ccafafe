//! The Cornell Grasp Dataset on disk: finding the images, reading and checking every label file up
//! front, and loading an image's RGB-D on demand.
//!
//! Layout: the dataset folder holds `pcdNNNNr.png` files directly (one flat folder) or in
//! subfolders (the release's `01` .. `10`), one level deep. Beside each image: `pcdNNNNcpos.txt`
//! (required), `pcdNNNNcneg.txt` (optional: missing means no negatives), and depth from
//! `pcdNNNNd.tiff` when present, else from the point cloud `pcdNNNN.txt`. Symbolic links are
//! followed. Object ids come from `z.txt` files (see [`super::objects`]).

use super::labels::read_rectangles;
use super::objects::{ObjectIds, read_object_files};
use super::pcd::read_pcd_depth;
use crate::grasp::Grasp5;
use crate::perception::depth_tiff::{depth_tiff_dimensions, read_depth_tiff};
use crate::perception::rgbd::{DepthKind, Rgbd};
use crate::util::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where an image's depth comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum DepthSource {
    /// A float32 depth TIFF (`pcdNNNNd.tiff`).
    Tiff(PathBuf),
    /// A PCD point cloud (`pcdNNNN.txt`), turned into depth when loaded.
    PointCloud(PathBuf),
    /// Neither file is there.
    Missing,
}

/// One image of the dataset, with its labels already read and checked.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The numeric id (`pcd0100` -> 100).
    pub id: u32,
    /// The file stem shared by the image's files, e.g. `pcd0100`.
    pub name: String,
    /// The colour image.
    pub rgb_path: PathBuf,
    /// Where its depth comes from.
    pub depth: DepthSource,
    /// Positive (graspable) rectangles, NaN rectangles removed.
    pub positives: Vec<Grasp5>,
    /// Negative rectangles, NaN rectangles removed.
    pub negatives: Vec<Grasp5>,
    /// Rectangles dropped from the two label files because a vertex was not finite.
    pub dropped_non_finite: usize,
    /// Rectangles dropped from the two label files because they have zero area.
    pub dropped_zero_area: usize,
    /// Image width and height, pixels (from the PNG header).
    pub size_px: (u32, u32),
}

/// Counts over the whole dataset, for the report.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct LabelCounts {
    /// Images.
    pub images: usize,
    /// Usable positive rectangles.
    pub positive: usize,
    /// Usable negative rectangles.
    pub negative: usize,
    /// Rectangles dropped for a non-finite vertex.
    pub dropped_non_finite: usize,
    /// Rectangles dropped for zero area.
    pub dropped_zero_area: usize,
    /// Images with no usable positive rectangle (they can never hit).
    pub images_without_positive: usize,
}

/// A Cornell-layout dataset, opened and checked.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub(super) root: PathBuf,
    /// The folders it was read from, as described: the root alone, or each dataset of
    /// [`Dataset::joined`], each followed by ` (first N images)` when [`Dataset::first_images`]
    /// cut it.
    pub(super) parts: Vec<String>,
    pub(super) entries: Vec<Entry>,
    pub(super) objects: ObjectIds,
}

/// The files found for one id while scanning.
#[derive(Default)]
struct Found {
    rgb: Option<PathBuf>,
    cpos: Option<PathBuf>,
    cneg: Option<PathBuf>,
    tiff: Option<PathBuf>,
    pcd: Option<PathBuf>,
}

/// Splits a Cornell file name into its id and kind (`pcd0100cpos.txt` -> (100, "cpos.txt")).
fn classify(file_name: &str) -> Option<(u32, &str)> {
    let rest = file_name.strip_prefix("pcd")?;
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    if digits < 4 {
        return None;
    }
    let id = rest[..digits].parse().ok()?;
    let kind = &rest[digits..];
    matches!(kind, "r.png" | "cpos.txt" | "cneg.txt" | "d.tiff" | ".txt").then_some((id, kind))
}

fn is_dir(path: &Path) -> bool {
    // fs::metadata follows symbolic links.
    std::fs::metadata(path).is_ok_and(|m| m.is_dir())
}

fn sorted_children(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut children: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .map(|entry| entry.map(|e| e.path()).map_err(|e| Error::io(dir, e)))
        .collect::<Result<_>>()?;
    children.sort();
    Ok(children)
}

impl Dataset {
    /// Opens the dataset at `root`: finds every image, reads and checks every label file, checks
    /// that each depth TIFF is the size of its image, and reads the object-id mapping if present.
    /// Nothing is loaded beyond headers and labels.
    pub fn open(root: &Path) -> Result<Self> {
        if !is_dir(root) {
            return Err(if root.exists() {
                Error::dataset(root, "is not a folder (expected a Cornell dataset folder)")
            } else {
                Error::dataset(root, "no such folder (expected a Cornell dataset folder)")
            });
        }
        let mut found: BTreeMap<u32, Found> = BTreeMap::new();
        let mut object_files = Vec::new();
        let mut folders = vec![root.to_path_buf()];
        for child in sorted_children(root)? {
            if is_dir(&child) {
                folders.push(child);
            }
        }
        for folder in &folders {
            for path in sorted_children(folder)? {
                let Some(file_name) = path.file_name().and_then(|n| n.to_str()) else {
                    continue;
                };
                if file_name == "z.txt" {
                    object_files.push(path.clone());
                    continue;
                }
                let Some((id, kind)) = classify(file_name) else {
                    continue;
                };
                let slot = found.entry(id).or_default();
                let place = match kind {
                    "r.png" => &mut slot.rgb,
                    "cpos.txt" => &mut slot.cpos,
                    "cneg.txt" => &mut slot.cneg,
                    "d.tiff" => &mut slot.tiff,
                    _ => &mut slot.pcd,
                };
                if let Some(first) = place {
                    return Err(Error::dataset(
                        &path,
                        format!(
                            "{} also exists: an image id may appear once",
                            first.display()
                        ),
                    ));
                }
                *place = Some(path);
            }
        }
        let mut entries = Vec::with_capacity(found.len());
        for (id, files) in found {
            entries.push(Self::check_entry(id, files)?);
        }
        if entries.is_empty() {
            return Err(Error::dataset(
                root,
                "no images found: expected pcdNNNNr.png files (with pcdNNNNcpos.txt beside them) in this folder or its subfolders 01..10",
            ));
        }
        let objects = read_object_files(&object_files)?;
        Ok(Self {
            root: root.to_path_buf(),
            parts: vec![root.display().to_string()],
            entries,
            objects,
        })
    }

    fn check_entry(id: u32, files: Found) -> Result<Entry> {
        let any = files
            .cpos
            .as_ref()
            .or(files.cneg.as_ref())
            .or(files.tiff.as_ref())
            .or(files.pcd.as_ref())
            .cloned()
            .unwrap_or_default();
        let rgb_path = files.rgb.ok_or_else(|| {
            Error::dataset(
                &any,
                format!("has no colour image pcd{id:04}r.png beside it"),
            )
        })?;
        let cpos = files.cpos.ok_or_else(|| {
            Error::dataset(
                &rgb_path,
                format!("has no positive label file pcd{id:04}cpos.txt beside it"),
            )
        })?;
        let name = rgb_path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix("r.png"))
            .unwrap_or_default()
            .to_string();
        let pos = read_rectangles(&cpos)?;
        let neg = match &files.cneg {
            Some(path) => read_rectangles(path)?,
            None => Default::default(),
        };
        let size_px = image::image_dimensions(&rgb_path).map_err(|e| Error::Image {
            path: rgb_path.clone(),
            message: format!("not a readable PNG: {e}"),
        })?;
        let depth = match (files.tiff, files.pcd) {
            (Some(tiff), _) => {
                let (dw, dh) = depth_tiff_dimensions(&tiff)?;
                if (dw, dh) != size_px {
                    return Err(Error::SizeMismatch {
                        rgb_path,
                        rgb_width: size_px.0,
                        rgb_height: size_px.1,
                        depth_path: tiff,
                        depth_width: dw,
                        depth_height: dh,
                    });
                }
                DepthSource::Tiff(tiff)
            }
            (None, Some(pcd)) => DepthSource::PointCloud(pcd),
            (None, None) => DepthSource::Missing,
        };
        Ok(Entry {
            id,
            name,
            rgb_path,
            depth,
            positives: pos.rectangles,
            negatives: neg.rectangles,
            dropped_non_finite: pos.dropped_non_finite + neg.dropped_non_finite,
            dropped_zero_area: pos.dropped_zero_area + neg.dropped_zero_area,
            size_px,
        })
    }

    /// The folder the dataset was opened from.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The folders it was read from, as given, joined by ` + ` (one folder unless
    /// [`Dataset::joined`]).
    pub fn describe(&self) -> String {
        self.parts.join(" + ")
    }

    /// The images, in id order.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The object ids, or that none were shipped.
    pub fn objects(&self) -> &ObjectIds {
        &self.objects
    }

    /// Label counts over the whole dataset.
    pub fn label_counts(&self) -> LabelCounts {
        let mut counts = LabelCounts {
            images: self.entries.len(),
            ..Default::default()
        };
        for e in &self.entries {
            counts.positive += e.positives.len();
            counts.negative += e.negatives.len();
            counts.dropped_non_finite += e.dropped_non_finite;
            counts.dropped_zero_area += e.dropped_zero_area;
            counts.images_without_positive += usize::from(e.positives.is_empty());
        }
        counts
    }

    /// The dataset's images dealt into cross-validation folds (see [`super::split`]): the one
    /// assignment training and scoring share, so a checkpoint's held-out fold is the fold scored.
    pub fn folds(&self, split: super::SplitKind, count: usize, seed: u64) -> Result<super::Folds> {
        let ids: Vec<u32> = self.entries.iter().map(|e| e.id).collect();
        super::assign_folds(&ids, &self.objects, split, count, seed)
    }

    /// Loads an image's colour only.
    pub fn load_rgb(entry: &Entry) -> Result<image::RgbImage> {
        Ok(image::open(&entry.rgb_path)
            .map_err(|e| Error::Image {
                path: entry.rgb_path.clone(),
                message: format!("not a readable PNG: {e}"),
            })?
            .to_rgb8())
    }

    /// Loads an image's colour and depth. Depth comes from the TIFF, else from the point cloud
    /// (|xyz| / 1000, holes filled); with neither, an error naming the missing files.
    pub fn load_rgbd(entry: &Entry) -> Result<Rgbd> {
        let rgb = Self::load_rgb(entry)?;
        let (width, height) = rgb.dimensions();
        let depth = match &entry.depth {
            DepthSource::Tiff(path) => {
                let depth = read_depth_tiff(path)?;
                if depth.valid_count() == 0 {
                    return Err(Error::NoDepth { path: path.clone() });
                }
                if (depth.width(), depth.height()) != (width, height) {
                    return Err(Error::SizeMismatch {
                        rgb_path: entry.rgb_path.clone(),
                        rgb_width: width,
                        rgb_height: height,
                        depth_path: path.clone(),
                        depth_width: depth.width(),
                        depth_height: depth.height(),
                    });
                }
                depth
            }
            DepthSource::PointCloud(path) => read_pcd_depth(path, width, height)?,
            DepthSource::Missing => {
                let dir = entry.rgb_path.parent().unwrap_or(Path::new("."));
                return Err(Error::dataset(
                    &entry.rgb_path,
                    format!(
                        "has no depth: neither {0}d.tiff nor the point cloud {0}.txt is in {1}",
                        entry.name,
                        dir.display()
                    ),
                ));
            }
        };
        Ok(Rgbd {
            rgb,
            depth,
            depth_kind: DepthKind::RangeFromBase,
            camera: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classify_names() {
        assert_eq!(classify("pcd0100r.png"), Some((100, "r.png")));
        assert_eq!(classify("pcd1034cpos.txt"), Some((1034, "cpos.txt")));
        assert_eq!(classify("pcd0100.txt"), Some((100, ".txt")));
        assert_eq!(classify("pcd12345d.tiff"), Some((12345, "d.tiff")));
        assert_eq!(classify("pcdb_0001.png"), None);
        assert_eq!(classify("pcd0100pred.txt"), None);
        assert_eq!(classify("pcd010r.png"), None);
        assert_eq!(classify("readme.txt"), None);
    }
}
