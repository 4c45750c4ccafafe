//! Checkpoint folders: `checkpoint.safetensors` (the network's variables under `model.`, the
//! optimiser's momentum buffers under `optim.`, and the JSON below as a byte tensor `meta`) and
//! `checkpoint.json` (the same JSON, for people and scripts: model config, training settings and
//! the per-epoch history).
//!
//! The safetensors file is written to a temporary name and renamed, so a killed run leaves the
//! previous epoch's checkpoint whole; it alone is trusted on loading (the JSON beside it is a copy).

use super::config::ModelConfig;
use crate::cornell::SplitKind;
use crate::util::error::{Error, Result};
use crate::util::fsutil::{create_dir_all, write_atomic};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use tch::{Kind, Tensor, nn::VarStore};

/// The safetensors file's name in a checkpoint folder.
pub const WEIGHTS_FILE: &str = "checkpoint.safetensors";
/// The readable copy's name.
pub const META_FILE: &str = "checkpoint.json";

/// How the network was (or is being) trained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingRecord {
    /// The dataset folder, as given.
    pub dataset: String,
    /// Images in the dataset, and a hash of their names (the fold is only meaningful on it).
    pub dataset_images: usize,
    /// FNV-1a hash of the sorted image names, hex.
    pub dataset_hash: String,
    /// Image-wise or object-wise folds.
    pub split: SplitKind,
    /// Number of folds.
    pub folds: usize,
    /// The held-out (validation) fold, 0-based.
    pub fold: usize,
    /// The seed of the fold shuffle, the initialisation, the augmentation and dropout.
    pub seed: u64,
    /// Stage-1 epochs.
    pub epochs: usize,
    /// Stage-2 (fine-tuning) epochs.
    pub finetune_epochs: usize,
    /// Batch size.
    pub batch: usize,
    /// Stage-1 learning rate.
    pub lr: f64,
    /// Stage-2 starting learning rate.
    pub finetune_lr: f64,
    /// SGD momentum (0 with Adam).
    pub momentum: f64,
    /// SGD weight decay (0 with Adam).
    pub weight_decay: f64,
    /// The optimiser (absent in checkpoints written before the map networks: SGD).
    #[serde(default)]
    pub optimizer: super::optimizer::OptimizerKind,
    /// How training crops varied.
    pub augment: super::config::Augment,
    /// Which positive an image trained on in a step (absent in the first checkpoints: random).
    #[serde(default)]
    pub positive: super::config::PositiveRule,
    /// The backbone-weights file, if one was loaded.
    pub backbone_weights: Option<String>,
    /// Whether stage 1 kept the backbones frozen (only with pretrained weights).
    pub frozen_stage1: bool,
    /// The checkpoint whose weights started the run (`--init-from`), if one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_from: Option<InitRecord>,
    /// The dataset the epochs validated on, when it was not a fold of `dataset`
    /// (`train --val-dataset`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<ValidationRecord>,
}

/// A validation dataset apart from the training one (`train --val-dataset`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidationRecord {
    /// Its folder(s), as given.
    pub dataset: String,
    /// Its images.
    pub images: usize,
    /// FNV-1a hash of its image names, hex, as `dataset_hash`.
    pub hash: String,
}

/// Where a run's first weights came from (`train --init-from`, see `init_from.rs`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitRecord {
    /// The source checkpoint folder, as given.
    pub checkpoint: String,
    /// FNV-1a hash of its weights file, hex.
    pub weights_hash: String,
    /// The epochs it had trained.
    pub epochs_done: usize,
    /// The variables whose input channels were mapped (the rest were copied whole).
    pub widened: Vec<String>,
}

/// One finished epoch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpochRecord {
    /// The epoch, 0-based over both stages.
    pub epoch: usize,
    /// 1 (head) or 2 (fine-tuning).
    pub stage: u8,
    /// The learning rate used.
    pub lr: f64,
    /// Mean training loss.
    pub train_loss: f64,
    /// Validation loss, when there is a validation fold.
    pub val_loss: Option<f64>,
    /// Validation accuracy (rectangle metric, or classification for graspability).
    pub val_accuracy: Option<f64>,
    /// Wall time of the epoch, s (`seconds` in checkpoints written before 2026-12-15, still read).
    #[serde(alias = "seconds")]
    pub wall_s: f64,
}

impl EpochRecord {
    /// One line for a training log: the epoch (1-based), stage, rate, losses, accuracy and time.
    pub fn line(&self) -> String {
        let show = |v: Option<f64>, percent: bool| match v {
            Some(v) if percent => format!("{:.1}%", 100.0 * v),
            Some(v) => format!("{v:.4}"),
            None => "-".into(),
        };
        format!(
            "epoch {:>3} stage {} lr {:.2e}: train loss {:.4}, val loss {}, val accuracy {} ({:.1} s)",
            self.epoch + 1,
            self.stage,
            self.lr,
            self.train_loss,
            show(self.val_loss, false),
            show(self.val_accuracy, true),
            self.wall_s
        )
    }
}

/// Where training stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainState {
    /// Epochs finished.
    pub epochs_done: usize,
    /// The learning rate for the next epoch.
    pub lr: f64,
    /// The best stage-2 validation loss so far (for the plateau rule).
    pub best_val_loss: Option<f64>,
    /// Stage-2 epochs since it improved.
    pub epochs_since_best: usize,
    /// Every finished epoch.
    pub history: Vec<EpochRecord>,
}

/// The JSON of a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointMeta {
    /// Format version (1).
    pub format: u32,
    /// The network.
    pub model: ModelConfig,
    /// The training settings.
    pub training: TrainingRecord,
    /// The training state.
    pub state: TrainState,
}

