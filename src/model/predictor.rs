//! A trained checkpoint as a [`Predictor`]: the fixed centre crop, one forward pass, the decoded
//! rectangle mapped back to the image. Batched; CUDA when asked for or found (`auto`), optionally in
//! half precision there.

use super::checkpoint::{CheckpointMeta, checkpoint_file, load_checkpoint, restore_variables};
use super::config::Arch;
use super::input::{CropFrame, decode, input_planes};
use super::net::GraspNet;
use super::tensors::{rows, stack_planes};
use crate::error::{Error, Result};
use crate::grasp::Grasp5;
use crate::predictor::Predictor;
use crate::rgbd::Rgbd;
use crate::torch::{DeviceRequest, device};
use rayon::prelude::*;
use std::path::Path;
use std::sync::Mutex;
use tch::nn::{ModuleT, VarStore};
use tch::{Device, Kind};

/// A grasp network loaded from a checkpoint folder.
pub struct NetPredictor {
    net: Mutex<(VarStore, GraspNet)>,
    meta: CheckpointMeta,
    device: Device,
    half: bool,
    name: String,
    fingerprint: String,
}

impl NetPredictor {
    /// Loads the checkpoint in `dir` onto the requested device; `half` runs it in float16 (CUDA
    /// only).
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
        if half && device == Device::Cpu {
            return Err(Error::invalid(
                "half",
                "half precision runs on CUDA only (this run is on the CPU)",
            ));
        }
        let mut vs = VarStore::new(device);
        let net = GraspNet::new(&vs.root(), saved.meta.model);
        restore_variables(&vs, &saved.model, &file)?;
        if half {
            vs.half();
        }
        let name = format!(
            "{}-{}:{}",
            saved.meta.model.arch.as_str(),
            saved.meta.model.backbone.as_str(),
            dir.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        );
        let fingerprint = format!(
            "{name}@{}:{device:?}:{}",
            crate::fsutil::file_hash(&file)?,
            if half { "fp16" } else { "fp32" }
        );
        Ok(Self {
            net: Mutex::new((vs, net)),
            meta: saved.meta,
            device,
            half,
            name,
            fingerprint,
        })
    }

    /// The checkpoint's record (model, training settings, history).
    pub fn meta(&self) -> &CheckpointMeta {
        &self.meta
    }

    /// The device it runs on.
    pub fn device(&self) -> Device {
        self.device
    }

    /// Whether it runs in half precision.
    pub fn half(&self) -> bool {
        self.half
    }

    /// The network's raw outputs (one row per image, before decoding) for a [B, 4, S, S] input
    /// batch (any device; moved to the network's and cast to its precision), in eval mode.
    pub fn raw_outputs(&self, x: &tch::Tensor) -> Result<Vec<Vec<f32>>> {
        let mut x = x.to_device(self.device);
        if self.half {
            x = x.to_kind(Kind::Half);
        }
        let output = {
            let guard = self.net.lock().map_err(|_| Error::Predictor {
                predictor: self.name.clone(),
                image: String::new(),
                message: "an earlier forward pass panicked".into(),
            })?;
            tch::no_grad(|| guard.1.forward_t(&x, false))
        };
        rows(&output)
    }
}

impl Predictor for NetPredictor {
    fn name(&self) -> &str {
        &self.name
    }

    fn fingerprint(&self) -> String {
        self.fingerprint.clone()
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
            .map(|(r, f)| input_planes(&r.rgb, &r.depth, f))
            .collect();
        let x = stack_planes(&planes, model.input_px, Device::Cpu);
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
