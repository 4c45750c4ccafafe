//! What a map network is fed: the reference code's input, which simgrasp's own GG-CNN and
//! GR-ConvNet take too (so a Python state dict maps onto them unchanged), and the presets that
//! select it for a TorchScript file (`--input-preset`).
//!
//! - **Crop.** A square centred on the image. The reference takes `output_size` image pixels
//!   without resizing: 300 for GG-CNN (dougsm/ggcnn `utils/data/cornell_data.py`
//!   `CornellDataset.get_depth` / `get_rgb`, and `utils/data/camera_data.py`), 224 for GR-ConvNet
//!   (skumra/robotic-grasping `utils/data/camera_data.py` `CameraData`, `output_size=224`). The
//!   reference centres its Cornell crops on the labelled grasps, which looks at ground truth;
//!   simgrasp always uses the image centre.
//! - **Depth** (metres: Cornell's `d.tiff` is |xyz| / 1000, rendered depth is camera Z):
//!   `clip(d - mean(d), -1, 1)` over the crop (`DepthImage.normalise` in
//!   `utils/dataset_processing/image.py` of both repositories). The reference inpaints missing
//!   readings first (OpenCV `inpaint`); here a pixel without a reading (NaN or not positive) takes
//!   the crop's mean, i.e. 0.
//! - **Depth relative to the support** ([`DepthReference::Support`], simgrasp's own networks only,
//!   chosen when training and kept in the checkpoint): depth minus the surface the objects stand on,
//!   fitted to the crop ([`super::support`]), instead of minus the mean, then clipped the same way;
//!   a pixel without a reading is 0 (the table's level). It makes depth mean height over the table
//!   whatever the depth's definition and the camera's pose.
//! - **RGB**: `rgb / 255 - mean` with one mean over the crop's three channels (`Image.normalise`).
//! - **Channel order**: depth first, then R, G, B (`np.concatenate((depth, rgb), 0)` in
//!   `GraspDatasetBase.__getitem__` and `CameraData.get_data`); depth alone for the original GG-CNN.

use crate::perception::rgbd::DepthImage;
use crate::predict::learned::config::{DepthReference, Modality};
use crate::predict::learned::crop::CropFrame;
use image::RgbImage;
use serde::{Deserialize, Serialize};

/// How a TorchScript file's input is made (`--input-preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum InputPreset {
    /// simgrasp's contract: the whole image, [1, 4, H, W], R, G, B in [0, 1] then depth in metres
    /// (0 = no reading).
    #[default]
    Simgrasp,
    /// GR-ConvNet's: the 224 x 224 centre crop, depth then RGB, normalised as the module docs say.
    Grconvnet,
    /// GG-CNN's: the 300 x 300 centre crop, depth only by default, normalised the same way.
    Ggcnn,
}

impl InputPreset {
    /// The crop's side in image pixels (and the input's), or `None` for the whole image.
    pub fn crop_px(self) -> Option<u32> {
        match self {
            InputPreset::Simgrasp => None,
            InputPreset::Grconvnet => Some(224),
            InputPreset::Ggcnn => Some(300),
        }
    }

    /// The channels the reference network takes unless told otherwise.
    pub fn default_modality(self) -> Modality {
        match self {
            InputPreset::Ggcnn => Modality::Depth,
            InputPreset::Simgrasp | InputPreset::Grconvnet => Modality::Rgbd,
        }
    }

    /// The name used on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            InputPreset::Simgrasp => "simgrasp",
            InputPreset::Grconvnet => "grconvnet",
            InputPreset::Ggcnn => "ggcnn",
        }
    }
}

/// The reference crop: `side_px` image pixels centred on the image, not resized.
pub fn centre_crop(width: u32, height: u32, side_px: u32) -> CropFrame {
    CropFrame {
        centre_px: (
            (f64::from(width) - 1.0) / 2.0,
            (f64::from(height) - 1.0) / 2.0,
        ),
        side_px: f64::from(side_px),
        angle_rad: 0.0,
        input_px: side_px,
    }
}

