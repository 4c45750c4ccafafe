//! `simgrasp batch`, `merge` and `ceiling`: perturbed closed-loop trials over a scene library, their
//! reports (and the baseline check), and each scene's ceiling.

use super::progress_bar;
use anyhow::Result;
use simgrasp::gripper::load_scene_library;
use simgrasp::predict::PredictorKind;
use simgrasp::runs::batch::{BatchConfig, MediaRequest, TrialMedia};
use simgrasp::runs::batch::{TrialRecord, plan, run_batch};
use simgrasp::runs::batch_reports::{ReportFiles, ReportInputs};
use simgrasp::runs::flags::{BatchFlags, CeilingFlags, MergeFlags};
use std::collections::HashMap;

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
pub fn run(args: BatchFlags) -> Result<bool> {
    args.paths().check()?;
    let mut inputs = args.report.read_inputs()?;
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
    let planned = plan(&scenes, &config)?;
    if let Some((path, rival)) = &inputs.rival {
        let keys: Vec<_> = (planned.iter())
            .map(|p| (scenes[p.scene].scene.name.clone(), p.index, p.seed))
            .collect();
        simgrasp::runs::batch::check_pairs(&keys, rival, path)?;
    }
    let bar = progress_bar(planned.len(), "batch");
    let records = args.jobs.run(|| {
        run_batch(&scenes, &grippers, predictor, &config, results, &|| {
            bar.inc(1)
        })
    })?;
    bar.finish_and_clear();
    // The pool's threads, as the trials ran.
    inputs.machine = Some(
        args.jobs
            .run(|| Ok(simgrasp::runs::machine::Machine::this()))?,
    );
    let view_scenes: Vec<simgrasp::scene::LoadedScene> = scenes
        .iter()
        .map(|s| s.with_view(config.view))
        .collect::<simgrasp::Result<_>>()?;
    let request = MediaRequest {
        videos: args.videos.as_deref(),
        rerun: args.rerun.as_deref(),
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
pub fn merge(args: MergeFlags) -> Result<bool> {
    args.paths().check()?;
    let mut given = args.report.given();
    if !args.videos.is_empty() {
        given.push("--videos");
    }
    if args.partial {
        given.push("--partial");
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
        let bench_flags = [
            "--json",
            "--junit",
            "--markdown",
            "--baseline",
            "--write-baseline",
            "--partial",
        ];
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
            write_baseline: r.write_baseline.clone(),
            reason: r.reason.clone(),
        };
        return super::bench::merge(&args.results, &files, args.partial);
    }
    let mut inputs = args.report.read_inputs()?;
    let merged = simgrasp::runs::batch::merge_shard_results(&args.results)?;
    inputs.note = partial_note(&merged, args.partial)?;
    let records = merged.records;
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

/// What `merge` says of a batch it has not all of: exit 2 naming what is missing, or with
/// `--partial` the line the report opens with; a note when the records carry no plan.
fn partial_note(merged: &simgrasp::runs::batch::Merged, partial: bool) -> Result<Option<String>> {
    if merged.unplanned > 0 {
        eprintln!(
            "note: {} record(s) were written before records carried their batch's plan (2026-12-24): what is missing cannot be told",
            merged.unplanned
        );
    }
    super::missing_note(merged.missing.as_ref().map(|m| m.line()), "batch", partial)
}

/// `simgrasp ceiling`.
pub fn ceiling(args: CeilingFlags) -> Result<()> {
    args.paths().check()?;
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
