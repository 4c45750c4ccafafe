//! What `scripts/gpu-check` measures, without a dataset or large files: checkpoints made on the
//! spot from a seed ([`init_checkpoint`]), and a probe of one checkpoint on one device
//! ([`probe`]): its raw outputs on seeded inputs (so CPU and CUDA can be compared number by
//! number), images per second at a batch size, and optionally the time of one training step.
//!
//! The inputs are drawn from SplitMix64 on the CPU (not libtorch's generator, whose streams differ
//! between devices), so every device sees the same bits. Timings wait for the device
//! (`cudaDeviceSynchronize`) before the clock stops, after one untimed warm-up pass.

use super::checkpoint::{
    CheckpointMeta, TrainState, TrainingRecord, load_checkpoint, restore_variables, save_checkpoint,
};
use super::config::{Augment, ModelConfig, PositiveRule};
use super::network::Network;
use super::predictor::NetPredictor;
use super::sgd::Sgd;
use crate::cornell::SplitKind;
use crate::util::error::{Error, Result};
use crate::util::rng::SplitMix64;
use crate::util::torch::DeviceRequest;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;
use tch::nn::{ModuleT, VarStore};
use tch::{Device, Kind, Tensor};

/// The record of a checkpoint that was not trained here.
fn untrained_meta(model: ModelConfig, seed: u64, dataset: String) -> CheckpointMeta {
    CheckpointMeta {
        format: 1,
        model,
        training: TrainingRecord {
            dataset,
            dataset_images: 0,
            dataset_hash: String::new(),
            split: SplitKind::Image,
            folds: 0,
            fold: 0,
            seed,
            epochs: 0,
            finetune_epochs: 0,
            batch: 0,
            lr: 0.0,
            finetune_lr: 0.0,
            momentum: 0.9,
            weight_decay: 1e-6,
            optimizer: Default::default(),
            augment: Augment::default(),
            positive: PositiveRule::Random,
            backbone_weights: None,
            init_from: None,
            frozen_stage1: false,
            validation: None,
        },
        state: TrainState {
            epochs_done: 0,
            lr: 0.0,
            best_val_loss: None,
            epochs_since_best: 0,
            history: Vec::new(),
        },
    }
}

/// Writes a randomly initialised checkpoint of `model` into `dir` (libtorch seeded with `seed`:
/// the same seed gives the same weights on the same libtorch build).
pub fn init_checkpoint(dir: &Path, model: ModelConfig, seed: u64) -> Result<()> {
    refuse_existing(dir, "model init")?;
    crate::util::torch::init();
    tch::manual_seed(seed as i64);
    let vs = VarStore::new(Device::Cpu);
    let _net = Network::new(&vs.root(), model);
    let meta = untrained_meta(
        model,
        seed,
        "(none: randomly initialised by `simgrasp model init`)".into(),
    );
    save_checkpoint(dir, &meta, &vs, &[])
}

/// Refuses to write a new checkpoint into `dir` when it already holds one (its weights or its
/// record): `command` would replace trained weights with new ones.
fn refuse_existing(dir: &Path, command: &str) -> Result<()> {
    let held = [
        super::checkpoint::META_FILE,
        super::checkpoint::WEIGHTS_FILE,
    ]
    .iter()
    .map(|name| dir.join(name))
    .find(|path| path.exists());
    match held {
        Some(path) => Err(Error::invalid(
            "out",
            format!(
                "{} holds a checkpoint ({} exists): `{command}` does not replace one; give a new folder",
                dir.display(),
                path.display()
            ),
        )),
        None => Ok(()),
    }
}

/// Writes a checkpoint of a map network (`ggcnn`, `grconvnet`) holding the weights of a state
/// dict saved as safetensors, e.g. a Python model's `state_dict()` through
/// `safetensors.torch.save_file`: every variable of the network must be there under its reference
/// name (`conv1.weight`, `res1.bn1.running_mean`, ...) with its shape; other entries (batch norm's
/// `num_batches_tracked`) are ignored.
pub fn import_state_dict(dir: &Path, model: ModelConfig, file: &Path) -> Result<()> {
    if !model.arch.is_map() {
        return Err(Error::invalid(
            "arch",
            "state dicts import into the map networks (ggcnn, grconvnet), whose variables carry their reference code's names",
        ));
    }
    if let Some((field, want, found)) = model.out_of_range() {
        return Err(Error::invalid(
            field.replace('_', "-"),
            format!("must be {want}, found {found}"),
        ));
    }
    refuse_existing(dir, "model import")?;
    crate::util::torch::init();
    let vs = VarStore::new(Device::Cpu);
    let _net = Network::new(&vs.root(), model);
    if !file.is_file() {
        return Err(Error::dataset(file, "no such state-dict file"));
    }
    let saved: std::collections::HashMap<String, Tensor> = Tensor::read_safetensors(file)
        .map_err(|e| Error::dataset(file, format!("not a readable safetensors file: {e}")))?
        .into_iter()
        .collect();
    restore_variables(&vs, &saved, file)?;
    let meta = untrained_meta(model, 0, format!("(imported from {})", file.display()));
    save_checkpoint(dir, &meta, &vs, &[])
}

