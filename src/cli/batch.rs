//! `simgrasp batch`, `merge` and `ceiling`: perturbed closed-loop trials over a scene library, their
//! reports (and the baseline check), and each scene's ceiling.

#[cfg(feature = "torch")]
use super::choose_predictor;
use super::{PredictorArg, ProjectionArgs, load_library, loop_config, progress_bar, with_jobs};
use anyhow::Result;
use rayon::prelude::*;
use simgrasp::runs::batch::PerturbPolicy;
use simgrasp::runs::batch::{BatchConfig, BatchReport, TrialMedia, TrialRecord, plan, run_batch};
use simgrasp::scene::View;
use simgrasp::util::fsutil::{check_writable, write_atomic, write_json, write_png};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

/// The report flags shared by `batch` and `merge`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// Write the report as JSON (usable later as --baseline).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write JUnit XML, one test case per scene (failed when the scene regressed).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write the Markdown table (for a pull-request comment).
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// A previous --json (or --write-baseline) report: exit 1 when a scene, the overall rate, the
    /// mean lift or slip is significantly worse than it, or a scene is missing on either side
    /// (trial by trial when the trials are the same; see docs/batch.md).
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
    /// Record this run's report as a baseline, with the simgrasp version and --reason.
    #[arg(long, value_name = "FILE", requires = "reason")]
    pub write_baseline: Option<PathBuf>,
    /// Why the baseline is recorded (kept in it).
    #[arg(long, value_name = "TEXT")]
    pub reason: Option<String>,
    /// Draw the success rate by scene as a PNG, one bar per predictor in the results (and the
    /// ceiling's, with --ceiling).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// A `simgrasp ceiling --json` report: show each scene's ceiling beside its success rate.
    #[arg(long, value_name = "FILE")]
    pub ceiling: Option<PathBuf>,
    /// Write one self-contained HTML page: the summary with intervals and ceilings, success by
    /// scene and predictor, the outcomes, and every failed trial with its reason, its input image
    /// with the rectangle and its replay (see docs/replays.md).
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
}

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
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// The predictor (default: learned, in builds with libtorch; analytic without).
    #[arg(long, value_enum)]
    #[cfg_attr(feature = "torch", arg(default_value = "learned"))]
    #[cfg_attr(not(feature = "torch"), arg(default_value = "analytic"))]
    pub predictor: PredictorArg,
    /// A learned predictor instead of --predictor: a checkpoint folder made by `simgrasp train`,
    /// or a TorchScript file (the contract is in docs/file-formats.md).
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "CKPT_DIR|FILE", conflicts_with = "predictor")]
    pub model: Option<PathBuf>,
    #[cfg(feature = "torch")]
    #[command(flatten)]
    pub script: super::learn::ScriptInputArgs,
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
    #[arg(long, value_name = "I/N|auto", value_parser = super::parse_shard)]
    pub shard: Option<super::ShardArg>,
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
    pub report: ReportArgs,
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
    pub report: ReportArgs,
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
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Write the report as JSON (for `batch --ceiling`).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// What a report reads besides the results, read (and the output paths checked) before any trial
/// runs, so a bad path costs nothing.
struct ReportInputs {
    baseline: Option<BatchReport>,
    ceilings: Option<BTreeMap<String, f64>>,
}

fn report_inputs(args: &ReportArgs) -> Result<ReportInputs> {
    for path in [
        &args.json,
        &args.junit,
        &args.markdown,
        &args.plot,
        &args.write_baseline,
        &args.html,
    ]
    .into_iter()
    .flatten()
    {
        check_writable(path)?;
    }
    Ok(ReportInputs {
        baseline: match &args.baseline {
            Some(path) => Some(BatchReport::read(path)?),
            None => None,
        },
        ceilings: match &args.ceiling {
            Some(path) => Some(simgrasp::runs::ceiling::CeilingReport::read(path)?.by_scene()),
            None => None,
        },
    })
}

