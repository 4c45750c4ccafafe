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
    CheckpointMeta, EpochRecord, TrainState, TrainingRecord, WEIGHTS_FILE, dataset_hash,
    load_checkpoint, restore_variables, save_checkpoint,
};
use super::config::WidthLoss;
use super::config::{Arch, Augment, ModelConfig, PositiveRule};
use super::crop::{CropFrame, choose_positive, decode, encode, input_planes_from};
use super::maps::decode::{DecodeConfig, decode_maps};
use super::maps::input::reference_planes;
use super::maps::targets::target_maps;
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

impl Data<'_> {
    fn model(&self) -> &ModelConfig {
        &self.config.model
    }

    /// The input of one training item in `epoch` and its candidate targets (one, except with
    /// the `nearest` positive rule: every positive the rule may pick).
    fn training_item(
        &self,
        epoch: usize,
        position: usize,
        item: Item,
    ) -> (Vec<f32>, Vec<Vec<f32>>) {
        let sample = &self.samples[item.image];
        let mut rng = SplitMix64::new(derive(self.config.seed, epoch as u64, position as u64));
        let model = self.model();
        let (w, h) = sample.rgb.dimensions();
        if model.arch == Arch::Graspability {
            return graspability_item(sample, item.good, model, &mut rng);
        }
        let frame = CropFrame::augmented(w, h, model, &self.config.augment, &mut rng);
        if model.arch.is_map() {
            return (
                reference_planes(
                    &sample.rgb,
                    &sample.depth,
                    &frame,
                    model.modality,
                    model.depth_reference,
                ),
                vec![map_targets(&sample.positives, &frame)],
            );
        }
        let encode_local =
            |g: &Grasp5| encode(&frame.grasp_to_input(g), model.encoding, model.input_px);
        let targets = match self.config.positive {
            PositiveRule::Random => {
                let target = choose_positive(&sample.positives, &frame, &mut rng)
                    .expect("training images have positives");
                vec![encode_local(target)]
            }
            PositiveRule::Nearest => {
                let inside: Vec<&Grasp5> = sample
                    .positives
                    .iter()
                    .filter(|g| {
                        let (u, v) = frame.to_input(g.x_px, g.y_px);
                        frame.contains_input(u, v)
                    })
                    .collect();
                if inside.is_empty() {
                    sample.positives.iter().map(encode_local).collect()
                } else {
                    inside.into_iter().map(encode_local).collect()
                }
            }
        };
        let planes = input_planes_from(&sample.rgb, &sample.depth, &frame, model.depth_reference);
        (planes, targets)
    }
}

/// The target maps of `positives` (image frame) in `frame`'s input, as one [4, S, S] block.
fn map_targets(positives: &[Grasp5], frame: &CropFrame) -> Vec<f32> {
    let local: Vec<Grasp5> = positives.iter().map(|g| frame.grasp_to_input(g)).collect();
    let s = frame.input_px as usize;
    target_maps(&local, s, s).to_planes()
}

/// A map network's loss over `[N, 4, H, W]` outputs and targets (quality, cos, sin, width): the
/// sum over the four maps of each one's mean error per pixel, squared (GG-CNN) or smooth L1
/// (GR-ConvNet). With [`WidthLoss::Grasps`] the width's error is zeroed where the quality target
/// is not 1 and still divided by every pixel.
fn map_loss(output: &Tensor, y: &Tensor, arch: Arch, width_loss: WidthLoss) -> Tensor {
    let error = if arch == Arch::Grconvnet {
        output.smooth_l1_loss(y, Reduction::None, 1.0)
    } else {
        (output - y).square()
    };
    let error = match width_loss {
        WidthLoss::Everywhere => error,
        WidthLoss::Grasps => {
            // Weights per map: 1 for quality, cos and sin; the grasp mask for the width.
            let grasp = y.narrow(1, 0, 1).ge(0.5).to_kind(error.kind());
            let ones = grasp.ones_like().expand([-1, 3, -1, -1], false);
            error * Tensor::cat(&[ones, grasp], 1)
        }
    };
    // Four equal-sized maps: the sum of their means is four times the overall mean.
    error.mean(error.kind()) * 4.0
}