/// `batch` seeded input images of `channels` channels, [B, C, S, S] in [0, 1) on the CPU.
pub fn seeded_inputs(batch: usize, channels: usize, input_px: u32, seed: u64) -> Tensor {
    let s = input_px as usize;
    let mut rng = SplitMix64::new(seed);
    let values: Vec<f32> = (0..batch * channels * s * s)
        .map(|_| rng.unit_f64() as f32)
        .collect();
    Tensor::from_slice(&values).view([batch as i64, channels as i64, s as i64, s as i64])
}

/// What one probe measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeReport {
    /// The network (`multimodal-resnet50`).
    pub network: String,
    /// The device it ran on (`Cpu`, `Cuda(0)`).
    pub device: String,
    /// fp16 or fp32.
    pub precision: String,
    /// Images per forward pass.
    pub batch: usize,
    /// The raw outputs for the batch, one row per image.
    pub outputs: Vec<Vec<f32>>,
    /// Forward passes timed.
    pub repeats: usize,
    /// Images per second over the timed passes (inference mode, inputs already on the device).
    pub images_per_s: f64,
    /// Trainable parameters of the network (absent in reports written before the map networks).
    #[serde(default)]
    pub parameters: u64,
    /// One SGD step at this batch (forward, MSE backward, update; everything training), s, when
    /// asked for.
    pub train_step_s: Option<f64>,
}

impl ProbeReport {
    /// One line: the network, the device and precision, the batch, images per second and the
    /// training step's time when measured.
    pub fn summary(&self) -> String {
        let step = (self.train_step_s)
            .map_or_else(String::new, |s| format!(", one training step {s:.3} s"));
        format!(
            "{} on {} ({}), batch {}: {:.1} images/s{step}",
            self.network, self.device, self.precision, self.batch, self.images_per_s
        )
    }
}

fn synchronize(device: Device) {
    if let Device::Cuda(i) = device {
        tch::Cuda::synchronize(i as i64);
    }
}

/// The largest `--batch` a probe takes: throughput figures level off long before it, and 1,024
/// ResNet-50 inputs at 224 px are already 0.6 GB before any activation.
pub const MAX_PROBE_BATCH: usize = 1024;

/// The most timed passes a probe makes.
pub const MAX_PROBE_REPEATS: usize = 10_000;

/// Probes the checkpoint in `dir` on `request` (see the module docs). A batch or repeat count
/// beyond [`MAX_PROBE_BATCH`] or [`MAX_PROBE_REPEATS`] is refused before anything is loaded.
pub fn probe(
    dir: &Path,
    request: DeviceRequest,
    half: bool,
    batch: usize,
    seed: u64,
    repeats: usize,
    train_step: bool,
) -> Result<ProbeReport> {
    for (flag, value, limit) in [
        ("--batch", batch, MAX_PROBE_BATCH),
        ("--repeats", repeats, MAX_PROBE_REPEATS),
    ] {
        if value > limit {
            return Err(Error::invalid(
                flag,
                format!("{value} is more than a probe takes ({limit})"),
            ));
        }
    }
    let net = NetPredictor::load(dir, request, half)?;
    let model = net.meta().model;
    let x = seeded_inputs(batch.max(1), model.input_channels(), model.input_px, seed)
        .to_device(net.device());
    let outputs = net.raw_outputs(&x)?;
    synchronize(net.device());
    let start = Instant::now();
    for _ in 0..repeats.max(1) {
        net.raw_outputs(&x)?;
    }
    synchronize(net.device());
    let seconds = start.elapsed().as_secs_f64();
    let train_step_s = if train_step {
        Some(train_step_seconds(dir, net.device(), &x)?)
    } else {
        None
    };
    Ok(ProbeReport {
        network: model.label(),
        parameters: net.parameters(),
        device: format!("{:?}", net.device()),
        precision: super::predictor::precision_name(net.device(), net.half()).into(),
        batch: batch.max(1),
        outputs,
        repeats: repeats.max(1),
        images_per_s: (batch.max(1) * repeats.max(1)) as f64 / seconds,
        train_step_s,
    })
}

/// The time of one training step on `x` (after one untimed step), s.
fn train_step_seconds(dir: &Path, device: Device, x: &Tensor) -> Result<f64> {
    let saved = load_checkpoint(dir)?;
    let vs = VarStore::new(device);
    let net = Network::new(&vs.root(), saved.meta.model);
    restore_variables(&vs, &saved.model, dir)?;
    let params: Vec<(String, Tensor)> = vs
        .variables()
        .into_iter()
        .filter(|(_, t)| t.requires_grad())
        .collect();
    let mut sgd = Sgd::new(params, 1e-4, 0.9, 1e-6);
    let x = x.to_kind(Kind::Float);
    let mut step = || {
        sgd.zero_grad();
        let y = net.forward_t(&x, true);
        let loss = y.square().mean(Kind::Float);
        loss.backward();
        sgd.step();
    };
    step();
    synchronize(device);
    let start = Instant::now();
    step();
    synchronize(device);
    Ok(start.elapsed().as_secs_f64())
}
