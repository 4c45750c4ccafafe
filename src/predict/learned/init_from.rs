//! Starting a training run from another checkpoint's weights (`train --init-from`): a network
//! of the same kind, whose every variable is copied by name. The one difference allowed is the
//! input channels of a map network (`--modality`): a variable whose shapes differ only in
//! dimension 1, by exactly the two modalities' channel counts, is the first layer, and its
//! channels are copied by what they carry (depth to depth, colour to colour); a channel the
//! source network never saw starts at **zero**. A depth-only GG-CNN's weights therefore start an
//! RGB-D one that computes exactly what the depth network did, and the colour weights learn from
//! there (their gradient is the colour input times the upstream gradient, which is not zero).
//! The optimiser's state starts fresh; the seed still drives the folds, the augmentation and
//! dropout. The source is recorded in the checkpoint ([`InitRecord`]).

use super::checkpoint::{InitRecord, checkpoint_file, load_checkpoint};
use super::config::Modality;
use super::config::ModelConfig;
use crate::util::error::{Error, Result};
use std::path::Path;
use tch::Tensor;
use tch::nn::VarStore;

/// What each input channel of a map network carries, in order.
fn channel_names(modality: Modality) -> &'static [&'static str] {
    match modality {
        Modality::Depth => &["depth"],
        Modality::Rgbd => &["depth", "red", "green", "blue"],
    }
}

/// Copies the weights of the checkpoint in `dir` into `vs`, the variables of a `model` network
/// (see the module docs).
pub fn init_from_checkpoint(vs: &VarStore, model: &ModelConfig, dir: &Path) -> Result<InitRecord> {
    let file = checkpoint_file(dir)?;
    let saved = load_checkpoint(dir)?;
    let source = saved.meta.model;
    let refuse = |message: String| Error::invalid("init-from", message);
    if source.arch != model.arch {
        return Err(refuse(format!(
            "{} holds a {} network; this run trains a {}",
            dir.display(),
            source.arch.as_str(),
            model.arch.as_str()
        )));
    }
    let (from, to) = (
        channel_names(source.modality),
        channel_names(model.modality),
    );
    let variables = vs.variables();
    let mut names: Vec<&String> = variables.keys().collect();
    names.sort();
    let mut widened = Vec::new();
    for name in names {
        let mut var = variables[name].shallow_clone();
        let src = saved.model.get(name).ok_or_else(|| {
            refuse(format!(
                "{} has no variable `{name}`: its network is built differently ({source:?})",
                dir.display()
            ))
        })?;
        let (have, want) = (src.size(), var.size());
        let value = if have == want {
            src.to_kind(var.kind())
        } else if model.arch.is_map()
            && have.len() == want.len()
            && have.len() >= 2
            && (0..have.len()).all(|d| d == 1 || have[d] == want[d])
            && have[1] == from.len() as i64
            && want[1] == to.len() as i64
        {
            widened.push(name.clone());
            let out = Tensor::zeros(want.as_slice(), (var.kind(), tch::Device::Cpu));
            for (c, channel) in to.iter().enumerate() {
                if let Some(s) = from.iter().position(|f| f == channel) {
                    let mut slot = out.narrow(1, c as i64, 1);
                    slot.copy_(&src.narrow(1, s as i64, 1).to_kind(var.kind()));
                }
            }
            out
        } else {
            return Err(refuse(format!(
                "variable `{name}` is {have:?} in {}, {want:?} in this network: only the input channels of a map network may differ",
                dir.display()
            )));
        };
        tch::no_grad(|| var.copy_(&value.to_device(var.device())));
    }
    Ok(InitRecord {
        checkpoint: dir.display().to_string(),
        weights_hash: crate::util::fsutil::file_hash(&file)?,
        epochs_done: saved.meta.state.epochs_done,
        widened,
    })
}
