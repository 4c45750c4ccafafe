//! The flags of `trial`: one physics trial of a given grasp, or the closed loop on one scene.

use crate::grasp::ProjectionFlags;
use crate::predict::PredictorFlags;
use crate::replay::ReplayFiles;
use crate::runs::batch::PerturbPolicy;
use crate::scene::View;
use crate::util::distinct::PathPlan;
use std::path::PathBuf;

/// The flags of `trial`.
#[derive(clap::Args)]
#[command(group(
    clap::ArgGroup::new("which")
        .args(["grasp", "grasp_quat", "reference"])
        .conflicts_with_all(["approach", "opening"])
))]
pub struct TrialFlags {
    /// The scene file (RON), e.g. scenes/mug.ron.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// The tool-frame pose and opening: "x,y,z,roll,pitch,yaw,opening_m" (world frame, metres,
    /// radians; rpy as in URDF, fixed axes X then Y then Z: roll = pi points the approach straight
    /// down). The tool frame: midway between the fingertips, +Z approach, +X closing.
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    pub grasp: Option<String>,
    /// The same with a quaternion: "x,y,z,qx,qy,qz,qw,opening_m".
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    pub grasp_quat: Option<String>,
    /// Run the scene's reference grasp of this name (and report whether it did what it expects).
    #[arg(long, value_name = "NAME")]
    pub reference: Option<String>,
    /// Without --grasp, --grasp-quat or --reference: the predictor that looks at the rendered
    /// scene.
    #[command(flatten)]
    pub predictor: PredictorFlags,
    /// Without a given grasp: try the K best rectangles in turn, each in a fresh copy of the scene.
    #[arg(long = "top", value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "which")]
    pub top_k: u32,
    /// Without a given grasp: before each try, screen up to K rectangles with the projection
    /// (which reads only the rendered depth) and try the first it accepts; the refused ones are
    /// listed, never executed (docs/batch.md#screening). Default 5; 1: no screening.
    #[arg(long, value_name = "K", default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "which")]
    pub screen: u32,
    /// Without a given grasp: how rectangles become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionFlags,
    /// The gripper instead of the scene file's: a URDF, or a name in robots/ (parallel_gripper,
    /// robotiq_2f_85, robotiq_2f_140, franka_hand).
    #[arg(long, value_name = "NAME|URDF", value_parser = crate::gripper::parse_flag)]
    pub gripper: Option<PathBuf>,
    /// Without a given grasp: the scene's view the predictor looks from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// Without a given grasp: write the RGB-D input, the predicted rectangles drawn on it, a chart of
    /// the object's height over each trial, each trial's replay (`replay_K.gif`) and the JSON here.
    #[arg(long, value_name = "DIR", conflicts_with = "which")]
    pub out: Option<PathBuf>,
    /// Write the outcome and figures as JSON (inputs and results only: two runs write the same bytes).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// With a given grasp: write one JSON line per 1/60 s of simulated time (time, phase, tool
    /// pose and opening, object and gripper-link poses, grip force).
    #[arg(long, value_name = "FILE", requires = "which")]
    pub record: Option<PathBuf>,
    /// The replay files.
    #[command(flatten)]
    pub replay: ReplayFiles,
    /// Vary the scene first as a batch does (see `batch --help`); none when not given.
    #[arg(long, value_enum)]
    pub perturb: Option<PerturbPolicy>,
    /// The perturbation's seed (a batch trial's recorded seed reruns it alone, bit for bit).
    #[arg(long, default_value_t = 0, requires = "perturb")]
    pub seed: u64,
    /// Pass the rendered depth through the structured-light camera model before the predictor
    /// sees it (docs/render.md#sensor-models); off by default.
    #[arg(long)]
    pub depth_sensor: bool,
    /// Pass the rendered colour through the camera model; off by default.
    #[arg(long)]
    pub rgb_sensor: bool,
    /// The sensor models' seed.
    #[arg(long, default_value_t = 0)]
    pub sensor_seed: u64,
}

impl TrialFlags {
    /// What the trial reads and writes, checked before it runs ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--scene", Some(&self.scene))
            .reads("--gripper", self.gripper.as_deref());
        self.predictor.plan_reads(&mut plan);
        plan.writes("--json", self.json.as_deref())
            .writes("--record", self.record.as_deref())
            .fills("--out", self.out.as_deref());
        for (flag, path) in self.replay.paths() {
            plan.writes(flag, Some(path));
        }
        plan
    }
}
