//! A trained checkpoint as a [`Predictor`]: the fixed centre crop, one forward pass, the decoded
//! rectangle mapped back to the image (for a map network, its [`MAP_GRASPS`] best peaks, decoded
//! by [`super::maps::decode`]). Batched; CUDA when asked for or found (`auto`), optionally in half
//! precision: float16 on CUDA, bfloat16 on the CPU (see [`half_kind`]).

use super::checkpoint::{CheckpointMeta, checkpoint_file, load_checkpoint, restore_variables};
use super::config::Arch;
use super::crop::{CropFrame, decode, input_planes_from};
use super::maps::GraspMaps;
use super::maps::decode::{DecodeConfig, WidthReading, decode_maps};
use super::maps::input::reference_planes;
use super::network::Network;
use super::tensors::{map_rows, rows, stack_planes};
use crate::grasp::Grasp5;
use crate::perception::rgbd::Rgbd;
use crate::predict::Predictor;
use crate::util::error::{Error, Result};
use crate::util::torch::{DeviceRequest, device};
use rayon::prelude::*;
use std::path::Path;
use std::sync::Mutex;
use tch::nn::{ModuleT, VarStore};
use tch::{Device, Kind};

/// How many rectangles a map network proposes per image (its best peaks).
pub const MAP_GRASPS: usize = 10;

/// The half-precision type a device runs: float16 on CUDA; bfloat16 on the CPU, where libtorch
/// (oneDNN) computes it natively with AVX-512 BF16 or AMX and accumulates in float32. bfloat16
/// keeps float32's exponent range (no overflow where float16 would) with an 8-bit mantissa: a
/// relative rounding of 2^-9 per value. GG-CNN's network alone ran 1.4-2x faster so on 2 cores
/// (docs/results.md).
pub fn half_kind(device: Device) -> Kind {
    if device == Device::Cpu {
        Kind::BFloat16
    } else {
        Kind::Half
    }
}

/// Casts `vs`'s float variables to [`half_kind`] of its device (batch norm's step counter stays an
/// integer): what `--half` runs.
pub fn cast_to_half(vs: &mut VarStore) {
    match half_kind(vs.device()) {
        Kind::BFloat16 => vs.bfloat16(),
        _ => vs.half(),
    }
}

/// The name of a precision in reports: `fp32`, or `fp16` / `bf16` by [`half_kind`].
pub fn precision_name(device: Device, half: bool) -> &'static str {
    match (half, half_kind(device)) {
        (false, _) => "fp32",
        (true, Kind::BFloat16) => "bf16",
        (true, _) => "fp16",
    }
}

/// A grasp network loaded from a checkpoint folder.
pub struct NetPredictor {
    net: Mutex<(VarStore, Network)>,
    meta: CheckpointMeta,
    device: Device,
    half: bool,
    /// How a map network's maps are decoded (the width reading and the peaks' spacing).
    decoding: DecodeConfig,
    name: String,
    fingerprint: String,
}

impl NetPredictor {
    /// Loads the checkpoint in `dir` onto the requested device; `half` runs it in half precision
    /// ([`half_kind`]: float16 on CUDA, bfloat16 on the CPU). A map network's width is read as
    /// its training's width loss says ([`super::config::WidthLoss::reading`]), since
    /// simgrasp trained it on [`super::maps::targets`] (see [`Self::with_width_reading`]).
    pub fn load(dir: &Path, request: DeviceRequest, half: bool) -> Result<Self> {
        let file = checkpoint_file(dir)?;
        let saved = load_checkpoint(dir)?;
        if saved.meta.model.arch == Arch::Graspability {
            return Err(Error::dataset(
                dir,
                "holds a graspability classifier: it scores given rectangles and proposes none; use a multimodal or unimodal checkpoint here",
            ));
        }
        let device = device(request)?;
        let mut vs = VarStore::new(device);
        let net = Network::new(&vs.root(), saved.meta.model);
        restore_variables(&vs, &saved.model, &file)?;
        if half {
            cast_to_half(&mut vs);
        }
        let name = format!(
            "{}:{}",
            saved.meta.model.label(),
            dir.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        );
        let fingerprint = format!(
            "{name}@{}:{device:?}",
            crate::util::fsutil::file_hash(&file)?
        );
        Ok(Self {
            net: Mutex::new((vs, net)),
            decoding: DecodeConfig::reading(saved.meta.model.width_loss.reading()),
            meta: saved.meta,
            device,
            half,
            name,
            fingerprint,
        })
    }

    /// The same network with a map network's width read as `reading` says
    /// ([`WidthReading::Reference`] reproduces the reference post-processing). No effect on a
    /// rectangle regressor.
    pub fn with_width_reading(mut self, reading: WidthReading) -> Self {
        self.decoding.width_reading = reading;
        self
    }

    /// The same network with a map network's peaks at least `px` apart (the reference's 20 by
    /// default; see [`DecodeConfig::min_distance_px`]). No effect on a rectangle regressor.
    pub fn with_peak_distance(mut self, px: usize) -> Self {
        self.decoding.min_distance_px = px;
        self
    }

    /// The same network with a map network's peaks proposed only where the filtered quality exceeds
    /// `q` (the reference's 0.2 by default; see [`DecodeConfig::threshold`]).
    pub fn with_peak_threshold(mut self, q: f32) -> Self {
        self.decoding.threshold = q;
        self
    }

    /// The checkpoint's record (model, training settings, history).
    pub fn meta(&self) -> &CheckpointMeta {
        &self.meta
    }

    /// Its trainable parameters (weights and biases; not batch norm's running statistics).
    pub fn parameters(&self) -> u64 {
        self.net.lock().map_or(0, |guard| {
            guard
                .0
                .trainable_variables()
                .iter()
                .map(|t| t.numel() as u64)
                .sum()
        })
    }

