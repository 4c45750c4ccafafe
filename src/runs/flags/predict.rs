//! The flags of `predict` (a trained network on one RGB-D image).

use crate::predict::learned::ModelFlags;
use crate::util::distinct::PathPlan;
use std::path::PathBuf;

/// The flags of `predict`.
#[derive(clap::Args)]
pub struct PredictFlags {
    /// A checkpoint folder (made by `simgrasp train`) or a TorchScript file.
    #[arg(long, value_name = "CKPT_DIR|FILE")]
    pub model: PathBuf,
    /// The colour image (PNG).
    #[arg(long, value_name = "FILE")]
    pub rgb: PathBuf,
    /// The depth: a float32 TIFF in metres (pcdNNNNd.tiff, render's depth.tiff), a 16-bit PNG in
    /// millimetres (render's depth.png), or a Cornell point cloud (pcdNNNN.txt).
    #[arg(long, value_name = "FILE")]
    pub depth: PathBuf,
    /// The model and its input.
    #[command(flatten)]
    pub model_flags: ModelFlags,
    /// Where to draw the rectangles (PNG). Default: beside the colour image, STEM_pred.png.
    #[arg(long, value_name = "FILE")]
    pub overlay: Option<PathBuf>,
    /// For a map network: also draw its four maps here (PNG): the input crop with the five best
    /// rectangles, quality, angle and opening side by side (docs/grasp-maps.md).
    #[arg(long, value_name = "FILE")]
    pub maps: Option<PathBuf>,
    /// Where to run.
    #[arg(long, value_enum, default_value = "auto")]
    pub device: crate::util::torch::DeviceRequest,
    /// Half precision: float16 on CUDA, bfloat16 on the CPU.
    #[arg(long)]
    pub half: bool,
}

impl PredictFlags {
    /// Where the rectangles are drawn: `--overlay`, else beside the colour image, STEM_pred.png.
    pub fn overlay_path(&self) -> PathBuf {
        self.overlay.clone().unwrap_or_else(|| {
            let stem = self
                .rgb
                .file_stem()
                .map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
            self.rgb.with_file_name(format!("{stem}_pred.png"))
        })
    }

    /// What the prediction reads and writes, checked before the model loads ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--model", Some(&self.model))
            .reads("--rgb", Some(&self.rgb))
            .reads("--depth", Some(&self.depth))
            .writes("--overlay", Some(&self.overlay_path()))
            .writes("--maps", self.maps.as_deref());
        plan
    }
}
