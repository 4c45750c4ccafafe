//! The flags of `bench` (the field's scenarios on a generated object library).

use crate::grasp::ProjectionFlags;
use crate::predict::PredictorFlags;
use crate::runs::bench::BenchReportFiles;
use crate::runs::bench::Scenario;
use crate::runs::shard::ShardRequest;
use crate::scene::View;
use crate::util::distinct::PathPlan;
use crate::util::jobs::Jobs;
use std::path::PathBuf;

/// The flags of `bench`.
#[derive(clap::Args)]
pub struct BenchFlags {
    /// The scenario.
    #[arg(long, value_enum)]
    pub scenario: Scenario,
    /// The object library (made by `simgrasp objects`).
    #[arg(long, value_name = "DIR")]
    pub objects: PathBuf,
    /// The benchmark's rules: the gripper, the camera, objects per round, rounds, failures in a
    /// row, the success rule, what a touch while approaching does, the lift, the objects' scales
    /// and friction (docs/bench.md#protocols-the-fields-rules-as-presets). Flags given below
    /// override the preset's.
    #[arg(long, value_enum, default_value = "simgrasp")]
    pub protocol: crate::runs::bench::Protocol,
    /// Rounds, each a fresh draw of objects (isolated: the first R objects of the library;
    /// default: all of them for isolated; for packed and pile the preset's, 10 with simgrasp's,
    /// 100 with pybullet-ur5 and vgn-rules).
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u32).range(1..))]
    pub rounds: Option<u32>,
    /// Objects per packed or pile round (default the preset's: 5).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=50))]
    pub objects_per_round: Option<u32>,
    /// Isolated: tries per object, each from a fresh random pose (default the preset's: 3).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub attempts: Option<u32>,
    /// Packed and pile: failed attempts in a row that end a round (default the preset's: 3, or 2
    /// with vgn-rules).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_consecutive_failures: Option<u32>,
    /// The bench seed; each round's seed derives from it, the scenario and the round's index.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The view the predictor looks from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// How many of the predictor's rectangles an attempt may look at, best first: the first the
    /// projection accepts is tried, none accepted is a failed attempt (docs/bench.md#screening).
    /// The same for every predictor; recorded in the results.
    #[arg(long, value_name = "K", default_value_t = crate::runs::bench::DEFAULT_SCREEN as u32, value_parser = clap::value_parser!(u32).range(1..))]
    pub screen: u32,
    /// The ceiling on the bench's own placements instead of a predictor: each attempt's table
    /// searched with up to N candidate rectangles tried in physics until one lifts
    /// (docs/bench.md#the-ceiling); refuses --predictor and --model.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub ceiling: Option<u32>,
    /// How rectangles become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionFlags,
    /// The predictor.
    #[command(flatten)]
    pub predictor: PredictorFlags,
    /// The gripper: a URDF, or a name in robots/ (default the preset's: parallel_gripper,
    /// robotiq_2f_140 with pybullet-ur5, franka_hand with vgn-rules).
    #[arg(long, value_name = "NAME|URDF", value_parser = crate::gripper::parse_flag)]
    pub gripper: Option<PathBuf>,
    /// The JSONL results file: one line per finished round, appended; an existing file resumes.
    #[arg(long, value_name = "FILE")]
    pub results: Option<PathBuf>,
    /// Draw each attempt's input image with the rectangle tried into DIR
    /// (`SCENARIO_round_R_attempt_K.png`).
    #[arg(long, value_name = "DIR")]
    pub pictures: Option<PathBuf>,
    /// Run only shard I of N (0-based): the rounds whose index is I modulo N; `auto` takes it from
    /// the job engine (see docs/scale-out.md).
    #[arg(long, value_name = "I/N|auto", value_parser = ShardRequest::parse)]
    pub shard: Option<ShardRequest>,
    /// The worker threads.
    #[command(flatten)]
    pub jobs: Jobs,
    /// The report files.
    #[command(flatten)]
    pub report: BenchReportFiles,
}

impl BenchFlags {
    /// What the benchmark reads and writes, checked before any round ([`PathPlan`]); the
    /// results file is read and written (a resume).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--objects", Some(&self.objects))
            .reads("--gripper", self.gripper.as_deref())
            .reads("--results", self.results.as_deref());
        self.predictor.plan_reads(&mut plan);
        plan.writes("--results", self.results.as_deref())
            .fills("--pictures", self.pictures.as_deref());
        self.report.plan(&mut plan);
        plan
    }
}
