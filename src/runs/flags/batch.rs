//! The flags of `batch` (perturbed closed-loop trials over a scene library) and `merge` (its
//! shards, or a sharded `bench` or `synth` run, joined), and the batch config they give.

use crate::grasp::ProjectionFlags;
use crate::predict::PredictorFlags;
use crate::runs::batch::PerturbPolicy;
use crate::runs::batch_reports::ReportFiles;
use crate::runs::shard::ShardRequest;
use crate::scene::View;
use crate::util::distinct::PathPlan;
use crate::util::jobs::Jobs;
use std::path::PathBuf;

/// The flags of `batch`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("videos_or_rerun").args(["videos", "rerun"]).multiple(true)))]
pub struct BatchFlags {
    /// The folder of scene files (*.ron).
    #[arg(long, value_name = "DIR", required_unless_present = "plan_power")]
    pub scenes: Option<PathBuf>,
    /// Trials per scene.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    pub trials_per_scene: u32,
    /// Print the trials per scene the gate needs to catch a drop of --detect-drop with 80% power
    /// (from each --baseline scene's rate, or for rates 50-100% without one), and run nothing.
    #[arg(long, requires = "detect_drop")]
    pub plan_power: bool,
    /// The drop in success rate --plan-power plans for (0.3: 90% falling to 60%).
    #[arg(long, value_name = "FRACTION")]
    pub detect_drop: Option<f64>,
    /// How each trial varies its scene.
    #[arg(long, value_enum, default_value = "standard")]
    pub perturb: PerturbPolicy,
    /// The batch seed; each trial's own seed derives from it and is recorded.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The worker threads.
    #[command(flatten)]
    pub jobs: Jobs,
    /// The predictor.
    #[command(flatten)]
    pub predictor: PredictorFlags,
    /// How rectangles become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionFlags,
    /// The gripper for every scene instead of each scene file's: a URDF, or a name in robots/
    /// (parallel_gripper, robotiq_2f_85, robotiq_2f_140, franka_hand).
    #[arg(long, value_name = "NAME|URDF", value_parser = crate::gripper::parse_flag)]
    pub gripper: Option<PathBuf>,
    /// Screen up to K of the predictor's best rectangles with the projection, which reads only
    /// the rendered depth, and try the first it accepts; the refused ones are recorded, never
    /// executed (docs/batch.md#screening). Default 5; 1 tries the best rectangle whatever the
    /// projection says.
    #[arg(long, value_name = "K", default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    pub screen: u32,
    /// The scenes' view the predictor looks from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// The JSONL results file: one line per finished trial, appended; an existing file resumes.
    #[arg(long, value_name = "FILE", required_unless_present = "plan_power")]
    pub results: Option<PathBuf>,
    /// Run only shard I of N (0-based): the trials whose position in the batch is I modulo N;
    /// `auto` takes it from the job engine (Slurm array, Kubernetes Indexed Job, SIMGRASP_SHARD;
    /// see docs/scale-out.md).
    #[arg(long, value_name = "I/N|auto", value_parser = ShardRequest::parse)]
    pub shard: Option<ShardRequest>,
    /// Write each failed trial's replay (`SCENE_INDEX.gif`) and input image with the rectangle
    /// (`SCENE_INDEX_input.png`) here; each trial is run again from its seed to draw them.
    #[arg(long, value_name = "DIR")]
    pub videos: Option<PathBuf>,
    /// With --videos or --rerun: every trial, not only the failed ones (the --html page shows the
    /// failed ones).
    #[arg(long, requires = "videos_or_rerun")]
    pub videos_all: bool,
    /// Record each failed trial (every trial with --videos-all) for the Rerun viewer here
    /// (`SCENE_INDEX.rrd`). Needs the `rerun` cargo feature (a build without it refuses the
    /// flag, saying so).
    #[arg(long, value_name = "DIR", value_parser = crate::replay::rerun_path)]
    pub rerun: Option<PathBuf>,
    /// The report files.
    #[command(flatten)]
    pub report: ReportFiles,
}

/// The flags of `merge`.
#[derive(clap::Args)]
pub struct MergeFlags {
    /// Results files (JSONL) of the batch's shards (or of a `bench` run's: told apart by their
    /// records); with --synth, the synth shards' folders.
    #[arg(required = true, value_name = "RESULTS|DIR")]
    pub results: Vec<PathBuf>,
    /// Join the folders of a sharded `synth` run into this one set (byte for byte what an
    /// unsharded run writes) instead of merging batch results.
    #[arg(long, value_name = "OUT")]
    pub synth: Option<PathBuf>,
    /// With --html: folders the shards' `batch --videos DIR` wrote (repeatable); the page
    /// inlines each failed trial's pictures from them.
    #[arg(long, value_name = "DIR")]
    pub videos: Vec<PathBuf>,
    /// Report over what was found when the records lack trials of their plan (a shard left out,
    /// one unfinished): the report's first line says how much is missing. Without it that is
    /// exit 2, naming what is missing.
    #[arg(long)]
    pub partial: bool,
    /// The report files.
    #[command(flatten)]
    pub report: ReportFiles,
}

impl BatchFlags {
    /// What the batch reads and writes, checked before any trial ([`PathPlan`]); the results
    /// file is read and written (a resume).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--scenes", self.scenes.as_deref())
            .reads("--gripper", self.gripper.as_deref())
            .reads("--results", self.results.as_deref());
        self.predictor.plan_reads(&mut plan);
        plan.writes("--results", self.results.as_deref())
            .fills("--videos", self.videos.as_deref())
            .fills("--rerun", self.rerun.as_deref());
        self.report.plan(&mut plan);
        plan
    }
}

impl MergeFlags {
    /// What the merge reads (the shards' results or synth folders, the videos folders) and
    /// writes ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads_all("RESULTS", self.results.iter().map(PathBuf::as_path))
            .reads_all("--videos", self.videos.iter().map(PathBuf::as_path))
            .fills("--synth", self.synth.as_deref());
        self.report.plan(&mut plan);
        plan
    }
}