/// Prints and writes the reports; true when the run fails the baseline's gate. `media` makes the
/// trials' pictures (by media stem, for --html; writing --videos and --rerun on the way): it runs
/// after every other report is written, so a failure there loses none of them.
fn report(
    records: &[TrialRecord],
    args: &ReportArgs,
    inputs: &ReportInputs,
    media: impl FnOnce() -> Result<HashMap<String, TrialMedia>>,
) -> Result<bool> {
    let mut report = BatchReport::new(records);
    let ceilings = inputs.ceilings.as_ref();
    if let Some(c) = ceilings {
        report = report.with_ceilings(c);
    }
    let gate = inputs
        .baseline
        .as_ref()
        .map(|baseline| simgrasp::runs::batch::gate(&report, baseline));
    let markdown = report.markdown(gate.as_ref());
    print!("{markdown}");
    if let Some(path) = &args.json {
        write_json(path, &report)?;
    }
    if let Some(path) = &args.write_baseline {
        let recorded = BatchReport {
            recorded: Some(simgrasp::runs::batch::Recorded {
                simgrasp_version: env!("CARGO_PKG_VERSION").to_string(),
                reason: args.reason.clone().unwrap_or_default(),
            }),
            ..report.clone()
        };
        write_json(path, &recorded)?;
    }
    if let Some(path) = &args.junit {
        write_atomic(path, report.junit(gate.as_ref()).as_bytes())?;
    }
    if let Some(path) = &args.markdown {
        write_atomic(path, markdown.as_bytes())?;
    }
    if let Some(path) = &args.plot {
        write_png(
            path,
            &simgrasp::runs::batch::success_chart(records, ceilings)?,
        )?;
    }
    let media = media()?;
    if let Some(path) = &args.html {
        let png = simgrasp::util::fsutil::png_bytes(&simgrasp::runs::batch::success_chart(
            records, ceilings,
        )?)?;
        let page = simgrasp::runs::batch::html_report(
            "simgrasp batch report",
            &report,
            records,
            &png,
            &media,
        );
        write_atomic(path, page.as_bytes())?;
        println!(
            "report page written to {} ({:.1} MB)",
            path.display(),
            page.len() as f64 / 1e6
        );
    }
    let failures = gate.as_ref().map_or_else(Vec::new, |g| g.failures());
    for f in &failures {
        eprintln!("regression: {f}");
    }
    Ok(!failures.is_empty())
}

