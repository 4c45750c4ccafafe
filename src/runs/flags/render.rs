//! The flags of `render` (a scene's RGB-D image from its camera).

use crate::scene::View;
use crate::util::distinct::PathPlan;
use std::path::PathBuf;

/// The flags of `render`.
#[derive(clap::Args)]
pub struct RenderFlags {
    /// The scene file (RON), e.g. scenes/mug.ron.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// The scene's view.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// The output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write pcdNNNNr.png and pcdNNNNd.tiff with this id instead of the four files.
    #[arg(long, value_name = "NNNN")]
    pub cornell_id: Option<u32>,
    /// Pass the depth through the structured-light camera model: the projector's shadow, lost
    /// readings beside edges and on steep surfaces, noise growing with distance, disparity steps
    /// (docs/render.md#sensor-models).
    #[arg(long, alias = "depth-noise")]
    pub depth_sensor: bool,
    /// Pass the colour through the camera model: blur, exposure, white balance, sensor noise.
    #[arg(long)]
    pub rgb_sensor: bool,
    /// Seed of the sensor models.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

impl RenderFlags {
    /// What the render reads and writes ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--scene", Some(&self.scene))
            .fills("--out", Some(&self.out));
        plan
    }
}
