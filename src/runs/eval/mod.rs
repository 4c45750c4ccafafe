//! `cornell-eval`: scoring grasp predictions on a Cornell-layout dataset with the rectangle metric,
//! per cross-validation fold, with overlay pictures and a JSON report.

#[cfg(feature = "torch")]
mod networks;
mod physics;
mod report;
mod run;
mod score;

#[cfg(feature = "torch")]
pub use networks::{EvalNetworks, NetworkFlags, eval_networks};
pub use physics::{Agreement, PhysicalScore, PhysicsReport, physical_scores};
pub use report::{FoldReport, Report, fold_reports, mean_std};
pub use run::{CornellEvalConfig, PredictionSource, cornell_eval};
pub use score::{ImageScore, score_image};
