//! K-fold cross-validation splits, image-wise and object-wise, deterministic for a seed.
//!
//! - Image-wise: the images are shuffled with the seed (SplitMix64, Fisher-Yates) and cut into K
//!   contiguous runs whose sizes differ by at most one.
//! - Object-wise with a mapping: the objects (sorted by id, then shuffled with the seed) are dealt
//!   one by one to the fold with the fewest images so far (ties: the lowest fold), so every image of
//!   an object lands in one fold and the folds stay balanced.
//! - Object-wise without a mapping: the images, in id order, are cut into K contiguous blocks
//!   (consecutive Cornell ids mostly show one object in different poses). The seed is not used.

use super::objects::ObjectIds;
use crate::util::error::{Error, Result};
use crate::util::rng::SplitMix64;
use std::collections::BTreeMap;

/// How images are grouped into folds.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum SplitKind {
    /// Images shuffled into folds (seeded): the same object may appear in training and test.
    Image,
    /// All images of an object in one fold (object ids from z.txt; without it, contiguous id
    /// blocks): tests generalisation to unseen objects.
    Object,
}

/// How object-wise folds were grouped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectGrouping {
    /// Not an object-wise split.
    NotApplicable,
    /// From a `z.txt` mapping.
    Mapping,
    /// No mapping: contiguous blocks of image ids.
    ContiguousIds,
}

/// Which fold each image is in.
#[derive(Debug, Clone, PartialEq)]
pub struct Folds {
    /// The fold (0-based) of each image, parallel to the ids given.
    pub fold_of: Vec<usize>,
    /// Number of folds.
    pub count: usize,
    /// How object groups were formed.
    pub grouping: ObjectGrouping,
}

impl Folds {
    /// Indices of the images in fold `k`.
    pub fn members(&self, k: usize) -> Vec<usize> {
        (0..self.fold_of.len())
            .filter(|&i| self.fold_of[i] == k)
            .collect()
    }
}

/// Assigns each image (by id, in the order given) to one of `folds` test folds.
pub fn assign_folds(
    ids: &[u32],
    objects: &ObjectIds,
    kind: SplitKind,
    folds: usize,
    seed: u64,
) -> Result<Folds> {
    if folds == 0 {
        return Err(Error::invalid("folds", "must be at least 1"));
    }
    let n = ids.len();
    let mut fold_of = vec![0usize; n];
    let grouping = match (kind, objects) {
        (SplitKind::Image, _) => {
            let mut order: Vec<usize> = (0..n).collect();
            SplitMix64::new(seed).shuffle(&mut order);
            for (position, &image) in order.iter().enumerate() {
                fold_of[image] = position * folds / n.max(1);
            }
            ObjectGrouping::NotApplicable
        }
        (SplitKind::Object, ObjectIds::Mapped { by_image, files }) => {
            let mut members: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
            for (i, id) in ids.iter().enumerate() {
                let object = by_image.get(id).ok_or_else(|| {
                    let names: Vec<String> =
                        files.iter().map(|f| f.display().to_string()).collect();
                    Error::dataset(
                        files.first().cloned().unwrap_or_default(),
                        format!(
                            "image pcd{id:04} has no object id in {}: an object-wise split needs one for every image",
                            names.join(", ")
                        ),
                    )
                })?;
                members.entry(object.as_str()).or_default().push(i);
            }
            let mut groups: Vec<Vec<usize>> = members.into_values().collect();
            SplitMix64::new(seed).shuffle(&mut groups);
            let mut sizes = vec![0usize; folds];
            for group in groups {
                let (k, _) = sizes
                    .iter()
                    .enumerate()
                    .min_by_key(|&(k, &size)| (size, k))
                    .expect("folds >= 1");
                sizes[k] += group.len();
                for i in group {
                    fold_of[i] = k;
                }
            }
            ObjectGrouping::Mapping
        }
        (SplitKind::Object, ObjectIds::Unknown) => {
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by_key(|&i| ids[i]);
            for (position, &image) in order.iter().enumerate() {
                fold_of[image] = position * folds / n.max(1);
            }
            ObjectGrouping::ContiguousIds
        }
    };
    Ok(Folds {
        fold_of,
        count: folds,
        grouping,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn ids(n: u32) -> Vec<u32> {
        (100..100 + n).collect()
    }

    #[test]
    fn image_split_is_a_balanced_partition_and_seeded() {
        let ids = ids(23);
        let a = assign_folds(&ids, &ObjectIds::Unknown, SplitKind::Image, 5, 9).unwrap();
        let b = assign_folds(&ids, &ObjectIds::Unknown, SplitKind::Image, 5, 9).unwrap();
        let c = assign_folds(&ids, &ObjectIds::Unknown, SplitKind::Image, 5, 10).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.fold_of, c.fold_of);
        let sizes: Vec<usize> = (0..5).map(|k| a.members(k).len()).collect();
        assert_eq!(sizes.iter().sum::<usize>(), 23);
        assert!(sizes.iter().all(|&s| s == 4 || s == 5), "{sizes:?}");
    }

    #[test]
    fn object_split_keeps_objects_together() {
        let ids = ids(30);
        let by_image = ids
            .iter()
            .map(|&id| (id, format!("obj{}", (id - 100) / 3)))
            .collect();
        let objects = ObjectIds::Mapped {
            by_image,
            files: vec![PathBuf::from("z.txt")],
        };
        let folds = assign_folds(&ids, &objects, SplitKind::Object, 5, 1).unwrap();
        assert_eq!(folds.grouping, ObjectGrouping::Mapping);
        for chunk in folds.fold_of.chunks(3) {
            assert!(chunk.iter().all(|&f| f == chunk[0]), "{:?}", folds.fold_of);
        }
        let sizes: Vec<usize> = (0..5).map(|k| folds.members(k).len()).collect();
        assert_eq!(sizes, vec![6; 5]);
    }

    #[test]
    fn object_split_needs_every_image_mapped() {
        let objects = ObjectIds::Mapped {
            by_image: [(100, "a".to_string())].into(),
            files: vec![PathBuf::from("z.txt")],
        };
        let err = assign_folds(&[100, 101], &objects, SplitKind::Object, 2, 0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("pcd0101") && err.contains("z.txt"), "{err}");
    }

    #[test]
    fn object_split_without_mapping_uses_contiguous_blocks() {
        let ids = [105, 100, 101, 104, 102, 103];
        let folds = assign_folds(&ids, &ObjectIds::Unknown, SplitKind::Object, 3, 0).unwrap();
        assert_eq!(folds.grouping, ObjectGrouping::ContiguousIds);
        assert_eq!(folds.fold_of, vec![2, 0, 0, 2, 1, 1]);
    }

    #[test]
    fn more_folds_than_images_leaves_empty_folds() {
        let folds = assign_folds(&[1, 2], &ObjectIds::Unknown, SplitKind::Image, 5, 0).unwrap();
        let nonempty = (0..5).filter(|&k| !folds.members(k).is_empty()).count();
        assert_eq!(nonempty, 2);
        assert!(assign_folds(&[1], &ObjectIds::Unknown, SplitKind::Image, 0, 0).is_err());
    }
}
