//! `simgrasp batch`, `merge` and `ceiling`: perturbed closed-loop trials over a scene library, their
//! reports (and the baseline check), and each scene's ceiling.

use super::{JobsArg, ProjectionArgs, progress_bar};
use anyhow::Result;
use simgrasp::gripper::load_scene_library;
use simgrasp::predict::{PredictorFlags, PredictorKind};
use simgrasp::runs::batch::{BatchConfig, MediaRequest, TrialMedia};
use simgrasp::runs::batch::{PerturbPolicy, TrialRecord, plan, run_batch};
use simgrasp::runs::batch_reports::{ReportFiles, ReportInputs};
use simgrasp::runs::shard::ShardRequest;
use simgrasp::scene::View;
use std::collections::HashMap;
use std::path::PathBuf;

/// The flags of `batch`.
#[derive(clap::Args)]
#[cfg_attr(
    feature = "rerun",
    command(group(clap::ArgGroup::new("videos_or_rerun").args(["videos", "rerun"]).multiple(true)))
)]
#[cfg_attr(
    not(feature = "rerun"),
    command(group(clap::ArgGroup::new("videos_or_rerun").args(["videos"])))
)]
pub struct BatchArgs {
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
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub predictor: PredictorFlags,
    #[command(flatten)]
    pub projection: ProjectionArgs,
    /// The gripper for every scene instead of each scene file's: a URDF, or a name in robots/
    /// (parallel_gripper, robotiq_2f_85, robotiq_2f_140, franka_hand).
    #[arg(long, value_name = "NAME|URDF", value_parser = super::parse_gripper)]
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
    /// (`SCENE_INDEX.rrd`). Needs the `rerun` cargo feature.
    #[cfg(feature = "rerun")]
    #[arg(long, value_name = "DIR")]
    pub rerun: Option<PathBuf>,
    #[command(flatten)]
    pub report: ReportFiles,
}

/// The flags of `merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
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
    #[command(flatten)]
    pub report: ReportFiles,
}

