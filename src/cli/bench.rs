//! `simgrasp bench`: the isolated, packed and pile scenarios on a generated object library, and
//! `merge` of their results files, which joins a run's shards into one report.

use super::{JobsArg, ProjectionArgs, progress_bar};
use anyhow::Result;
use simgrasp::predict::{PredictorFlags, PredictorKind};
use simgrasp::runs::bench::{
    Baseline, BenchReportFiles, ObjectLibrary, RoundRecord, RuleOverrides, Scenario,
    ScenarioConfig, plan, run_scenario,
};
use simgrasp::runs::shard::ShardRequest;
use simgrasp::scene::View;
use std::path::PathBuf;

/// The flags of `bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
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
    pub protocol: simgrasp::runs::bench::Protocol,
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
    #[command(flatten)]
    pub projection: ProjectionArgs,
    #[command(flatten)]
    pub predictor: PredictorFlags,
    /// The gripper: a URDF, or a name in robots/ (default the preset's: parallel_gripper,
    /// robotiq_2f_140 with pybullet-ur5, franka_hand with vgn-rules).
    #[arg(long, value_name = "NAME|URDF", value_parser = super::parse_gripper)]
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
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub report: BenchReportFiles,
}

/// `simgrasp bench`; true when the run regressed against the baseline.
pub fn run(args: BenchArgs) -> Result<bool> {
    let results: Vec<_> = args
        .results
        .iter()
        .map(|p| ("--results", p.as_path()))
        .collect();
    let baseline = args.report.read_baseline(&results)?;
    let (scenario, protocol) = (args.scenario, args.protocol);
    BenchReportFiles::check_scenario(baseline.as_ref(), scenario)?;
    let rules = protocol.rules(scenario);
    let gripper_urdf = match &args.gripper {
        Some(urdf) => urdf.clone(),
        None => simgrasp::gripper::resolve(rules.gripper)?,
    };
    let library = ObjectLibrary::open(&args.objects, &gripper_urdf)?;
    let gripper = simgrasp::gripper::GripperModel::load(&library.gripper_urdf)?;
    let count = |n: Option<u32>| n.map(|n| n as usize);
    let overrides = RuleOverrides {
        rounds: count(args.rounds),
        objects_per_round: count(args.objects_per_round),
        attempts: count(args.attempts),
        max_consecutive_failures: count(args.max_consecutive_failures),
    };
    let config = ScenarioConfig {
        seed: args.seed,
        view: args.view,
        projection: args.projection.config(),
        ..ScenarioConfig::from_rules(scenario, protocol, overrides)
    };
    library.check_table_size(scenario, config.objects_per_round, "objects-per-round")?;
    if protocol != simgrasp::runs::bench::Protocol::Simgrasp {
        let (source, name) = (rules.source, &gripper.name);
        eprintln!("protocol {}: {source}; gripper {name}", protocol.as_str());
    }
    let shard = super::resolve_shard(args.shard)?;
    let predictor = args.predictor.load(PredictorKind::Analytic)?;
    let predictor = predictor.as_ref();
    let bar = progress_bar(plan(&library, &config, shard).len(), scenario.as_str());
    let outputs = simgrasp::runs::bench::Outputs {
        results: args.results.as_deref(),
        pictures: args.pictures.as_deref(),
    };
    let records = args.jobs.run(|| {
        let done = || bar.inc(1);
        run_scenario(
            &library, &gripper, predictor, &config, shard, outputs, &done,
        )
    })?;
    bar.finish_and_clear();
    report(scenario, &records, &args.report, baseline.as_ref())
}

/// `simgrasp merge FILE...` of bench results; true when the merged run regressed against the baseline.
pub fn merge(paths: &[PathBuf], files: &BenchReportFiles) -> Result<bool> {
    let baseline = files.read_baseline(&super::merged_files(paths))?;
    let records = simgrasp::runs::bench::merge_results(paths)?;
    let Some(first) = records.first() else {
        return Err(simgrasp::Error::dataset(&paths[0], "holds no round records").into());
    };
    report(first.settings.scenario, &records, files, baseline.as_ref())
}

/// Prints the report, writes the files asked for; true when it regressed.
fn report(
    scenario: Scenario,
    records: &[RoundRecord],
    files: &BenchReportFiles,
    baseline: Option<&Baseline>,
) -> Result<bool> {
    let (report, verdict) = files.write(scenario, records, baseline)?;
    print!("{}", report.text());
    if let Some(g) = &verdict {
        print!("{}", g.text());
    }
    Ok(verdict.is_some_and(|g| g.regressed()))
}
