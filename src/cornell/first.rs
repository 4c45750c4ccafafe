//! The first images of a dataset (`train --first-images N`): the smaller sets of a learning curve.
//!
//! A synth set's image depends only on its id and the seed (docs/synth.md), so the first N images
//! of a set are the set a run of the same command with `--images N` makes: a curve over N measures
//! what more images of the same kind buy, not what a different draw of images does.

use super::dataset::Dataset;
use super::objects::ObjectIds;

impl Dataset {
    /// The first `n` images of this dataset, in id order (all of them when it has no more), with
    /// their object ids; when images were left out, its description says ` (first N images)`
    /// after its folder. Cut each folder's set before [`Dataset::joined`] (as `train` does): on a
    /// joined set the cut is of the whole, and each folder would be said to be cut.
    pub fn first_images(mut self, n: usize) -> Dataset {
        if self.entries.len() <= n {
            return self;
        }
        self.entries.truncate(n);
        if let ObjectIds::Mapped { by_image, .. } = &mut self.objects {
            let kept: std::collections::BTreeSet<u32> = self.entries.iter().map(|e| e.id).collect();
            by_image.retain(|id, _| kept.contains(id));
        }
        let images = if n == 1 { "image" } else { "images" };
        for part in &mut self.parts {
            *part = format!("{part} (first {n} {images})");
        }
        self
    }
}
