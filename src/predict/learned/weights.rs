//! Pretrained backbone weights in torchvision's layout, from a safetensors file (what
//! `safetensors.torch.save_file(torchvision.models.resnet50(weights=...).state_dict(), F)` writes).
//!
//! Every backbone parameter and batch-norm statistic must be in the file with the right shape;
//! the classifier (`fc.*`) and `num_batches_tracked` counters are ignored. Both streams of a
//! two-stream network start from the same weights.

use super::config::Arch;
use super::grasp_net::backbone_paths;
use crate::util::error::{Error, Result};
use std::collections::HashMap;
use std::path::Path;
use tch::{Tensor, nn::VarStore};

/// What a load did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoadedWeights {
    /// Tensors copied into the network (over all streams).
    pub copied: usize,
    /// Keys in the file not used (the classifier, counters).
    pub ignored: usize,
}

fn list(items: &[String]) -> String {
    let shown: Vec<&str> = items.iter().take(5).map(String::as_str).collect();
    let more = items.len().saturating_sub(5);
    if more > 0 {
        format!("{} (and {more} more)", shown.join(", "))
    } else {
        shown.join(", ")
    }
}

/// Copies torchvision-layout backbone weights from `path` into every backbone of `vs`.
pub fn load_backbone_weights(vs: &VarStore, arch: Arch, path: &Path) -> Result<LoadedWeights> {
    if !path.is_file() {
        return Err(Error::dataset(path, "no such backbone-weights file"));
    }
    let file: HashMap<String, Tensor> = Tensor::read_safetensors(path)
        .map_err(|e| Error::dataset(path, format!("not a readable safetensors file: {e}")))?
        .into_iter()
        .collect();
    let variables = vs.variables();
    let mut missing = Vec::new();
    let mut misshapen = Vec::new();
    let mut plan = Vec::new();
    let mut used = std::collections::HashSet::new();
    for prefix in backbone_paths(arch) {
        let start = format!("{prefix}.");
        let mut names: Vec<&String> = variables.keys().filter(|k| k.starts_with(&start)).collect();
        names.sort();
        for name in names {
            let key = &name[start.len()..];
            let var = &variables[name];
            match file.get(key) {
                None => missing.push(key.to_string()),
                Some(t) if t.size() != var.size() => misshapen.push(format!(
                    "{key} is {:?}, expected {:?}",
                    t.size(),
                    var.size()
                )),
                Some(t) => {
                    used.insert(key.to_string());
                    plan.push((var.shallow_clone(), t));
                }
            }
        }
    }
    missing.dedup();
    if !missing.is_empty() || !misshapen.is_empty() {
        let mut message =
            String::from("not backbone weights for this network in torchvision's layout:");
        if !missing.is_empty() {
            message += &format!(" missing keys: {}.", list(&missing));
        }
        if !misshapen.is_empty() {
            misshapen.dedup();
            message += &format!(" misshapen: {}.", list(&misshapen));
        }
        return Err(Error::dataset(path, message));
    }
    let copied = plan.len();
    tch::no_grad(|| {
        for (mut var, src) in plan {
            var.copy_(&src.to_kind(var.kind()).to_device(var.device()));
        }
    });
    Ok(LoadedWeights {
        copied,
        ignored: file.keys().filter(|k| !used.contains(*k)).count(),
    })
}
