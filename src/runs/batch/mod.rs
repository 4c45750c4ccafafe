//! Batch regression runs: many perturbed closed-loop trials over a scene library, resumable JSONL
//! results, shards, and reports with confidence intervals, a baseline check and a gated claim against
//! another predictor's report.

mod claim;
mod completeness;
mod exact;
mod gate;
mod html;
mod media;
mod output;
mod perturb;
mod power_plan;
mod replays;
mod report;
mod run;
mod settings;

pub use claim::{Claim, check_pairs, claim};
pub use completeness::{Merged, Missing, merge_shard_results};
pub use gate::{
    Flip, Gate, LIFT_TOLERANCE_M, POWER, Row, SLIP_TOLERANCE_M, Test, binomial_upper,
    detectable_drop, gate, mcnemar_p, normal_quantile_upper, paired_flips_needed, power_paired,
    power_unpaired, trials_needed,
};
pub use html::html_report;
pub use media::{TrialMedia, media_stem, rerun_trial, trial_media};
pub use perturb::{PerturbPolicy, perturb, trial_seed};
pub use power_plan::power_plan;
pub use replays::{MediaRequest, batch_media, find_failed_media};
pub use report::{BatchReport, Summary, TrialOutcome, success_chart};
pub use run::{
    BatchConfig, PlannedTrial, TrialKey, TrialRecord, batch_settings, check_same_batch, plan,
    read_results, run_batch, run_one,
};
pub use settings::{BatchPlan, TrialSettings};
