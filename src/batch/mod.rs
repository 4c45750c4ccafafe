//! Batch regression runs: many perturbed closed-loop trials over a scene library, resumable JSONL
//! results, shards, and reports with confidence intervals and a baseline check.

mod perturb;
mod report;
mod run;
mod settings;

pub use perturb::{PerturbPolicy, perturb, trial_seed};
pub use report::{
    BatchReport, REGRESSION_LEVEL, Regression, Summary, normal_upper_tail, p_value_below,
    success_chart, wilson_95,
};
pub use run::{
    BatchConfig, PlannedTrial, TrialKey, TrialRecord, batch_settings, check_same_batch, plan,
    read_results, run_batch, run_one,
};
pub use settings::TrialSettings;
