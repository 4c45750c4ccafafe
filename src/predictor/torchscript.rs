//! Predictors from TorchScript files (feature `torch`): any network exported with
//! `torch.jit.trace`/`script` that follows simgrasp's contract runs in the closed loop and batches.
//!
//! The contract:
//! - input: one float32 tensor [1, 4, H, W]: channels R, G, B in [0, 1] and depth in metres
//!   (camera-frame Z for rendered scenes; no reading = 0), H x W the image size;
//! - output: a float tensor [N, 5] of rectangles (x_px, y_px, angle_rad, opening_px, plate_px) in
//!   the image's pixel frame, best first; or [N, 6] with a score last, sorted here by score,
//!   highest first. Rows with a non-finite number or a non-positive side are dropped; N may be 0.
//!
//! It runs on CUDA when there is a GPU (see `crate::torch`), else on the CPU.

use super::Predictor;
use crate::error::{Error, Result};
use crate::grasp::Grasp5;
use crate::rgbd::Rgbd;
use crate::torch::{DeviceRequest, device};
use std::path::Path;
use tch::{CModule, Device, Kind, Tensor};

/// A TorchScript grasp network (see the module docs).
pub struct TorchScriptPredictor {
    module: CModule,
    device: Device,
    name: String,
    fingerprint: String,
}

impl TorchScriptPredictor {
    /// Loads `path` onto the requested device.
    pub fn load(path: &Path, request: DeviceRequest) -> Result<Self> {
        if !path.is_file() {
            return Err(Error::dataset(path, "no such TorchScript file"));
        }
        let device = device(request)?;
        let module = CModule::load_on_device(path, device)
            .map_err(|e| Error::dataset(path, format!("not a loadable TorchScript module: {e}")))?;
        let stem = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let name = format!("torchscript:{stem}");
        Ok(Self {
            module,
            device,
            fingerprint: format!("{name}@{}:{device:?}", crate::fsutil::file_hash(path)?),
            name,
        })
    }

    fn error(&self, message: impl Into<String>) -> Error {
        Error::Predictor {
            predictor: self.name.clone(),
            image: String::new(),
            message: message.into(),
        }
    }
}

/// The contract's input tensor for an image.
pub fn input_tensor(rgbd: &Rgbd) -> Tensor {
    let (w, h) = (rgbd.width() as usize, rgbd.height() as usize);
    let mut data = vec![0f32; 4 * w * h];
    for (i, p) in rgbd.rgb.pixels().enumerate() {
        for c in 0..3 {
            data[c * w * h + i] = f32::from(p[c]) / 255.0;
        }
        let d = rgbd.depth.as_slice()[i];
        data[3 * w * h + i] = if d.is_finite() { d } else { 0.0 };
    }
    Tensor::from_slice(&data).reshape([1, 4, h as i64, w as i64])
}

impl Predictor for TorchScriptPredictor {
    fn name(&self) -> &str {
        &self.name
    }

    fn fingerprint(&self) -> String {
        self.fingerprint.clone()
    }

    fn predict(&self, rgbd: &Rgbd) -> Result<Vec<Grasp5>> {
        let input = input_tensor(rgbd).to_device(self.device);
        let output = tch::no_grad(|| self.module.forward_ts(&[input]))
            .map_err(|e| self.error(format!("forward failed: {e}")))?;
        let size = output.size();
        if size.len() != 2 || !(size[1] == 5 || size[1] == 6) {
            return Err(self.error(format!(
                "the output must be [N, 5] or [N, 6] rectangles, found {size:?}"
            )));
        }
        let rows = size[0] as usize;
        let values: Vec<f64> = Vec::<f64>::try_from(
            output
                .to_kind(Kind::Double)
                .to_device(Device::Cpu)
                .reshape([-1]),
        )
        .map_err(|e| self.error(format!("reading the output: {e}")))?;
        let width = size[1] as usize;
        let mut scored: Vec<(f64, Grasp5)> = (0..rows)
            .map(|r| {
                let v = &values[r * width..(r + 1) * width];
                let score = if width == 6 { v[5] } else { -(r as f64) };
                (score, Grasp5::new(v[0], v[1], v[2], v[3], v[4]))
            })
            .filter(|(s, g)| s.is_finite() && g.is_valid())
            .collect();
        // Stable: equal scores keep the network's order.
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        Ok(scored.into_iter().map(|(_, g)| g).collect())
    }
}
