//! The flags of `cornell-eval` (the rectangle metric on a Cornell-layout dataset).

use crate::cornell::SplitKind;
use crate::grasp::ProjectionFlags;
use crate::predict::PredictorFlags;
use crate::util::distinct::PathPlan;
use std::path::PathBuf;

/// The flags of `cornell-eval`.
#[derive(clap::Args)]
pub struct CornellEvalFlags {
    /// The dataset folder: pcdNNNNr.png, pcdNNNNcpos.txt, pcdNNNNcneg.txt and depth
    /// (pcdNNNNd.tiff or the point cloud pcdNNNN.txt), flat or in subfolders 01..10.
    #[arg(long, value_name = "DIR")]
    pub dataset: PathBuf,
    /// How images are grouped into folds.
    #[arg(long, value_enum, default_value = "image")]
    pub split: SplitKind,
    /// Number of cross-validation folds.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub folds: u32,
    /// Seed of the fold shuffle.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The predictor to run on every image (default analytic).
    #[command(flatten)]
    pub predictor: PredictorFlags,
    /// --train, --all-images, --half and the network's recipe.
    #[cfg(feature = "torch")]
    #[command(flatten)]
    pub network: crate::runs::eval::NetworkFlags,
    /// On a set made by `simgrasp synth`: also try each image's top prediction in physics, in the
    /// scene it was rendered from (this folder must be the scene library the set was made from),
    /// and report both scores side by side with their 2 x 2 agreement table.
    #[arg(long, value_name = "SCENES_DIR")]
    pub physics: Option<PathBuf>,
    /// With --physics: how the rectangles become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionFlags,
    /// Score rectangles made elsewhere: PRED_DIR/**/pcdNNNNpred.txt, 4 lines of `x y` per
    /// rectangle (the cpos.txt format), best first. An image without a file counts as a miss.
    #[arg(long, value_name = "PRED_DIR")]
    pub predictions: Option<PathBuf>,
    /// An image hits when any of its first K predictions hits.
    #[arg(long = "top", value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub top_k: u32,
    /// Write this run's predictions (pcdNNNNpred.txt; not with --predictions), overlay pictures
    /// (pcdNNNNoverlay.png and the sheet overlays.png) and report.json here.
    #[arg(long, value_name = "OUT_DIR")]
    pub out: Option<PathBuf>,
    /// Write the report as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// A CI floor: exit 1 when the pooled accuracy is below this fraction (after writing the
    /// reports).
    #[arg(long, value_name = "FRACTION", value_parser = crate::util::fraction::parse_fraction)]
    pub min_accuracy: Option<f64>,
    /// A CI pin for a deterministic predictor: exit 1 when the number of images that hit is not
    /// exactly this (after writing the reports).
    #[arg(long, value_name = "N")]
    pub expect_hits: Option<usize>,
}

impl CornellEvalFlags {
    /// What the evaluation reads and writes, checked before any image is scored ([`PathPlan`]).
    /// `--json` may be `--out`'s report.json (they hold the same report): a file written inside a
    /// folder filled is the command's to keep apart.
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--dataset", Some(&self.dataset))
            .reads("--physics", self.physics.as_deref())
            .reads("--predictions", self.predictions.as_deref());
        self.predictor.plan_reads(&mut plan);
        plan.writes("--json", self.json.as_deref())
            .fills("--out", self.out.as_deref());
        plan
    }
}