/// The flags of `ceiling`.
#[derive(clap::Args)]
pub struct CeilingArgs {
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
    #[command(flatten)]
    pub projection: ProjectionArgs,
    /// The gripper for every scene instead of each scene file's: a URDF, or a name in robots/.
    #[arg(long, value_name = "NAME|URDF", value_parser = super::parse_gripper)]
    pub gripper: Option<PathBuf>,
    #[command(flatten)]
    pub jobs: JobsArg,
    /// Write the report as JSON (for `batch --ceiling`).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// Prints and writes the reports; true when the run fails the baseline's gate. `media` makes the
/// trials' pictures for --html (writing --videos and --rerun on the way): it runs after every
/// other report is written, so a failure there loses none of them.
fn report(
    records: &[TrialRecord],
    files: &ReportFiles,
    inputs: &ReportInputs,
    media: impl FnOnce() -> Result<HashMap<String, TrialMedia>>,
) -> Result<bool> {
    let written = files.write(records, inputs)?;
    print!("{}", written.markdown);
    let media = media()?;
    if let Some(bytes) = files.write_html(&written, records, inputs, &media)? {
        let path = files.html.as_ref().expect("written");
        println!(
            "report page written to {} ({:.1} MB)",
            path.display(),
            bytes as f64 / 1e6
        );
    }
    let failures = written.failures();
    for f in &failures {
        eprintln!("regression: {f}");
    }
    Ok(!failures.is_empty())
}

/// `simgrasp batch`; true when a scene regressed against the baseline.
pub fn run(args: BatchArgs) -> Result<bool> {
    let results: Vec<_> = args
        .results
        .iter()
        .map(|p| ("--results", p.as_path()))
        .collect();
    let inputs = args.report.read_inputs(&results)?;
    if args.plan_power {
        let drop = args.detect_drop.unwrap_or(0.3);
        print!(
            "{}",
            simgrasp::runs::batch::power_plan(inputs.baseline.as_ref(), drop)?
        );
        return Ok(false);
    }
    let (Some(scene_dir), Some(results)) = (&args.scenes, &args.results) else {
        return Err(simgrasp::Error::invalid(
            "scenes",
            "--scenes and --results are needed to run a batch",
        )
        .into());
    };
    let shard = super::resolve_shard(args.shard)?;
    let (scenes, grippers) = load_scene_library(scene_dir, args.gripper.as_deref())?;
    let config = BatchConfig {
        trials_per_scene: args.trials_per_scene as usize,
        policy: args.perturb,
        seed: args.seed,
        shard: (shard.index, shard.count),
        loop_config: simgrasp::runs::closed_loop::ClosedLoopConfig {
            screen: args.screen as usize,
            projection: args.projection.config(),
            ..Default::default()
        },
        view: args.view,
    };
    let predictor = args.predictor.load(PredictorKind::LOOP_DEFAULT)?;
    let predictor = predictor.as_ref();
    let bar = progress_bar(plan(&scenes, &config).len(), "batch");
    let records = args.jobs.run(|| {
        run_batch(&scenes, &grippers, predictor, &config, results, &|| {
            bar.inc(1)
        })
    })?;
    bar.finish_and_clear();
    let view_scenes: Vec<simgrasp::scene::LoadedScene> = scenes
        .iter()
        .map(|s| s.with_view(config.view))
        .collect::<simgrasp::Result<_>>()?;
    #[cfg(feature = "rerun")]
    let rerun = args.rerun.as_deref();
    #[cfg(not(feature = "rerun"))]
    let rerun = None;
    let request = MediaRequest {
        videos: args.videos.as_deref(),
        rerun,
        all: args.videos_all,
        keep: args.report.html.is_some(),
    };
    report(&records, &args.report, &inputs, || {
        let bar = progress_bar(request.chosen(&records).len(), "replays");
        let media = args.jobs.run(|| {
            simgrasp::runs::batch::batch_media(
                &view_scenes,
                &grippers,
                predictor,
                &config,
                &records,
                &request,
                &|| bar.inc(1),
            )
        })?;
        bar.finish_and_clear();
        Ok(media)
    })
}

/// `simgrasp merge`; true when a scene regressed against the baseline.
pub fn merge(args: MergeArgs) -> Result<bool> {
    let mut given = args.report.given();
    if !args.videos.is_empty() {
        given.push("--videos");
    }
    if let Some(out) = &args.synth {
        if !given.is_empty() {
            return Err(simgrasp::Error::invalid(
                "synth",
                format!(
                    "merge --synth joins synth folders; the report flags given ({}) are for batch results",
                    given.join(", ")
                ),
            )
            .into());
        }
        super::synth::merge(out, &args.results)?;
        return Ok(false);
    }
    if args
        .results
        .first()
        .is_some_and(|p| simgrasp::runs::bench::is_bench_results(p))
    {
        let bench_flags = ["--json", "--junit", "--markdown", "--baseline"];
        given.retain(|flag| !bench_flags.contains(flag));
        if !given.is_empty() {
            return Err(simgrasp::Error::invalid(
                "results",
                format!(
                    "these are `bench` results: {} are for batch results (a `bench --json` report is its baseline)",
                    given.join(", ")
                ),
            )
            .into());
        }
        let r = &args.report;
        let files = simgrasp::runs::bench::BenchReportFiles {
            json: r.json.clone(),
            junit: r.junit.clone(),
            markdown: r.markdown.clone(),
            baseline: r.baseline.clone(),
        };
        return super::bench::merge(&args.results, &files);
    }
    let inputs = args
        .report
        .read_inputs(&super::merged_files(&args.results))?;
    let records = simgrasp::runs::batch::merge_shard_results(&args.results)?;
    report(&records, &args.report, &inputs, || {
        if args.report.html.is_none() {
            return Ok(HashMap::new());
        }
        Ok(simgrasp::runs::batch::find_failed_media(
            &args.videos,
            &records,
        )?)
    })
}

/// `simgrasp ceiling`.
pub fn ceiling(args: CeilingArgs) -> Result<()> {
    use simgrasp::runs::ceiling::{CeilingConfig, run_ceiling};
    let (scenes, grippers) = load_scene_library(&args.scenes, args.gripper.as_deref())?;
    let defaults = CeilingConfig::default();
    let config = CeilingConfig {
        trials_per_scene: args.trials_per_scene as usize,
        candidates: args.candidates as usize,
        policy: args.perturb,
        seed: args.seed,
        view: args.view,
        projection: args.projection.config(),
        ..defaults
    };
    if let Some(path) = &args.json {
        simgrasp::util::fsutil::check_writable(path)?;
    }
    let bar = progress_bar(scenes.len() * config.trials_per_scene, "ceiling");
    let report = args
        .jobs
        .run(|| run_ceiling(&scenes, &grippers, &config, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    print!("{}", report.markdown());
    if let Some(path) = &args.json {
        report.write_json(path)?;
    }
    Ok(())
}
