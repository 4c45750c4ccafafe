//! Batch regression runs: many perturbed closed-loop trials over a scene library, resumable JSONL
//! results, shards, and reports with confidence intervals and a baseline check.

mod completeness;
mod exact;
mod gate;
mod html;
mod machine;
mod media;
mod output;
mod perturb;
mod power_plan;
mod replays;
mod report;
mod run;
mod settings;

pub use completeness::{Merged, Missing, merge_shard_results};
pub use exact::{Change, EXACT_TOLERANCE_M, Exact};
pub use gate::{
    Flip, Gate, LIFT_TOLERANCE_M, POWER, Row, SLIP_TOLERANCE_M, Test, binomial_upper,
    detectable_drop, gate, mcnemar_p, normal_quantile_upper, paired_flips_needed, power_paired,
    power_unpaired, trials_needed,
};
pub use html::html_report;
pub use machine::Machine;
pub use media::{TrialMedia, media_stem, rerun_trial, trial_media};
pub use perturb::{PerturbPolicy, perturb, trial_seed};
pub use power_plan::power_plan;
pub use replays::{MediaRequest, batch_media, find_failed_media};
pub use report::{BatchReport, Recorded, Summary, TrialOutcome, success_chart};
pub use run::{
    BatchConfig, PlannedTrial, TrialKey, TrialRecord, batch_settings, check_same_batch, plan,
    read_results, run_batch, run_one,
};
pub use settings::{BatchPlan, TrialSettings};