    /// The device it runs on.
    pub fn device(&self) -> Device {
        self.device
    }

    /// Whether it runs in half precision ([`half_kind`] of its device).
    pub fn half(&self) -> bool {
        self.half
    }

    /// A map network's four maps for `rgbd`, with the crop they cover; `None` for a rectangle
    /// regressor.
    pub fn maps(&self, rgbd: &Rgbd) -> Result<Option<(GraspMaps, CropFrame)>> {
        let model = self.meta.model;
        if !model.arch.is_map() {
            return Ok(None);
        }
        let frame = CropFrame::centred(rgbd.width(), rgbd.height(), &model);
        let planes = reference_planes(
            &rgbd.rgb,
            &rgbd.depth,
            &frame,
            model.modality,
            model.depth_reference,
        );
        let x = stack_planes(&[planes], model.input_px, Device::Cpu);
        let maps = map_rows(&self.forward(&x)?)?;
        Ok(maps.into_iter().next().map(|m| (m, frame)))
    }

    /// The network's raw outputs (one row per image, before decoding; a map network's four maps
    /// flattened) for a [B, C, S, S] input batch (any device; moved to the network's and cast to
    /// its precision), in eval mode.
    pub fn raw_outputs(&self, x: &tch::Tensor) -> Result<Vec<Vec<f32>>> {
        let output = self.forward(x)?;
        rows(&output.flatten(1, -1))
    }

    /// The network's output tensor for an input batch, in eval mode, on the CPU.
    fn forward(&self, x: &tch::Tensor) -> Result<tch::Tensor> {
        let mut x = x.to_device(self.device);
        if self.half {
            x = x.to_kind(half_kind(self.device));
        }
        let output = {
            let guard = self.net.lock().map_err(|_| Error::Predictor {
                predictor: self.name.clone(),
                image: String::new(),
                message: "an earlier forward pass panicked".into(),
            })?;
            tch::no_grad(|| guard.1.forward_t(&x, false))
        };
        Ok(output.to_kind(Kind::Float).to_device(Device::Cpu))
    }
}

/// What a map predictor's fingerprint adds for a peak distance or threshold other than the
/// reference's (nothing for them, so fingerprints made before the settings existed stay what
/// they were).
pub(crate) fn peaks_suffix(decoding: &DecodeConfig) -> String {
    let reference = DecodeConfig::default();
    let mut suffix = String::new();
    if decoding.min_distance_px != reference.min_distance_px {
        suffix += &format!(":peaks-{}px", decoding.min_distance_px);
    }
    if decoding.threshold != reference.threshold {
        suffix += &format!(":above-{}", decoding.threshold);
    }
    suffix
}

impl Predictor for NetPredictor {
    fn name(&self) -> &str {
        &self.name
    }

    fn fingerprint(&self) -> String {
        let precision = precision_name(self.device, self.half);
        if self.meta.model.arch.is_map() {
            format!(
                "{}:width-{}{}:{precision}",
                self.fingerprint,
                self.decoding.width_reading.as_str(),
                peaks_suffix(&self.decoding)
            )
        } else {
            format!("{}:{precision}", self.fingerprint)
        }
    }

    fn predict(&self, rgbd: &Rgbd) -> Result<Vec<Grasp5>> {
        Ok(self
            .predict_batch(std::slice::from_ref(rgbd))?
            .pop()
            .unwrap_or_default())
    }

    fn batch_size(&self) -> usize {
        32
    }

    fn predict_batch(&self, images: &[Rgbd]) -> Result<Vec<Vec<Grasp5>>> {
        if images.is_empty() {
            return Ok(Vec::new());
        }
        let model = self.meta.model;
        let frames: Vec<CropFrame> = images
            .iter()
            .map(|r| CropFrame::centred(r.width(), r.height(), &model))
            .collect();
        let planes: Vec<Vec<f32>> = images
            .par_iter()
            .zip(&frames)
            .map(|(r, f)| {
                if model.arch.is_map() {
                    reference_planes(&r.rgb, &r.depth, f, model.modality, model.depth_reference)
                } else {
                    input_planes_from(&r.rgb, &r.depth, f, model.depth_reference)
                }
            })
            .collect();
        let x = stack_planes(&planes, model.input_px, Device::Cpu);
        if model.arch.is_map() {
            let maps = map_rows(&self.forward(&x)?)?;
            // Each image's maps decode on their own (the same results in any order or thread).
            return Ok(maps
                .par_iter()
                .zip(&frames)
                .map(|(m, frame)| {
                    decode_maps(m, &self.decoding, MAP_GRASPS)
                        .into_iter()
                        .map(|g| frame.grasp_to_image(&g.grasp))
                        .filter(Grasp5::is_valid)
                        .collect()
                })
                .collect());
        }
        Ok(self
            .raw_outputs(&x)?
            .iter()
            .zip(&frames)
            .map(|(row, frame)| {
                decode(row, model.encoding, model.input_px)
                    .map(|g| frame.grasp_to_image(&g))
                    .filter(Grasp5::is_valid)
                    .into_iter()
                    .collect()
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fingerprint_names_only_the_peak_settings_that_differ_from_the_reference() {
        let reference = DecodeConfig::default();
        assert_eq!(peaks_suffix(&reference), "");
        let closer = DecodeConfig {
            min_distance_px: 5,
            ..reference
        };
        assert_eq!(peaks_suffix(&closer), ":peaks-5px");
        let lower = DecodeConfig {
            threshold: 0.05,
            ..closer
        };
        assert_eq!(peaks_suffix(&lower), ":peaks-5px:above-0.05");
    }
}
