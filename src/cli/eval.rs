//! `simgrasp cornell-eval`: the rectangle metric on a Cornell-layout dataset, and, on a synth set
//! with `--physics`, both scores of the same predictions side by side.

use super::progress_bar;
use anyhow::{Context, Result};
use simgrasp::cornell::Dataset;
use simgrasp::predict::{PredictionFiles, PredictorKind};
use simgrasp::runs::eval::{CornellEvalConfig, PredictionSource, cornell_eval};
use simgrasp::runs::flags::CornellEvalFlags;
use simgrasp::util::fsutil::{write_json, write_png};

/// `simgrasp cornell-eval`; true when a --min-accuracy or --expect-hits check failed.
pub fn run(args: CornellEvalFlags) -> Result<bool> {
    (args.predictor).refuse_with("--predictions", args.predictions.is_some())?;
    check_outputs(&args)?;
    let dataset = Dataset::open(&args.dataset)?;
    // The scene library --physics tries the predictions in, loaded before any image is scored.
    let physics_library = match &args.physics {
        Some(scenes) => Some(simgrasp::gripper::load_scene_library(scenes, None)?),
        None => None,
    };
    let counts = dataset.label_counts();
    tracing::info!(
        images = counts.images,
        positive = counts.positive,
        negative = counts.negative,
        dropped_nan = counts.dropped_non_finite,
        dropped_zero_area = counts.dropped_zero_area,
        "dataset read and checked"
    );
    #[cfg_attr(not(feature = "torch"), allow(unused_mut))]
    let mut config = CornellEvalConfig {
        split: args.split,
        folds: args.folds as usize,
        seed: args.seed,
        top_k: args.top_k as usize,
        out_dir: args.out.clone(),
        ..Default::default()
    };
    #[cfg(feature = "torch")]
    let networks = simgrasp::runs::eval::eval_networks(
        &args.network,
        &args.predictor,
        &dataset,
        &mut config,
        &mut |fold, label| super::train::train_one(&dataset, None, fold, label),
    )?;
    let fallback;
    let source = match &args.predictions {
        Some(dir) => {
            let files = PredictionFiles::read(dir)?;
            tracing::info!(files = files.len(), "prediction files read");
            PredictionSource::Files {
                files,
                label: format!("predictions:{}", dir.display()),
            }
        }
        #[cfg(feature = "torch")]
        None if networks.is_some() => networks.as_ref().expect("checked").source(),
        None => {
            fallback = args.predictor.load(PredictorKind::Analytic)?;
            PredictionSource::Predictor(fallback.as_ref())
        }
    };
    let bar = progress_bar(dataset.entries().len(), "cornell-eval");
    let report = cornell_eval(&dataset, &source, &config, &|| bar.inc(1))?;
    bar.finish_and_clear();
    if report.object_grouping == simgrasp::cornell::ObjectGrouping::ContiguousIds {
        tracing::warn!(
            "no z.txt object mapping in {}: object-wise folds are contiguous blocks of image ids",
            args.dataset.display()
        );
    }
    write_reports(&args, &report, physics_library.as_ref())?;
    let failed = report.failed_checks(args.min_accuracy, args.expect_hits);
    for check in &failed {
        eprintln!("check failed: {check}");
    }
    Ok(!failed.is_empty())
}

/// Prints the table and writes --out's chart and report.json and --json (with --physics, both
/// scores in them).
fn write_reports(
    args: &CornellEvalFlags,
    report: &simgrasp::runs::eval::Report,
    physics_library: Option<&PhysicsLibrary>,
) -> Result<()> {
    print!("{}", report.table());
    let mut value = serde_json::to_value(report).context("serialising the report")?;
    if let Some(dir) = &args.out {
        write_png(&dir.join("folds.png"), &report.fold_chart()?)?;
    }
    if let Some((library, grippers)) = physics_library {
        value["physics"] = physics(args, library, grippers, report)?;
    }
    if let Some(dir) = &args.out {
        write_json(&dir.join("report.json"), &value)?;
        println!(
            "predictions, overlays and report.json written to {}",
            dir.display()
        );
    }
    if let Some(path) = &args.json {
        write_json(path, &value)?;
    }
    Ok(())
}

/// The scenes `--physics` tries predictions in, with their grippers.
type PhysicsLibrary = (
    Vec<simgrasp::scene::LoadedScene>,
    Vec<simgrasp::gripper::GripperModel>,
);

/// `--physics`: each image's top prediction tried in the scene it was rendered from; prints the
/// two scores side by side, draws their charts into --out; the JSON of it.
fn physics(
    args: &CornellEvalFlags,
    library: &[simgrasp::scene::LoadedScene],
    grippers: &[simgrasp::gripper::GripperModel],
    report: &simgrasp::runs::eval::Report,
) -> Result<serde_json::Value> {
    let projection = args.projection.config();
    let physics = simgrasp::runs::eval::physical_scores(
        report,
        &args.dataset,
        library,
        grippers,
        &projection,
    )?;
    print!("{}", physics.text());
    if let Some(dir) = &args.out {
        let (agreement, by_scene) = physics.charts(&report.predictor)?;
        write_png(&dir.join("agreement.png"), &agreement)?;
        write_png(&dir.join("lift_by_scene.png"), &by_scene)?;
    }
    serde_json::to_value(&physics).context("serialising the report")
}

/// Before any image is scored: what it reads and writes ([`CornellEvalFlags::paths`]), and --out
/// can be a folder.
fn check_outputs(args: &CornellEvalFlags) -> Result<()> {
    if let Some(dir) = &args.out {
        simgrasp::util::fsutil::check_folder_makeable(dir)?;
    }
    Ok(args.paths().check()?)
}
