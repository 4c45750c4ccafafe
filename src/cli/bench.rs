//! `simgrasp bench`: the isolated, packed and pile scenarios on a generated object library, and
//! `merge` of their results files, which joins a run's shards into one report.

#[cfg(feature = "torch")]
use super::choose_predictor;
use super::{ApproachArg, PredictorArg, ViewArg, progress_bar, with_jobs};
use anyhow::Result;
use simgrasp::fsutil::{check_writable, write_atomic, write_json};
use simgrasp::scenario::{
    ObjectLibrary, RoundRecord, Scenario, ScenarioConfig, ScenarioReport, gate, plan, run_scenario,
};
use std::path::{Path, PathBuf};

/// The scenarios.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ScenarioArg {
    /// Each object alone on the table, --attempts tries from fresh random poses.
    Isolated,
    /// --objects-per-round objects stood upright on a tight grid, cleared attempt by attempt.
    Packed,
    /// --objects-per-round objects dropped into a heap, cleared attempt by attempt.
    Pile,
}

impl From<ScenarioArg> for Scenario {
    fn from(s: ScenarioArg) -> Self {
        match s {
            ScenarioArg::Isolated => Scenario::Isolated,
            ScenarioArg::Packed => Scenario::Packed,
            ScenarioArg::Pile => Scenario::Pile,
        }
    }
}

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
    pub scenario: ScenarioArg,
    /// The object library (made by `simgrasp objects`).
    #[arg(long, value_name = "DIR")]
    pub objects: PathBuf,
    /// Rounds, each a fresh draw of objects (isolated: the first R objects of the library;
    /// default: all of them for isolated, 10 for packed and pile).
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u32).range(1..))]
    pub rounds: Option<u32>,
    /// Objects per packed or pile round.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=50))]
    pub objects_per_round: u32,
    /// Isolated: tries per object, each from a fresh random pose.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub attempts: u32,
    /// Packed and pile: failed attempts in a row that end a round.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_consecutive_failures: u32,
    /// The bench seed; each round's seed derives from it, the scenario and the round's index.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The view the predictor looks from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: ViewArg,
    /// How the gripper approaches the projected grasps.
    #[arg(long, value_enum, default_value = "support-normal")]
    pub approach: ApproachArg,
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
    /// The gripper URDF.
    #[arg(
        long,
        value_name = "URDF",
        default_value = "robots/parallel_gripper.urdf"
    )]
    pub gripper: PathBuf,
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
    let library = ObjectLibrary::open(&args.objects, &args.gripper)?;
    let gripper = simgrasp::gripper_model::GripperModel::load(&library.gripper_urdf)?;
    let scenario: Scenario = args.scenario.into();
    if let Some((path, base)) = &baseline
        && base.scenario != scenario
    {
        // Before running anything: the gate would refuse it at the end.
        let empty = ScenarioReport::new(scenario, &[]);
        gate(&empty, base, path)?;
    }
    library.check_table_size(
        scenario,
        args.objects_per_round as usize,
        "objects-per-round",
    )?;
    let config = ScenarioConfig {
        scenario,
        rounds: args.rounds.map(|r| r as usize),
        objects_per_round: args.objects_per_round as usize,
        attempts: args.attempts as usize,
        max_consecutive_failures: args.max_consecutive_failures as usize,
        seed: args.seed,
        view: args.view.into(),
        projection: super::loop_config(1, args.approach).projection,
    };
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
            simgrasp::scenario::Outputs {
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
    let records = simgrasp::scenario::merge_results(paths)?;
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
