//! Every command's flags, as `clap::Args` groups the binary (`src/cli/`) puts in its command tree:
//! one file per command, each field's doc comment its `--help` line. Groups that several commands
//! share live beside what they configure ([`crate::predict::PredictorFlags`],
//! [`crate::grasp::ProjectionFlags`], [`crate::util::jobs::Jobs`],
//! [`crate::runs::batch_reports::ReportFiles`], [`crate::replay::ReplayFiles`]). A command's
//! run, its progress and what it prints are the binary's.

pub mod batch;
pub mod bench;
pub mod ceiling;
pub mod check;
pub mod eval;
#[cfg(feature = "torch")]
pub mod model;
pub mod objects;
#[cfg(feature = "torch")]
pub mod predict;
pub mod render;
pub mod scene;
pub mod synth;
#[cfg(feature = "torch")]
pub mod train;
pub mod trial;

pub use batch::{BatchFlags, MergeFlags};
pub use bench::BenchFlags;
pub use ceiling::CeilingFlags;
pub use check::CheckFlags;
pub use eval::CornellEvalFlags;
#[cfg(feature = "torch")]
pub use model::{ImportFlags, InitFlags, ModelCommand, ModelCommandFlags, ProbeFlags};
pub use objects::ObjectsFlags;
#[cfg(feature = "torch")]
pub use predict::PredictFlags;
pub use render::RenderFlags;
pub use scene::{CeilingRefsFlags, NewSceneFlags, SceneCommand, SceneFlags};
pub use synth::SynthFlags;
#[cfg(feature = "torch")]
pub use train::TrainFlags;
pub use trial::TrialFlags;
