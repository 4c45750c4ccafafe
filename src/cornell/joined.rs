//! Several Cornell-layout datasets read as one (`train --dataset A B ...`): a set that grows over
//! several synth runs, or tables of several scenarios, trained on together.
//!
//! The images keep their files and labels and are numbered again from 0 in the order given
//! (dataset by dataset, each in id order); an image's name becomes `K.NAME`, K the 0-based position
//! of its dataset, so the names stay distinct and the training record's fingerprint covers every
//! part. Object ids are kept per dataset (`K.OBJECT`): two synth runs number their objects each
//! from 0, so the same number in two datasets is not the same object. When a dataset has no
//! `z.txt`, the joined set has no object ids either (object-wise folds then fall back to contiguous
//! blocks of ids).

use super::dataset::Dataset;
use super::objects::ObjectIds;
use crate::util::error::{Error, Result};
use std::collections::BTreeMap;

impl Dataset {
    /// The datasets `parts` read as one, in the order given (see the module docs). One dataset
    /// comes back as it is.
    pub fn joined(parts: Vec<Dataset>) -> Result<Dataset> {
        if parts.len() <= 1 {
            return parts
                .into_iter()
                .next()
                .ok_or_else(|| Error::invalid("--dataset", "give at least one dataset folder"));
        }
        let mut entries = Vec::new();
        let mut by_image = BTreeMap::new();
        let mut files = Vec::new();
        let mut mapped = true;
        for (k, part) in parts.iter().enumerate() {
            let own = match &part.objects {
                ObjectIds::Mapped {
                    by_image,
                    files: own_files,
                } => {
                    files.extend(own_files.iter().cloned());
                    Some(by_image)
                }
                ObjectIds::Unknown => {
                    mapped = false;
                    None
                }
            };
            for e in &part.entries {
                let id = entries.len() as u32;
                if let Some(object) = own.and_then(|m| m.get(&e.id)) {
                    by_image.insert(id, format!("{k}.{object}"));
                }
                let mut entry = e.clone();
                entry.id = id;
                entry.name = format!("{k}.{}", e.name);
                entries.push(entry);
            }
        }
        Ok(Dataset {
            root: parts[0].root.clone(),
            parts: parts.iter().flat_map(|p| p.parts.iter().cloned()).collect(),
            entries,
            objects: if mapped {
                ObjectIds::Mapped { by_image, files }
            } else {
                ObjectIds::Unknown
            },
        })
    }
}