/// A graspability item: a crop around one positive (`good`) or negative rectangle of `sample`,
/// turned half the time, rotated by up to 5 degrees and shifted by up to 5% of its side, with its
/// label.
fn graspability_item(
    sample: &Sample,
    good: bool,
    model: &ModelConfig,
    rng: &mut SplitMix64,
) -> (Vec<f32>, Vec<Vec<f32>>) {
    let pool = if good {
        &sample.positives
    } else {
        &sample.negatives
    };
    let rect = pool[rng.below(pool.len() as u64) as usize];
    let mut frame = CropFrame::around(&rect, model);
    let flip = if rng.below(2) == 1 {
        std::f64::consts::PI
    } else {
        0.0
    };
    frame.angle_rad += flip + (rng.unit_f64() * 2.0 - 1.0) * 5f64.to_radians();
    let shift = 0.05 * frame.side_px;
    frame.centre_px.0 += (rng.unit_f64() * 2.0 - 1.0) * shift;
    frame.centre_px.1 += (rng.unit_f64() * 2.0 - 1.0) * shift;
    let planes = input_planes_from(&sample.rgb, &sample.depth, &frame, model.depth_reference);
    (planes, vec![vec![f32::from(u8::from(good))]])
}

impl Run<'_> {
    fn model(&self) -> &ModelConfig {
        &self.data.config.model
    }

    /// The loss of a batch: cross-entropy (graspability); for the map networks the sum over the
    /// four maps of each map's mean error, squared (GG-CNN) or smooth L1 (GR-ConvNet), as their
    /// references' `compute_loss`, the width's counted where [`WidthLoss`] says; else the mean
    /// squared error.
    fn loss(&self, output: &Tensor, targets: &[Vec<f32>]) -> Tensor {
        let model = self.model();
        if model.arch.is_map() {
            let flat: Vec<f32> = targets.iter().flatten().copied().collect();
            let y = Tensor::from_slice(&flat)
                .view(output.size().as_slice())
                .to_device(self.device);
            return map_loss(output, &y, model.arch, model.width_loss);
        }
        let arch = model.arch;
        if arch == Arch::Graspability {
            let labels: Vec<i64> = targets.iter().map(|t| i64::from(t[0] > 0.5)).collect();
            output.cross_entropy_for_logits(&Tensor::from_slice(&labels).to_device(self.device))
        } else {
            let flat: Vec<f32> = targets.iter().flatten().copied().collect();
            let y = Tensor::from_slice(&flat)
                .view([targets.len() as i64, -1])
                .to_device(self.device);
            output.mse_loss(&y, Reduction::Mean)
        }
    }

    /// One epoch of optimiser steps; returns the mean loss.
    fn train_epoch(
        &mut self,
        epoch: usize,
        optimizer: &mut Optimizer,
        frozen: bool,
        on_event: &mut dyn FnMut(TrainEvent<'_>),
    ) -> Result<f64> {
        let mut order: Vec<usize> = (0..self.data.train.len()).collect();
        SplitMix64::new(derive(self.data.config.seed, epoch as u64, u64::MAX)).shuffle(&mut order);
        tch::manual_seed(derive(self.data.config.seed, epoch as u64, u64::MAX - 1) as i64);
        let mut total = 0.0;
        let mut steps = 0usize;
        for chunk in order.chunks(self.data.config.batch) {
            if chunk.len() < 2 {
                continue;
            }
            let data = &self.data;
            let items: Vec<(Vec<f32>, Vec<Vec<f32>>)> = chunk
                .par_iter()
                .map(|&position| data.training_item(epoch, position, data.train[position]))
                .collect();
            let (planes, candidates): (Vec<Vec<f32>>, Vec<Vec<Vec<f32>>>) =
                items.into_iter().unzip();
            let x = stack_planes(&planes, self.model().input_px, self.device);
            let output = match (frozen, self.net.as_rect()) {
                (true, Some(net)) => {
                    let features = tch::no_grad(|| net.features_t(&x, false));
                    net.head_t(&features, true)
                }
                _ => self.net.forward_t(&x, true),
            };
            // Each image's target: its one candidate, or the one nearest this step's output.
            let targets: Vec<Vec<f32>> = if candidates.iter().all(|c| c.len() == 1) {
                candidates.into_iter().flatten().collect()
            } else {
                let now = rows(&output.detach())?;
                candidates
                    .into_iter()
                    .zip(&now)
                    .map(|(c, row)| {
                        let distance = |t: &Vec<f32>| -> f32 {
                            t.iter().zip(row).map(|(a, b)| (a - b) * (a - b)).sum()
                        };
                        c.into_iter()
                            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
                            .expect("at least one candidate")
                    })
                    .collect()
            };
            let loss = self.loss(&output, &targets);
            optimizer.zero_grad();
            loss.f_backward()?;
            optimizer.step();
            let value = loss.double_value(&[]);
            if !value.is_finite() {
                return Err(Error::invalid(
                    "lr",
                    format!(
                        "the training loss became {value} at epoch {epoch}: lower the learning rate"
                    ),
                ));
            }
            total += value;
            steps += 1;
            on_event(TrainEvent::Step { loss: value });
        }
        Ok(if steps > 0 {
            total / steps as f64
        } else {
            f64::NAN
        })
    }

    /// Runs the epochs `meta` has not done yet (stage 1, then stage 2 at the fine-tuning rate),
    /// saving a checkpoint after each; returns the final record.
    fn epochs(
        &mut self,
        mut meta: CheckpointMeta,
        optimizer: &mut Optimizer,
        on_event: &mut dyn FnMut(TrainEvent<'_>),
    ) -> Result<CheckpointMeta> {
        let config = self.data.config;
        let total = config.epochs + config.finetune_epochs;
        let steps_per_epoch = self
            .data
            .train
            .chunks(config.batch)
            .filter(|c| c.len() >= 2)
            .count();
        on_event(TrainEvent::Started {
            first_epoch: meta.state.epochs_done,
            epochs_total: total,
            steps_per_epoch,
            device: format!("{:?}", self.device),
        });
        for epoch in meta.state.epochs_done..total {
            let start = Instant::now();
            let stage: u8 = if epoch < config.epochs { 1 } else { 2 };
            if stage == 2 && epoch == config.epochs {
                meta.state.lr = config.finetune_lr;
            }
            optimizer.set_lr(meta.state.lr);
            let frozen = stage == 1 && meta.training.frozen_stage1;
            let train_loss = self.train_epoch(epoch, optimizer, frozen, on_event)?;
            let (val_loss, val_accuracy) = self.validate()?;
            let used_lr = meta.state.lr;
            if stage == 2 {
                plateau_step(&mut meta.state, val_loss.unwrap_or(train_loss));
            }
            meta.state.history.push(EpochRecord {
                epoch,
                stage,
                lr: used_lr,
                train_loss,
                val_loss,
                val_accuracy,
                wall_s: start.elapsed().as_secs_f64(),
            });
            meta.state.epochs_done = epoch + 1;
            save_checkpoint(&config.out_dir, &meta, &self.vs, &optimizer.state())?;
            on_event(TrainEvent::Epoch(
                meta.state.history.last().expect("just pushed"),
            ));
        }
        if config.slim && meta.state.epochs_done == total {
            // Also slims a checkpoint that had already finished.
            save_checkpoint(&config.out_dir, &meta, &self.vs, &[])?;
        }
        Ok(meta)
    }

    /// Validation loss and accuracy on the held-out fold.
    fn validate(&self) -> Result<(Option<f64>, Option<f64>)> {
        if self.data.val.is_empty() {
            return Ok((None, None));
        }
        let model = *self.model();
        if model.arch.is_map() {
            return self.validate_maps();
        }
        let mut cases: Vec<(usize, CropFrame, Option<bool>)> = Vec::new();
        for &i in &self.data.val {
            let sample = &self.data.samples[i];
            if model.arch == Arch::Graspability {
                for (rects, good) in [(&sample.positives, true), (&sample.negatives, false)] {
                    for r in rects {
                        cases.push((i, CropFrame::around(r, &model), Some(good)));
                    }
                }
            } else {
                let (w, h) = sample.rgb.dimensions();
                cases.push((i, CropFrame::centred(w, h, &model), None));
            }
        }
        let mut loss_sum = 0.0;
        let mut correct = 0usize;
        for chunk in cases.chunks(self.data.config.batch.max(1)) {
            let samples = &self.data.samples;
            let planes: Vec<Vec<f32>> = chunk
                .par_iter()
                .map(|(i, frame, _)| {
                    let s = &samples[*i];
                    input_planes_from(&s.rgb, &s.depth, frame, model.depth_reference)
                })
                .collect();
            let x = stack_planes(&planes, model.input_px, self.device);
            let output = tch::no_grad(|| self.net.forward_t(&x, false));
            for ((i, frame, good), row) in chunk.iter().zip(rows(&output)?) {
                let sample = &self.data.samples[*i];
                if let Some(good) = good {
                    let target = usize::from(*good);
                    let (a, b) = (f64::from(row[0]), f64::from(row[1]));
                    let m = a.max(b);
                    let log_sum = m + ((a - m).exp() + (b - m).exp()).ln();
                    loss_sum += log_sum - if target == 1 { b } else { a };
                    correct += usize::from((b > a) == *good);
                    continue;
                }
                let hit = decode(&row, model.encoding, model.input_px)
                    .map(|g| frame.grasp_to_image(&g))
                    .and_then(|g| best_match(&g, &sample.positives))
                    .is_some_and(|m| m.is_hit());
                correct += usize::from(hit);
                let best = sample
                    .positives
                    .iter()
                    .map(|p| {
                        let t = encode(&frame.grasp_to_input(p), model.encoding, model.input_px);
                        t.iter()
                            .zip(&row)
                            .map(|(a, b)| f64::from(a - b).powi(2))
                            .sum::<f64>()
                            / t.len() as f64
                    })
                    .fold(f64::INFINITY, f64::min);
                if best.is_finite() {
                    loss_sum += best;
                }
            }
        }
        let n = cases.len().max(1) as f64;
        Ok((Some(loss_sum / n), Some(correct as f64 / n)))
    }
}

impl Run<'_> {
    /// The map networks' validation: the loss on the fixed centre crop's targets and the top-1
    /// decoded rectangle's rectangle metric.
    fn validate_maps(&self) -> Result<(Option<f64>, Option<f64>)> {
        let model = *self.model();
        let samples = &self.data.samples;
        let mut loss_sum = 0.0;
        let mut correct = 0usize;
        for chunk in self.data.val.chunks(self.data.config.batch.max(1)) {
            let items: Vec<(CropFrame, Vec<f32>, Vec<f32>)> = chunk
                .par_iter()
                .map(|&i| {
                    let s = &samples[i];
                    let (w, h) = s.rgb.dimensions();
                    let frame = CropFrame::centred(w, h, &model);
                    let planes = reference_planes(
                        &s.rgb,
                        &s.depth,
                        &frame,
                        model.modality,
                        model.depth_reference,
                    );
                    (frame, planes, map_targets(&s.positives, &frame))
                })
                .collect();
            let mut frames = Vec::with_capacity(items.len());
            let mut planes = Vec::with_capacity(items.len());
            let mut targets = Vec::with_capacity(items.len());
            for (frame, p, t) in items {
                frames.push(frame);
                planes.push(p);
                targets.push(t);
            }
            let x = stack_planes(&planes, model.input_px, self.device);
            let output = tch::no_grad(|| self.net.forward_t(&x, false));
            loss_sum += self.loss(&output, &targets).double_value(&[]) * chunk.len() as f64;
            for ((&i, frame), maps) in chunk.iter().zip(&frames).zip(map_rows(&output)?) {
                // Read as the predictor reads simgrasp's own map networks.
                let reading = model.width_loss.reading();
                let hit = decode_maps(&maps, &DecodeConfig::reading(reading), 1)
                    .first()
                    .map(|m| frame.grasp_to_image(&m.grasp))
                    .and_then(|g| best_match(&g, &samples[i].positives))
                    .is_some_and(|m| m.is_hit());
                correct += usize::from(hit);
            }
        }
        let n = self.data.val.len().max(1) as f64;
        Ok((Some(loss_sum / n), Some(correct as f64 / n)))
    }
}

