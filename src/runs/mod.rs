//! The runs users start, each putting the stages together: `cornell-eval` ([`eval`]), the closed
//! loop of one trial ([`closed_loop`]), perturbed batches over a scene library ([`batch`]) and their
//! report files with the ceilings beside them ([`batch_reports`]), the
//! field's benchmark scenarios ([`bench`]), physics-labelled data ([`synth`]), each scene's
//! ceiling ([`ceiling`]), scene checks ([`check`]) and scenes for a user's own objects
//! ([`authoring`]); [`shard`] says which part of a run one process does, [`machine`] what a run's
//! bits depend on besides its settings, [`exact`] how a deterministic rerun is compared with its
//! baseline, and [`flags`] holds every command's flags.

pub mod authoring;
pub mod batch;
pub mod batch_reports;
pub mod bench;
pub mod ceiling;
pub mod check;
pub mod closed_loop;
pub mod eval;
pub mod exact;
pub mod flags;
pub mod machine;
pub mod shard;
pub mod synth;