/// The input of a map network for one image and crop: `modality.channels()` planes of S x S
/// floats, channel-major (see the module docs), depth measured from `reference`. Pixels outside
/// the image have no reading and are black.
pub fn reference_planes(
    rgb: &RgbImage,
    depth: &DepthImage,
    frame: &CropFrame,
    modality: Modality,
    reference: DepthReference,
) -> Vec<f32> {
    let s = frame.input_px as usize;
    let plane = s * s;
    let (w, h) = (i64::from(depth.width()), i64::from(depth.height()));
    let mut raw = vec![f32::NAN; plane];
    let mut colour = if modality == Modality::Rgbd {
        vec![0f32; 3 * plane]
    } else {
        Vec::new()
    };
    for v in 0..s {
        for u in 0..s {
            let (x, y) = frame.to_image(u as f64, v as f64);
            let (xi, yi) = (x.round() as i64, y.round() as i64);
            let i = v * s + u;
            if xi >= 0 && yi >= 0 && xi < w && yi < h {
                raw[i] = depth.get(xi as u32, yi as u32);
            }
            if modality == Modality::Rgbd {
                for c in 0..3 {
                    colour[c * plane + i] = crate::predict::learned::crop::bilinear(rgb, x, y, c);
                }
            }
        }
    }
    let valid = |d: f32| d.is_finite() && d > 0.0;
    let support = match reference {
        DepthReference::Support => super::super::support::fit_support(&raw, s),
        DepthReference::Mean => None,
    };
    let (sum, count) = raw
        .iter()
        .filter(|d| valid(**d))
        .fold((0f64, 0usize), |(s, n), &d| (s + f64::from(d), n + 1));
    let mean = if count > 0 {
        (sum / count as f64) as f32
    } else {
        0.0
    };
    let mut out: Vec<f32> = raw
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            let under = match &support {
                Some(surface) => surface.depth_m((i % s) as f64, (i / s) as f64) as f32,
                None => mean,
            };
            if valid(d) {
                (d - under).clamp(-1.0, 1.0)
            } else {
                0.0
            }
        })
        .collect();
    if modality == Modality::Rgbd {
        let colour_mean =
            (colour.iter().map(|&c| f64::from(c)).sum::<f64>() / colour.len() as f64) as f32;
        out.extend(colour.iter().map(|c| c - colour_mean));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_comes_first_and_both_are_centred_on_their_means() {
        // 6 x 4 image; the crop is the middle 4 x 4 (columns 1..5).
        let mut rgb = RgbImage::new(6, 4);
        rgb.put_pixel(2, 1, image::Rgb([255, 0, 0]));
        let mut values = vec![0.8f32; 24];
        values[6 + 2] = 0.6; // (2, 1): 0.2 m nearer
        values[2 * 6 + 3] = f32::NAN; // (3, 2): no reading
        let depth = DepthImage::from_vec(6, 4, values).unwrap();
        let frame = centre_crop(6, 4, 4);
        let planes = reference_planes(&rgb, &depth, &frame, Modality::Rgbd, DepthReference::Mean);
        assert_eq!(planes.len(), 4 * 16);
        // The mean of the 15 readings: (14 x 0.8 + 0.6) / 15.
        let mean = (14.0 * 0.8 + 0.6) / 15.0;
        let at = |c: usize, x: usize, y: usize| planes[c * 16 + y * 4 + (x - 1)];
        assert!((at(0, 2, 1) - (0.6 - mean)).abs() < 1e-6);
        assert!((at(0, 1, 0) - (0.8 - mean)).abs() < 1e-6);
        assert_eq!(at(0, 3, 2), 0.0);
        // One red pixel of 48 colour values: the mean is 1/48.
        assert!((at(1, 2, 1) - (1.0 - 1.0 / 48.0)).abs() < 1e-6);
        assert!((at(2, 2, 1) + 1.0 / 48.0).abs() < 1e-6);
        let depth_only =
            reference_planes(&rgb, &depth, &frame, Modality::Depth, DepthReference::Mean);
        assert_eq!(depth_only, planes[..16].to_vec());
    }

    #[test]
    fn depth_from_the_support_is_the_block_over_a_sloping_table() {
        // A table rising 3 mm a column, a block 25 mm nearer over 10 x 10 pixels, a missing pixel.
        let side = 60u32;
        let block = |x: u32, y: u32| (30..40).contains(&x) && (5..15).contains(&y);
        let values = (0..side * side)
            .map(|i| {
                let (x, y) = (i % side, i / side);
                let d = 1.1 - 0.003 * f64::from(x) - if block(x, y) { 0.025 } else { 0.0 };
                if (x, y) == (3, 50) {
                    f32::NAN
                } else {
                    d as f32
                }
            })
            .collect();
        let depth = DepthImage::from_vec(side, side, values).unwrap();
        let frame = centre_crop(side, side, side);
        let rgb = RgbImage::new(side, side);
        let planes = reference_planes(
            &rgb,
            &depth,
            &frame,
            Modality::Depth,
            DepthReference::Support,
        );
        for (i, &p) in planes.iter().enumerate() {
            let (x, y) = (i as u32 % side, i as u32 / side);
            let want = if block(x, y) { -0.025 } else { 0.0 };
            assert!((p - want).abs() < 1e-5, "({x}, {y}): {p} against {want}");
        }
    }
}
