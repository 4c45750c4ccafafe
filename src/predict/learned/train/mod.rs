//! `simgrasp train`: the paper's two-stage recipe on a Cornell-layout dataset, one fold held out.
//!
//! - **Stage 1** (`epochs`): with pretrained backbone weights, the backbones are frozen (batch
//!   norm in inference mode, no gradients) and only the head trains; without them there is nothing
//!   pretrained to protect, so everything trains (the run says so). SGD, momentum 0.9, weight
//!   decay 1e-6, batch 32, MSE loss (cross-entropy for graspability).
//! - **Stage 2** (`finetune_epochs`): everything trains, starting at `finetune_lr` (default a
//!   tenth of stage 1's); the rate halves when the validation loss (the training loss when there
//!   is no validation fold) has not improved for 2 epochs.
//! - Each epoch shuffles the training images; each image gets a fresh random crop and one
//!   positive (see [`super::crop`]); a last batch of one image is skipped (batch norm needs two).
//!   Graspability trains on one positive and one negative patch per image per epoch.
//! - After every epoch: the validation loss and accuracy on the held-out fold (top-1 rectangle
//!   metric on the fixed centre crop; for graspability, patch classification accuracy over every
//!   labelled rectangle), then the checkpoint (see [`super::checkpoint`]). A run started again on
//!   the same folder resumes after the last saved epoch and ends bit-identical to one never
//!   stopped (same machine and thread count).
//! - Randomness: the fold shuffle, initialisation, augmentation and dropout all derive from the
//!   seed, per epoch and per image, so the data a step sees does not depend on the thread count.

use super::checkpoint::{
    CheckpointMeta, EpochRecord, TrainState, TrainingRecord, ValidationRecord, WEIGHTS_FILE,
    dataset_hash, load_checkpoint, restore_variables, save_checkpoint,
};
use super::config::{Arch, Augment, ModelConfig, PositiveRule};
use super::config::{QualityLoss, WidthLoss};
use super::crop::{CropFrame, choose_positive, decode, encode, input_planes_from};
use super::maps::decode::{DecodeConfig, decode_maps};
use super::maps::input::reference_planes;
use super::maps::targets::{target_maps, tried_mask};
use super::network::Network;
use super::optimizer::{Optimizer, OptimizerKind};
use super::tensors::{map_rows, rows, stack_planes};
use super::weights::load_backbone_weights;
use crate::cornell::{Dataset, SplitKind};
use crate::grasp::{Grasp5, best_match};
use crate::perception::rgbd::DepthImage;
use crate::util::error::{Error, Result};
use crate::util::rng::SplitMix64;
use crate::util::torch::{DeviceRequest, device};
use image::RgbImage;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;
use tch::nn::{ModuleT, VarStore};
use tch::{Device, Reduction, Tensor};

mod epochs;
mod items;
mod setup;
mod validate_maps;

use items::map_targets;
use setup::{
    check_config, plateau_step, split_items, start_state, training_record, validation_record,
};

/// Settings of a training run.
#[derive(Debug, Clone)]
pub struct TrainConfig {
    /// The network.
    pub model: ModelConfig,
    /// Image-wise or object-wise folds.
    pub split: SplitKind,
    /// Number of folds (at least 2).
    pub folds: usize,
    /// The held-out fold, 0-based.
    pub fold: usize,
    /// Stage-1 epochs.
    pub epochs: usize,
    /// Stage-2 epochs.
    pub finetune_epochs: usize,
    /// Batch size.
    pub batch: usize,
    /// Stage-1 learning rate.
    pub lr: f64,
    /// Stage-2 starting learning rate.
    pub finetune_lr: f64,
    /// The seed of everything random.
    pub seed: u64,
    /// Where to train.
    pub device: DeviceRequest,
    /// How training crops vary.
    pub augment: Augment,
    /// Which positive an image trains on in a step.
    pub positive: PositiveRule,
    /// The optimiser (SGD for the regressors and the classifier, Adam for the map networks).
    pub optimizer: OptimizerKind,
    /// Leave the optimiser's momentum out of the final checkpoint (half the size; training it
    /// further then restarts the momentum from zero).
    pub slim: bool,
    /// Pretrained backbone weights (torchvision layout, safetensors).
    pub backbone_weights: Option<PathBuf>,
    /// A checkpoint folder whose weights start a fresh run (see [`super::init_from`]); ignored
    /// when the run resumes.
    pub init_from: Option<PathBuf>,
    /// The checkpoint folder.
    pub out_dir: PathBuf,
}

impl TrainConfig {
    /// The paper's recipe for a network: stage-1 rate and epochs by architecture, 20 fine-tuning
    /// epochs at a tenth of the rate, batch 32, image-wise 5 folds, fold 0, seed 0, CPU or CUDA.
    pub fn paper(model: ModelConfig, out_dir: PathBuf) -> Self {
        let (lr, epochs) = model.arch.paper_stage1();
        Self {
            model,
            split: SplitKind::Image,
            folds: 5,
            fold: 0,
            epochs,
            finetune_epochs: 20,
            batch: 32,
            lr,
            finetune_lr: lr / 10.0,
            seed: 0,
            device: DeviceRequest::Auto,
            augment: Augment::default(),
            positive: PositiveRule::Random,
            optimizer: if model.arch.is_map() {
                OptimizerKind::Adam
            } else {
                OptimizerKind::Sgd
            },
            slim: false,
            backbone_weights: None,
            init_from: None,
            out_dir,
        }
    }
}