/// A checkpoint read from disk.
pub struct Checkpoint {
    /// Its JSON.
    pub meta: CheckpointMeta,
    /// Network variables by var-store name.
    pub model: HashMap<String, Tensor>,
    /// Momentum buffers by parameter name.
    pub optimizer: HashMap<String, Tensor>,
}

/// Writes a checkpoint into `dir` (created if needed).
pub fn save_checkpoint(
    dir: &Path,
    meta: &CheckpointMeta,
    vs: &VarStore,
    optimizer: &[(String, Tensor)],
) -> Result<()> {
    create_dir_all(dir)?;
    let json = serde_json::to_string_pretty(meta)
        .map_err(|e| Error::serialise("the checkpoint's metadata", e))?;
    let mut tensors: Vec<(String, Tensor)> = vs
        .variables()
        .into_iter()
        .map(|(n, t)| (format!("model.{n}"), t.to_device(tch::Device::Cpu)))
        .collect();
    tensors.extend(
        optimizer
            .iter()
            .map(|(n, t)| (format!("optim.{n}"), t.to_device(tch::Device::Cpu))),
    );
    tensors.push(("meta".into(), Tensor::from_slice(json.as_bytes())));
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    let path = dir.join(WEIGHTS_FILE);
    let temporary = dir.join(format!(".{WEIGHTS_FILE}.partial"));
    Tensor::write_safetensors(&tensors, &temporary)?;
    std::fs::rename(&temporary, &path).map_err(|e| Error::write(&path, e))?;
    write_atomic(&dir.join(META_FILE), json.as_bytes())
}

/// Reads a checkpoint folder.
pub fn load_checkpoint(dir: &Path) -> Result<Checkpoint> {
    let path = checkpoint_file(dir)?;
    let tensors = Tensor::read_safetensors(&path)
        .map_err(|e| Error::dataset(&path, format!("not a readable checkpoint: {e}")))?;
    let mut model = HashMap::new();
    let mut optimizer = HashMap::new();
    let mut meta = None;
    for (name, tensor) in tensors {
        if name == "meta" {
            let bytes = Vec::<u8>::try_from(&tensor.to_kind(Kind::Uint8))?;
            meta = Some(parse_meta(&bytes, &path)?);
        } else if let Some(n) = name.strip_prefix("model.") {
            model.insert(n.to_string(), tensor);
        } else if let Some(n) = name.strip_prefix("optim.") {
            optimizer.insert(n.to_string(), tensor);
        }
    }
    let meta = meta
        .ok_or_else(|| Error::dataset(&path, "has no `meta` record: not a simgrasp checkpoint"))?;
    Ok(Checkpoint {
        meta,
        model,
        optimizer,
    })
}

/// A checkpoint's `meta` record (the JSON of `checkpoint.json`), checked: format 1, the model
/// settings in range. `path` names errors (the checkpoint file).
pub fn parse_meta(bytes: &[u8], path: &Path) -> Result<CheckpointMeta> {
    let meta: CheckpointMeta = serde_json::from_slice(bytes).map_err(|e| {
        Error::dataset(
            path,
            format!("its `meta` record is not a checkpoint's: {e}"),
        )
    })?;
    if meta.format != 1 {
        return Err(Error::dataset(
            path,
            format!(
                "checkpoint format {} (this simgrasp reads format 1)",
                meta.format
            ),
        ));
    }
    if let Some((field, want, found)) = meta.model.out_of_range() {
        return Err(Error::dataset(
            path,
            format!("its `meta` record's model.{field} must be {want}, found {found}"),
        ));
    }
    Ok(meta)
}

/// The checkpoint file of a folder, or an error saying what the folder lacks.
pub fn checkpoint_file(dir: &Path) -> Result<PathBuf> {
    if !dir.is_dir() {
        return Err(Error::dataset(dir, "no such checkpoint folder"));
    }
    let path = dir.join(WEIGHTS_FILE);
    if !path.is_file() {
        return Err(Error::dataset(
            dir,
            format!(
                "is not a checkpoint folder: it has no {WEIGHTS_FILE} (made by `simgrasp train`)"
            ),
        ));
    }
    Ok(path)
}

/// Copies saved variables into `vs`; every variable must be there with its shape.
pub fn restore_variables(
    vs: &VarStore,
    saved: &HashMap<String, Tensor>,
    source: &Path,
) -> Result<()> {
    let variables = vs.variables();
    let mut names: Vec<&String> = variables.keys().collect();
    names.sort();
    for name in names {
        let mut var = variables[name].shallow_clone();
        let src = saved.get(name).ok_or_else(|| {
            Error::dataset(
                source,
                format!("has no variable `{name}`: it was made for another network"),
            )
        })?;
        if src.size() != var.size() {
            return Err(Error::dataset(
                source,
                format!(
                    "variable `{name}` is {:?}, the network's is {:?}",
                    src.size(),
                    var.size()
                ),
            ));
        }
        tch::no_grad(|| var.copy_(&src.to_kind(var.kind()).to_device(var.device())));
    }
    Ok(())
}

/// The dataset fingerprint stored in a checkpoint: FNV-1a over the sorted image names.
pub fn dataset_hash(names: &[String]) -> String {
    let mut sorted: Vec<&String> = names.iter().collect();
    sorted.sort();
    let h = crate::util::rng::fnv1a(
        sorted
            .iter()
            .flat_map(|name| name.bytes().chain(std::iter::once(b'\n'))),
    );
    format!("{h:016x}")
}