/// Trains (or resumes training) as `config` says; returns the final checkpoint's record.
pub fn train(
    dataset: &Dataset,
    config: &TrainConfig,
    on_event: &mut dyn FnMut(TrainEvent<'_>),
) -> Result<CheckpointMeta> {
    check_config(config)?;
    let entries = dataset.entries();
    let folds = dataset.folds(config.split, config.folds, config.seed)?;
    let device = device(config.device)?;
    let mut record = training_record(dataset, config);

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
    let (train_items, val) = split_items(&samples, &folds.fold_of, config);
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

/// Refuses settings training cannot run with, naming the option.
fn check_config(config: &TrainConfig) -> Result<()> {
    if let Some((field, want, found)) = config.model.out_of_range() {
        return Err(Error::invalid(
            field.replace('_', "-"),
            format!("must be {want}, found {found}"),
        ));
    }
    if config.model.arch.is_map() {
        if config.backbone_weights.is_some() {
            return Err(Error::invalid(
                "backbone-weights",
                "the map networks (ggcnn, grconvnet) have no ResNet backbone to load: leave it out",
            ));
        }
        if config.positive == PositiveRule::Nearest {
            return Err(Error::invalid(
                "positive",
                "the map networks train on every positive at once (their maps); `nearest` applies to the rectangle regressors",
            ));
        }
    }
    if config.folds < 2 {
        return Err(Error::invalid(
            "folds",
            "training needs at least 2 folds (one is held out)",
        ));
    }
    if config.fold >= config.folds {
        return Err(Error::invalid(
            "fold",
            format!(
                "is {} but folds count from 0 to {}",
                config.fold,
                config.folds - 1
            ),
        ));
    }
    if config.batch < 2 {
        return Err(Error::invalid(
            "batch",
            "must be at least 2 (batch norm needs two images)",
        ));
    }
    for (name, lr) in [("lr", config.lr), ("finetune-lr", config.finetune_lr)] {
        if !(lr.is_finite() && lr > 0.0) {
            return Err(Error::invalid(
                name,
                format!("must be a positive number, not {lr}"),
            ));
        }
    }
    if let Some((flag, want, found)) = config.augment.out_of_range() {
        return Err(Error::invalid(flag, format!("must be {want}, not {found}")));
    }
    if let Some((field, want, found)) = config.model.out_of_range() {
        return Err(Error::invalid(
            field,
            format!("must be {want}, not {found}"),
        ));
    }
    Ok(())
}

/// What the checkpoint records about how it was trained.
fn training_record(dataset: &Dataset, config: &TrainConfig) -> TrainingRecord {
    let entries = dataset.entries();
    let names: Vec<String> = entries.iter().map(|e| e.name.clone()).collect();
    TrainingRecord {
        dataset: dataset.root().display().to_string(),
        dataset_images: entries.len(),
        dataset_hash: dataset_hash(&names),
        split: config.split,
        folds: config.folds,
        fold: config.fold,
        seed: config.seed,
        epochs: config.epochs,
        finetune_epochs: config.finetune_epochs,
        batch: config.batch,
        lr: config.lr,
        finetune_lr: config.finetune_lr,
        momentum: if config.optimizer == OptimizerKind::Sgd {
            0.9
        } else {
            0.0
        },
        weight_decay: if config.optimizer == OptimizerKind::Sgd {
            1e-6
        } else {
            0.0
        },
        optimizer: config.optimizer,
        augment: config.augment,
        positive: config.positive,
        backbone_weights: config
            .backbone_weights
            .as_ref()
            .map(|p| p.display().to_string()),
        frozen_stage1: config.backbone_weights.is_some(),
        init_from: None,
    }
}

/// The state training starts from: the checkpoint in the output folder when there is one (same
/// run only; its weights and optimiser state restored, and the record of its first weights
/// kept), else a fresh start on another checkpoint's weights (`init_from`, recorded), on the
/// backbone weights given, or from scratch with a warning.
fn start_state(
    config: &TrainConfig,
    record: &mut TrainingRecord,
    vs: &VarStore,
    optimizer: &mut Optimizer,
    on_event: &mut dyn FnMut(TrainEvent<'_>),
) -> Result<TrainState> {
    let existing = config.out_dir.join(WEIGHTS_FILE);
    if existing.is_file() {
        let saved = load_checkpoint(&config.out_dir)?;
        check_same_run(&saved.meta, &config.model, record, &existing)?;
        restore_variables(vs, &saved.model, &existing)?;
        if saved.optimizer.is_empty() && saved.meta.state.epochs_done > 0 {
            // A --slim checkpoint: the run goes on, but not as one never stopped would.
            on_event(TrainEvent::Note(format!(
                "{} holds no optimiser state (saved with --slim): the optimiser's moments start again from zero, so this run will not match one never stopped",
                existing.display()
            )));
        }
        optimizer.load_state(&saved.optimizer);
        record.init_from = saved.meta.training.init_from;
        return Ok(saved.meta.state);
    }
    if let Some(dir) = &config.init_from {
        if config.backbone_weights.is_some() {
            return Err(Error::invalid(
                "init-from",
                "starts every layer from a checkpoint; leave --backbone-weights out",
            ));
        }
        let init = super::init_from::init_from_checkpoint(vs, &config.model, dir)?;
        on_event(TrainEvent::Note(format!(
            "starting from the weights of {} (epoch {}{})",
            init.checkpoint,
            init.epochs_done,
            if init.widened.is_empty() {
                String::new()
            } else {
                format!("; input channels mapped in {}", init.widened.join(", "))
            }
        )));
        record.init_from = Some(init);
    }
    match &config.backbone_weights {
        Some(path) => {
            load_backbone_weights(vs, config.model.arch, path)?;
        }
        None if config.model.arch.is_map() => {}
        None => on_event(TrainEvent::Warning(
            "no --backbone-weights: training from scratch (every layer trains in stage 1; the paper's accuracy needs ImageNet weights, see docs/learning.md)".into(),
        )),
    }
    Ok(TrainState {
        epochs_done: 0,
        lr: config.lr,
        best_val_loss: None,
        epochs_since_best: 0,
        history: Vec::new(),
    })
}

/// The training items (every image outside the held-out fold with positives; for graspability
/// also one negative item per image with negatives) and the held-out images.
fn split_items(
    samples: &[Sample],
    fold_of: &[usize],
    config: &TrainConfig,
) -> (Vec<Item>, Vec<usize>) {
    let mut train_items = Vec::new();
    let mut val = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        if fold_of[i] == config.fold {
            val.push(i);
            continue;
        }
        if !s.positives.is_empty() {
            train_items.push(Item {
                image: i,
                good: true,
            });
        }
        if config.model.arch == Arch::Graspability && !s.negatives.is_empty() {
            train_items.push(Item {
                image: i,
                good: false,
            });
        }
    }
    (train_items, val)
}

/// Stage 2's plateau rule: the learning rate halves after two epochs without a relative gain of
/// 1e-4 in the watched loss.
fn plateau_step(state: &mut TrainState, watched_loss: f64) {
    match state.best_val_loss {
        Some(best) if watched_loss >= best * (1.0 - 1e-4) => {
            state.epochs_since_best += 1;
            if state.epochs_since_best >= 2 {
                state.lr *= 0.5;
                state.epochs_since_best = 0;
            }
        }
        _ => {
            state.best_val_loss = Some(watched_loss);
            state.epochs_since_best = 0;
        }
    }
}

/// A folder holding a checkpoint of a different run is refused, naming the first difference.
fn check_same_run(
    saved: &CheckpointMeta,
    model: &ModelConfig,
    record: &TrainingRecord,
    path: &std::path::Path,
) -> Result<()> {
    let differ = |what: &str, a: String, b: String| {
        Error::dataset(
            path,
            format!(
                "holds a checkpoint of another run ({what} is {a} there, {b} now): choose another --out, or delete the folder to start again"
            ),
        )
    };
    if saved.model != *model {
        return Err(differ(
            "the network",
            format!("{:?}", saved.model),
            format!("{model:?}"),
        ));
    }
    let a = serde_json::to_value(&saved.training).unwrap_or_default();
    let b = serde_json::to_value(record).unwrap_or_default();
    if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
        for (key, value) in a {
            // The epoch counts may change while no stage-2 epoch has run (stage 2 then starts
            // later or sooner; nothing done so far differs), and fine-tuning may be lengthened
            // at any time. Everything else must match.
            let done = saved.state.epochs_done;
            let stage1_untouched = done <= saved.training.epochs && done <= record.epochs;
            // Where the first weights came from mattered only at the start.
            if key == "finetune_epochs"
                || key == "dataset"
                || key == "init_from"
                || (key == "epochs" && stage1_untouched)
            {
                continue;
            }
            if b.get(key) != Some(value) {
                return Err(differ(
                    key,
                    value.to_string(),
                    b.get(key)
                        .map_or_else(|| "absent".into(), ToString::to_string),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{Device, Kind};

    /// One 2 x 2 sample whose only grasp pixel is (0, 0): quality 1, cos 1, sin 0, width 0.4.
    /// The output is 0.5 in every map at every pixel.
    fn one_grasp_pixel() -> (Tensor, Tensor) {
        let y = Tensor::from_slice(&[
            1.0f32, 0.0, 0.0, 0.0, // quality
            1.0, 0.0, 0.0, 0.0, // cos
            0.0, 0.0, 0.0, 0.0, // sin
            0.4, 0.0, 0.0, 0.0, // width
        ])
        .view([1, 4, 2, 2]);
        (
            Tensor::full([1, 4, 2, 2], 0.5, (Kind::Float, Device::Cpu)),
            y,
        )
    }

    #[test]
    fn the_width_error_counts_where_the_width_loss_says() {
        let (output, y) = one_grasp_pixel();
        // Squared errors by hand. Quality: 0.25 at the grasp, 0.25 at the three others; cos the
        // same; sin 0.25 at all four; width 0.01 at the grasp, 0.25 at the three others.
        let (q, cos, sin) = (4.0 * 0.25, 4.0 * 0.25, 4.0 * 0.25);
        let everywhere = (q + cos + sin + 0.01 + 3.0 * 0.25) / 16.0 * 4.0;
        let grasps = (q + cos + sin + 0.01) / 16.0 * 4.0;
        let loss = |w| map_loss(&output, &y, Arch::Ggcnn, w).double_value(&[]);
        assert!((loss(WidthLoss::Everywhere) - everywhere).abs() < 1e-6);
        assert!((loss(WidthLoss::Grasps) - grasps).abs() < 1e-6);
        // Smooth L1 (beta 1): 0.5 x^2 for |x| < 1, so every term is half the squared one.
        let smooth = map_loss(&output, &y, Arch::Grconvnet, WidthLoss::Grasps).double_value(&[]);
        assert!((smooth - grasps / 2.0).abs() < 1e-6);
        // Everywhere is the reference's own mean loss, summed over the four maps.
        let reference = output.mse_loss(&y, Reduction::Mean).double_value(&[]) * 4.0;
        assert!((loss(WidthLoss::Everywhere) - reference).abs() < 1e-6);
    }
}