/// What training reports as it goes.
#[derive(Debug)]
pub enum TrainEvent<'a> {
    /// Something the user should know (training from scratch, no validation fold, ...).
    Warning(String),
    /// Something worth a line in the log (where the first weights came from).
    Note(String),
    /// Training starts (or resumes) at `first_epoch` of `epochs_total`.
    Started {
        /// The first epoch to run.
        first_epoch: usize,
        /// Epochs over both stages.
        epochs_total: usize,
        /// Optimiser steps per epoch.
        steps_per_epoch: usize,
        /// The device used.
        device: String,
    },
    /// One optimiser step finished.
    Step {
        /// Its loss.
        loss: f64,
    },
    /// One epoch finished and was saved.
    Epoch(&'a EpochRecord),
}

/// One image held in memory for training.
struct Sample {
    rgb: RgbImage,
    depth: DepthImage,
    positives: Vec<Grasp5>,
    negatives: Vec<Grasp5>,
}

/// A seed for one (epoch, item) pair.
fn derive(seed: u64, epoch: u64, item: u64) -> u64 {
    crate::util::rng::derive_seed(seed, &[0, epoch.wrapping_add(1), item.wrapping_add(1)])
}

/// What one training item is: an image (and, for graspability, a label).
#[derive(Clone, Copy)]
struct Item {
    image: usize,
    good: bool,
}

/// The images and how they are used: shared by the threads that build a batch.
struct Data<'a> {
    config: &'a TrainConfig,
    samples: Vec<Sample>,
    train: Vec<Item>,
    val: Vec<usize>,
}

struct Run<'a> {
    data: Data<'a>,
    device: Device,
    net: Network,
    vs: VarStore,
}

/// Trains (or resumes training) as `config` says; returns the final checkpoint's record.
pub fn train(
    dataset: &Dataset,
    config: &TrainConfig,
    on_event: &mut dyn FnMut(TrainEvent<'_>),
) -> Result<CheckpointMeta> {
    check_config(config)?;
    let folds = dataset.folds(config.split, config.folds, config.seed)?;
    let record = training_record(dataset, config);
    train_on(dataset, &folds.fold_of, config, record, on_event)
}

/// Trains on all of `dataset` and validates on all of `validation` (held-out objects, say),
/// instead of holding a fold out: the epochs' validation figures are `validation`'s. The config's
/// `split`, `folds` and `fold` are not used; the record keeps image-wise, 2 and 1 (fold 1 being
/// the validation dataset) and names the validation dataset, so a resumed run must give the same.
pub fn train_validated(
    dataset: &Dataset,
    validation: &Dataset,
    config: &TrainConfig,
    on_event: &mut dyn FnMut(TrainEvent<'_>),
) -> Result<CheckpointMeta> {
    let config = TrainConfig {
        split: SplitKind::Image,
        folds: 2,
        fold: 1,
        ..config.clone()
    };
    check_config(&config)?;
    let mut record = training_record(dataset, &config);
    record.validation = Some(validation_record(validation));
    let both = Dataset::joined(vec![dataset.clone(), validation.clone()])?;
    let fold_of: Vec<usize> = (0..both.entries().len())
        .map(|i| usize::from(i >= dataset.entries().len()))
        .collect();
    train_on(&both, &fold_of, &config, record, on_event)
}

/// Trains with `fold_of[i] == config.fold` marking the validation images.
fn train_on(
    dataset: &Dataset,
    fold_of: &[usize],
    config: &TrainConfig,
    mut record: TrainingRecord,
    on_event: &mut dyn FnMut(TrainEvent<'_>),
) -> Result<CheckpointMeta> {
    let entries = dataset.entries();
    let device = device(config.device)?;

    tch::manual_seed(config.seed as i64);
    let vs = VarStore::new(device);
    let net = Network::new(&vs.root(), config.model);
    let params: Vec<(String, Tensor)> = vs
        .variables()
        .into_iter()
        .filter(|(_, t)| t.requires_grad())
        .collect();
    let mut optimizer = Optimizer::new(
        config.optimizer,
        params,
        config.lr,
        record.momentum,
        record.weight_decay,
    );
    let state = start_state(config, &mut record, &vs, &mut optimizer, on_event)?;

    // Everything stays in memory: 7 bytes a pixel (the full Cornell set is about 1.9 GB).
    let samples: Vec<Sample> = entries
        .par_iter()
        .map(|e| {
            let rgbd = Dataset::load_rgbd(e)?;
            Ok(Sample {
                rgb: rgbd.rgb,
                depth: rgbd.depth,
                positives: e.positives.clone(),
                negatives: e.negatives.clone(),
            })
        })
        .collect::<Result<_>>()?;
    let (train_items, val) = split_items(&samples, fold_of, config);
    if train_items.len() < 2 {
        return Err(Error::dataset(
            dataset.root(),
            format!(
                "has {} usable training item(s) outside fold {}: training needs at least 2",
                train_items.len(),
                config.fold
            ),
        ));
    }
    if val.is_empty() {
        on_event(TrainEvent::Warning(format!(
            "fold {} has no images: no validation (the plateau rule uses the training loss)",
            config.fold
        )));
    }
    let mut run = Run {
        data: Data {
            config,
            samples,
            train: train_items,
            val,
        },
        device,
        net,
        vs,
    };
    let meta = CheckpointMeta {
        format: 1,
        model: config.model,
        training: record,
        state,
    };
    run.epochs(meta, &mut optimizer, on_event)
}
