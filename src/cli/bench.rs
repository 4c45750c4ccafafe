//! `simgrasp bench`: the isolated, packed and pile scenarios on a generated object library, and
//! `merge` of their results files, which joins a run's shards into one report.

#[cfg(feature = "torch")]
use super::choose_predictor;
use super::{PredictorArg, ProjectionArgs, progress_bar, with_jobs};
use anyhow::Result;
use simgrasp::runs::bench::{
    ObjectLibrary, RoundRecord, Scenario, ScenarioConfig, ScenarioReport, gate, plan, run_scenario,
};
use simgrasp::scene::View;
use simgrasp::util::fsutil::{check_writable, write_atomic, write_json};
use std::path::{Path, PathBuf};

/// The report flags of `bench`, and of `merge` given bench results.
#[derive(clap::Args)]
pub struct BenchReportArgs {
    /// Write the report as JSON (usable later as --baseline).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write JUnit XML: one test case per measure (failed when it regressed).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write the Markdown table.
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// A previous `bench --json` report of the same scenario: exit 1 when grasp success or
    /// clearance is significantly below it (one-sided two-proportion test, p < 0.01).
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
}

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
    /// The predictor.
    #[arg(long, value_enum, default_value = "analytic")]
    pub predictor: PredictorArg,
    /// A learned predictor instead of --predictor: a checkpoint folder made by `simgrasp train`,
    /// or a TorchScript file.
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "CKPT_DIR|FILE", conflicts_with = "predictor")]
    pub model: Option<PathBuf>,
    #[cfg(feature = "torch")]
    #[command(flatten)]
    pub script: super::learn::ScriptInputArgs,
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
    #[arg(long, value_name = "I/N|auto", value_parser = super::parse_shard)]
    pub shard: Option<super::ShardArg>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    #[command(flatten)]
    pub report: BenchReportArgs,
}

/// `simgrasp bench`; true when the run regressed against the baseline.
pub fn run(args: BenchArgs) -> Result<bool> {
    let baseline = read_baseline(&args.report)?;
    let scenario = args.scenario;
    let protocol = args.protocol;
    let rules = protocol.rules(scenario);
    let gripper_urdf = match &args.gripper {
        Some(urdf) => urdf.clone(),
        None => simgrasp::gripper::resolve(rules.gripper)?,
    };
    let library = ObjectLibrary::open(&args.objects, &gripper_urdf)?;
    let gripper = simgrasp::gripper::GripperModel::load(&library.gripper_urdf)?;
    let objects_per_round = args
        .objects_per_round
        .map_or(rules.objects_per_round, |n| n as usize);
    if let Some((path, base)) = &baseline
        && base.scenario != scenario
    {
        // Before running anything: the gate would refuse it at the end.
        let empty = ScenarioReport::new(scenario, &[]);
        gate(&empty, base, path)?;
    }
    library.check_table_size(scenario, objects_per_round, "objects-per-round")?;
    let config = ScenarioConfig {
        scenario,
        rounds: match (args.rounds, scenario) {
            (Some(r), _) => Some(r as usize),
            (None, Scenario::Isolated) => None,
            (None, _) => Some(rules.rounds),
        },
        objects_per_round,
        attempts: args.attempts.map_or(rules.attempts, |n| n as usize),
        max_consecutive_failures: args
            .max_consecutive_failures
            .map_or(rules.max_consecutive_failures, |n| n as usize),
        seed: args.seed,
        view: args.view,
        projection: args.projection.config(),
        protocol,
        trial: rules.trial,
        camera: rules.camera,
        object_scale: rules.object_scale,
        friction: rules.friction,
    };
    if protocol != simgrasp::runs::bench::Protocol::Simgrasp {
        eprintln!(
            "protocol {}: {}; gripper {}",
            protocol.as_str(),
            rules.source,
            gripper.name
        );
    }
    let shard = super::resolve_shard(args.shard)?;
    #[cfg(feature = "torch")]
    let predictor = choose_predictor(args.model.as_deref(), &args.script, args.predictor)?;
    #[cfg(not(feature = "torch"))]
    let predictor = args.predictor.build()?;
    let predictor = predictor.as_ref();
    let bar = progress_bar(plan(&library, &config, shard).len(), scenario.as_str());
    let records = with_jobs(args.jobs, || {
        run_scenario(
            &library,
            &gripper,
            predictor,
            &config,
            shard,
            simgrasp::runs::bench::Outputs {
                results: args.results.as_deref(),
                pictures: args.pictures.as_deref(),
            },
            &|| bar.inc(1),
        )
    })?;
    bar.finish_and_clear();
    report(scenario, &records, &args.report, baseline.as_ref())
}

/// `simgrasp merge FILE...` of bench results; true when the merged run regressed against the baseline.
pub fn merge(paths: &[PathBuf], flags: &BenchReportArgs) -> Result<bool> {
    let baseline = read_baseline(flags)?;
    let records = simgrasp::runs::bench::merge_results(paths)?;
    let Some(first) = records.first() else {
        return Err(simgrasp::Error::dataset(&paths[0], "holds no round records").into());
    };
    let scenario = first.settings.scenario;
    report(scenario, &records, flags, baseline.as_ref())
}

fn read_baseline(flags: &BenchReportArgs) -> Result<Option<(PathBuf, ScenarioReport)>> {
    for path in [&flags.json, &flags.junit, &flags.markdown]
        .into_iter()
        .flatten()
    {
        check_writable(path)?;
    }
    Ok(match &flags.baseline {
        Some(path) => Some((path.clone(), ScenarioReport::read(path)?)),
        None => None,
    })
}

/// Prints the report, writes the files asked for; true when it regressed.
fn report(
    scenario: Scenario,
    records: &[RoundRecord],
    flags: &BenchReportArgs,
    baseline: Option<&(PathBuf, ScenarioReport)>,
) -> Result<bool> {
    let report = ScenarioReport::new(scenario, records);
    let verdict = baseline
        .map(|(path, base)| gate(&report, base, path))
        .transpose()?;
    print!("{}", report.text());
    if let Some(g) = &verdict {
        for c in &g.checks {
            println!(
                "  {} against the baseline: {:.1}% now, {:.1}% then (p = {:.4}){}",
                c.measure,
                100.0 * c.now.rate,
                100.0 * c.baseline.rate,
                c.p_worse,
                if c.regressed { ": REGRESSED" } else { "" }
            );
        }
    }
    if let Some(path) = &flags.json {
        write_json(path, &report)?;
    }
    if let Some(path) = &flags.markdown {
        write_atomic(path, report.markdown(verdict.as_ref()).as_bytes())?;
    }
    if let Some(path) = &flags.junit {
        write_atomic(path, report.junit(verdict.as_ref()).as_bytes())?;
    }
    Ok(verdict.is_some_and(|g| g.regressed()))
}

/// Whether `path` names a `bench` results file (its first record is a round record), for
/// `merge` to tell them from batch results; only the first non-blank line is read.
pub fn is_bench_results(path: &Path) -> bool {
    use std::io::BufRead;
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    std::io::BufReader::new(file)
        .lines()
        .map_while(std::result::Result::ok)
        .find(|l| !l.trim().is_empty())
        .and_then(|l| serde_json::from_str::<serde_json::Value>(&l).ok())
        .is_some_and(|v| v.get("round").is_some() && v.get("settings_hash").is_some())
}