/// `batch --plan-power`: the trials per scene the gate needs (see docs/batch.md).
fn plan_power(args: &BatchArgs, inputs: &ReportInputs) -> Result<bool> {
    let drop = args.detect_drop.unwrap_or(0.3);
    if !(drop > 0.0 && drop <= 1.0) {
        return Err(simgrasp::Error::invalid(
            "detect-drop",
            format!("must be in (0, 1], found {drop}"),
        )
        .into());
    }
    let rates: Vec<(String, f64)> = match &inputs.baseline {
        Some(b) => b
            .scenes
            .iter()
            .map(|s| (s.scene.clone(), s.success_rate))
            .collect(),
        None => [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
            .iter()
            .map(|r| (format!("a scene at {:.0}%", 100.0 * r), *r))
            .collect(),
    };
    println!(
        "| scene | baseline rate | trials per scene, unpaired | trials per scene, paired (same trials rerun) |\n|---|---|---|---|"
    );
    for (scene, rate) in rates {
        let show = |n: Option<usize>| n.map_or_else(|| "-".to_string(), |n| n.to_string());
        let (unpaired, paired) = if rate >= drop - 1e-12 {
            simgrasp::runs::batch::trials_needed(rate, drop)
        } else {
            (None, None)
        };
        println!(
            "| {scene} | {:.0}% | {} | {} |",
            100.0 * rate,
            show(unpaired),
            show(paired)
        );
    }
    println!(
        "\nTo catch a drop of {:.0} points with {:.0}% power at p < {} (one-sided); `-`: the rate cannot fall that far.",
        100.0 * drop,
        100.0 * simgrasp::runs::batch::POWER,
        simgrasp::util::stats::REGRESSION_LEVEL
    );
    Ok(false)
}

/// `simgrasp batch`; true when a scene regressed against the baseline.
pub fn run(args: BatchArgs) -> Result<bool> {
    let inputs = report_inputs(&args.report)?;
    if args.plan_power {
        return plan_power(&args, &inputs);
    }
    let (Some(scene_dir), Some(results)) = (&args.scenes, &args.results) else {
        return Err(simgrasp::Error::invalid(
            "scenes",
            "--scenes and --results are needed to run a batch",
        )
        .into());
    };
    let shard = super::resolve_shard(args.shard)?;
    let (scenes, grippers) = load_library(scene_dir, args.gripper.as_deref())?;
    let config = BatchConfig {
        trials_per_scene: args.trials_per_scene as usize,
        policy: args.perturb,
        seed: args.seed,
        shard: (shard.index, shard.count),
        loop_config: simgrasp::runs::closed_loop::ClosedLoopConfig {
            screen: args.screen as usize,
            ..loop_config(1, args.projection)
        },
        view: args.view,
    };
    #[cfg(feature = "torch")]
    let predictor = choose_predictor(args.model.as_deref(), &args.script, args.predictor)?;
    #[cfg(not(feature = "torch"))]
    let predictor = args.predictor.build()?;
    let predictor = predictor.as_ref();
    let bar = progress_bar(plan(&scenes, &config).len(), "batch");
    let records = with_jobs(args.jobs, || {
        run_batch(&scenes, &grippers, predictor, &config, results, &|| {
            bar.inc(1)
        })
    })?;
    bar.finish_and_clear();
    let view_scenes: Vec<simgrasp::scene::LoadedScene> = scenes
        .iter()
        .map(|s| s.with_view(config.view))
        .collect::<simgrasp::Result<_>>()?;
    report(&records, &args.report, &inputs, || {
        with_jobs(args.jobs, || {
            batch_media(&args, &view_scenes, &grippers, predictor, &config, &records)
        })
    })
}

/// `--videos`, `--rerun` and the pictures `--html` shows: each failed trial (every one with
/// --videos-all) run again from its seed, recorded and drawn; returned by media stem when the
/// page needs them.
fn batch_media(
    args: &BatchArgs,
    scenes: &[simgrasp::scene::LoadedScene],
    grippers: &[simgrasp::gripper::GripperModel],
    predictor: &dyn simgrasp::predict::Predictor,
    config: &BatchConfig,
    records: &[TrialRecord],
) -> simgrasp::Result<HashMap<String, TrialMedia>> {
    #[cfg(feature = "rerun")]
    let rerun_dir = args.rerun.as_deref();
    #[cfg(not(feature = "rerun"))]
    let rerun_dir: Option<&std::path::Path> = None;
    let keep = args.report.html.is_some();
    if args.videos.is_none() && rerun_dir.is_none() && !keep {
        return Ok(HashMap::new());
    }
    for dir in args.videos.iter().map(PathBuf::as_path).chain(rerun_dir) {
        simgrasp::util::fsutil::create_dir_all(dir)?;
    }
    let chosen: Vec<&TrialRecord> = records
        .iter()
        .filter(|r| args.videos_all || !r.success)
        .collect();
    let bar = progress_bar(chosen.len(), "replays");
    let made = chosen
        .par_iter()
        .map(|record| -> simgrasp::Result<Option<(String, TrialMedia)>> {
            let Some(s) = scenes.iter().position(|s| s.scene.name == record.scene) else {
                return Ok(None);
            };
            let (varied, result) = simgrasp::runs::batch::rerun_trial(
                &scenes[s],
                &grippers[s],
                predictor,
                record,
                &config.loop_config,
            )?;
            let meshes = simgrasp::sim::TrialMeshes::new(&varied, &grippers[s])?;
            let media = simgrasp::runs::batch::trial_media(&varied, &meshes, record, &result)?;
            if media.reproduced == Some(false) {
                eprintln!(
                    "warning: {} #{} did not come to its recorded outcome ({}) when run again for its pictures",
                    record.scene, record.index, record.outcome
                );
            }
            if let Some(dir) = &args.videos {
                media.write(dir)?;
            }
            #[cfg(feature = "rerun")]
            if let (Some(dir), Some(a)) = (rerun_dir, result.attempts.first())
                && let (Some(p), Some(_)) = (&a.projection, &a.trial)
            {
                simgrasp::replay::record_rerun(
                    &dir.join(format!("{}.rrd", media.stem)),
                    &simgrasp::replay::RerunTrial {
                        name: &media.stem,
                        meshes: &meshes,
                        scene: &varied,
                        input: Some((&result.rgbd, &a.rectangle)),
                        grasp: &p.pose,
                        samples: &a.samples,
                        focus: 0,
                    },
                )?;
            }
            bar.inc(1);
            Ok(keep.then(|| (media.stem.clone(), media)))
        })
        .collect::<simgrasp::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(made.into_iter().flatten().collect())
}

/// `simgrasp merge`; true when a scene regressed against the baseline.
pub fn merge(args: MergeArgs) -> Result<bool> {
    if let Some(out) = &args.synth {
        let r = &args.report;
        let report_flags = [
            r.json.is_some(),
            r.junit.is_some(),
            r.markdown.is_some(),
            r.baseline.is_some(),
            r.write_baseline.is_some(),
            r.plot.is_some(),
            r.ceiling.is_some(),
            r.html.is_some(),
            !args.videos.is_empty(),
        ];
        if report_flags.into_iter().any(|set| set) {
            return Err(simgrasp::Error::invalid(
                "synth",
                "merge --synth joins synth folders; the report flags (--json, --junit, --markdown, --baseline, --write-baseline, --plot, --ceiling, --html, --videos) are for batch results",
            )
            .into());
        }
        super::synth::merge(out, &args.results)?;
        return Ok(false);
    }
    if args
        .results
        .first()
        .is_some_and(|p| super::bench::is_bench_results(p))
    {
        let r = &args.report;
        if r.write_baseline.is_some()
            || r.plot.is_some()
            || r.ceiling.is_some()
            || r.html.is_some()
            || !args.videos.is_empty()
        {
            return Err(simgrasp::Error::invalid(
                "results",
                "these are `bench` results: --write-baseline, --plot, --ceiling, --html and --videos are for batch results (a `bench --json` report is its baseline)",
            )
            .into());
        }
        let flags = super::bench::BenchReportArgs {
            json: r.json.clone(),
            junit: r.junit.clone(),
            markdown: r.markdown.clone(),
            baseline: r.baseline.clone(),
        };
        return super::bench::merge(&args.results, &flags);
    }
    let inputs = report_inputs(&args.report)?;
    let mut numbered = Vec::new();
    for path in &args.results {
        if !path.is_file() {
            return Err(simgrasp::Error::dataset(path, "no such results file").into());
        }
        for (line, r) in simgrasp::util::jsonl::read_numbered(path, "a trial record")? {
            numbered.push((path.clone(), line, r));
        }
    }
    simgrasp::runs::batch::check_same_batch(&numbered)?;
    let mut seen = std::collections::HashSet::new();
    let records: Vec<TrialRecord> = numbered
        .into_iter()
        .map(|(_, _, r)| r)
        .filter(|r| seen.insert(r.key()))
        .collect();
    report(&records, &args.report, &inputs, || {
        let mut media = HashMap::new();
        if args.report.html.is_some() {
            for r in records.iter().filter(|r| !r.success) {
                let stem = simgrasp::runs::batch::media_stem(r);
                if let Some(m) = TrialMedia::find(&args.videos, &stem)? {
                    media.insert(stem, m);
                }
            }
        }
        Ok(media)
    })
}

/// `simgrasp ceiling`.
pub fn ceiling(args: CeilingArgs) -> Result<()> {
    use simgrasp::runs::ceiling::{CeilingConfig, run_ceiling};
    let (scenes, grippers) = load_library(&args.scenes, args.gripper.as_deref())?;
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
        check_writable(path)?;
    }
    let bar = progress_bar(scenes.len() * config.trials_per_scene, "ceiling");
    let report = with_jobs(args.jobs, || {
        run_ceiling(&scenes, &grippers, &config, &|| bar.inc(1))
    })?;
    bar.finish_and_clear();
    print!("{}", report.markdown());
    if let Some(path) = &args.json {
        report.write_json(path)?;
    }
    Ok(())
}
