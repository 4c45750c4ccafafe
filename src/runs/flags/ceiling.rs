//! The flags of `ceiling` (each scene's ceiling: many candidate rectangles per trial) and the
//! config they give.

use crate::grasp::ProjectionFlags;
use crate::runs::batch::PerturbPolicy;
use crate::scene::View;
use crate::util::distinct::PathPlan;
use crate::util::jobs::Jobs;
use std::path::PathBuf;

/// The flags of `ceiling`.
#[derive(clap::Args)]
pub struct CeilingFlags {
    /// The folder of scene files (*.ron).
    #[arg(long, value_name = "DIR")]
    pub scenes: PathBuf,
    /// Perturbed trials per scene.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    pub trials_per_scene: u32,
    /// The most candidate rectangles tried per trial (the search stops at the first that lifts).
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(1..))]
    pub candidates: u32,
    /// How each trial varies its scene (as in `batch`).
    #[arg(long, value_enum, default_value = "standard")]
    pub perturb: PerturbPolicy,
    /// The batch seed each trial's seed derives from (as in `batch`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The scenes' view.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// How rectangles become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionFlags,
    /// The gripper for every scene instead of each scene file's: a URDF, or a name in robots/.
    #[arg(long, value_name = "NAME|URDF", value_parser = crate::gripper::parse_flag)]
    pub gripper: Option<PathBuf>,
    /// The worker threads.
    #[command(flatten)]
    pub jobs: Jobs,
    /// Write the report as JSON (for `batch --ceiling`).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

impl CeilingFlags {
    /// What the search reads and writes ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--scenes", Some(&self.scenes))
            .reads("--gripper", self.gripper.as_deref())
            .writes("--json", self.json.as_deref());
        plan
    }
}
