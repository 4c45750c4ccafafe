//! The networks `cornell-eval` scores (feature `torch`): one trained per fold (`--train`), a
//! checkpoint's held-out fold (its split, folds and seed replace the run's), or one network for
//! every image (a TorchScript file, `--all-images`).

use super::run::{CornellEvalConfig, PredictionSource};
use crate::cornell::{Dataset, SplitKind};
use crate::predict::learned::{
    CheckpointMeta, LoadedModel, NetPredictor, Recipe, TrainConfig, dataset_hash, with_reading,
};
use crate::predict::{Predictor, PredictorFlags};
use crate::util::error::Result;
use std::path::PathBuf;

/// The network flags of `cornell-eval` (a `clap::Args` group it flattens; `--train` conflicts
/// with its `--predictions`).
#[derive(clap::Args, Debug, Clone)]
pub struct NetworkFlags {
    /// With a checkpoint folder: score every image, not only its held-out fold.
    #[arg(long, requires = "model")]
    pub all_images: bool,
    /// Half precision for --model or --train's networks: float16 on CUDA, bfloat16 on the CPU.
    #[arg(long)]
    pub half: bool,
    /// Cross-validate a network: train one per fold on the other folds (the --arch, --backbone,
    /// --epochs ... flags), score each on its held-out fold, and report mean +- std accuracy and fps,
    /// as the paper's Tables I and II.
    #[arg(long, conflicts_with_all = ["predictions", "model"])]
    pub train: bool,
    /// With --train: where the per-fold checkpoints go (fold-K/ each; existing ones resume).
    /// Default: out/checkpoints/ARCH-BACKBONE-SPLIT-sSEED.
    #[arg(long, value_name = "DIR", requires = "train")]
    pub checkpoints: Option<PathBuf>,
    /// The network and its recipe (with --train), and the device (always).
    #[command(flatten)]
    pub recipe: Recipe,
}

/// The networks `cornell-eval` scores: per fold (`--train`, or a checkpoint's held-out fold) or
/// one for every image (a TorchScript file, `--all-images`).
pub struct EvalNetworks {
    per_fold: Vec<Option<Box<dyn Predictor>>>,
    everything: Option<Box<dyn Predictor>>,
    label: String,
}

impl EvalNetworks {
    /// What `cornell_eval` scores: the one network, or each fold's.
    pub fn source(&self) -> PredictionSource<'_> {
        match &self.everything {
            Some(p) => PredictionSource::Predictor(p.as_ref()),
            None => PredictionSource::PerFold {
                predictors: self.per_fold.iter().map(|p| p.as_deref()).collect(),
                label: self.label.clone(),
            },
        }
    }
}

/// Loads or trains what `cornell-eval` was asked to score (`train` trains one fold's network, given
/// its settings and a label); `None` when it scores no network. A checkpoint's split, folds and
/// seed replace the flags in `config`.
pub fn eval_networks(
    request: &NetworkFlags,
    predictor: &PredictorFlags,
    dataset: &Dataset,
    config: &mut CornellEvalConfig,
    train: &mut dyn FnMut(&TrainConfig, &str) -> Result<CheckpointMeta>,
) -> Result<Option<EvalNetworks>> {
    let reading = predictor.model_flags.reading();
    if request.train {
        let recipe = &request.recipe;
        let probe = recipe.config(config.split, config.folds, 0, config.seed, PathBuf::new());
        let name = probe.model.label();
        let root = request.checkpoints.clone().unwrap_or_else(|| {
            let split = match config.split {
                SplitKind::Image => "image",
                SplitKind::Object => "object",
            };
            PathBuf::from(format!("out/checkpoints/{name}-{split}-s{}", config.seed))
        });
        let mut per_fold = Vec::new();
        for k in 0..config.folds {
            let dir = root.join(format!("fold-{k}"));
            let fold_config =
                recipe.config(config.split, config.folds, k, config.seed, dir.clone());
            train(&fold_config, &format!("fold {k}/{}", config.folds))?;
            let network = with_reading(
                NetPredictor::load(&dir, recipe.device, request.half)?,
                reading,
            );
            per_fold.push(Some(Box::new(network) as Box<dyn Predictor>));
        }
        tracing::info!("checkpoints in {}", root.display());
        return Ok(Some(EvalNetworks {
            per_fold,
            everything: None,
            label: format!("{name} (trained per fold)"),
        }));
    }
    let Some(path) = &predictor.model else {
        return Ok(None);
    };
    let device = request.recipe.device;
    if !path.is_dir() || request.all_images {
        let spec = predictor.model_flags.spec(path, device, request.half);
        return Ok(Some(EvalNetworks {
            per_fold: Vec::new(),
            everything: Some(LoadedModel::load(&spec)?.into_predictor()),
            label: String::new(),
        }));
    }
    let network = with_reading(NetPredictor::load(path, device, request.half)?, reading);
    Ok(Some(held_out_fold(network, path, dataset, config)))
}

/// A checkpoint's held-out fold: its split, folds and seed replace `config`'s; a dataset other
/// than the one it was trained on is warned of (its fold may hold training images).
fn held_out_fold(
    network: NetPredictor,
    path: &std::path::Path,
    dataset: &Dataset,
    config: &mut CornellEvalConfig,
) -> EvalNetworks {
    let t = network.meta().training.clone();
    let names: Vec<String> = dataset.entries().iter().map(|e| e.name.clone()).collect();
    if dataset_hash(&names) != t.dataset_hash {
        tracing::warn!(
            "{} is not the dataset {} was trained on ({} images there): its fold {} here may hold training images",
            dataset.root().display(),
            path.display(),
            t.dataset_images,
            t.fold
        );
    }
    tracing::info!(
        "scoring held-out fold {} of {} ({:?} split, seed {}) as recorded in the checkpoint",
        t.fold,
        t.folds,
        t.split,
        t.seed
    );
    config.split = t.split;
    config.folds = t.folds;
    config.seed = t.seed;
    let label = network.name().to_string();
    let mut per_fold: Vec<Option<Box<dyn Predictor>>> = (0..t.folds).map(|_| None).collect();
    per_fold[t.fold] = Some(Box::new(network));
    EvalNetworks {
        per_fold,
        everything: None,
        label,
    }
}
