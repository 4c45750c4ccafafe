//! `simgrasp cornell-eval`: the rectangle metric on a Cornell-layout dataset, and, on a synth set
//! with `--physics`, both scores of the same predictions side by side.

use super::{PredictorArg, load_library, progress_bar};
use anyhow::{Context, Result};
use simgrasp::cornell::Dataset;
use simgrasp::cornell::SplitKind;
use simgrasp::predict::PredictionFiles;
#[cfg(feature = "torch")]
use simgrasp::predict::Predictor;
use simgrasp::runs::eval::{CornellEvalConfig, PredictionSource, cornell_eval};
use simgrasp::util::fsutil::{write_json, write_png};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CornellEvalArgs {
    /// The dataset folder: pcdNNNNr.png, pcdNNNNcpos.txt, pcdNNNNcneg.txt and depth
    /// (pcdNNNNd.tiff or the point cloud pcdNNNN.txt), flat or in subfolders 01..10.
    #[arg(long, value_name = "DIR")]
    pub dataset: PathBuf,
    /// How images are grouped into folds.
    #[arg(long, value_enum, default_value = "image")]
    pub split: SplitKind,
    /// Number of cross-validation folds.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub folds: u32,
    /// Seed of the fold shuffle.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The predictor to run on every image.
    #[arg(
        long,
        value_enum,
        default_value = "analytic",
        conflicts_with = "predictions"
    )]
    pub predictor: PredictorArg,
    /// A checkpoint folder (made by `simgrasp train`): scores the fold it held out, with the split,
    /// folds and seed recorded in it (those flags are then ignored). Or a TorchScript file (see the
    /// contract in docs/file-formats.md): scores every image.
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "CKPT_DIR|FILE", conflicts_with_all = ["predictions", "train"])]
    pub model: Option<PathBuf>,
    #[cfg(feature = "torch")]
    #[command(flatten)]
    pub script: super::learn::ScriptInputArgs,
    /// With a checkpoint folder: score every image, not only its held-out fold.
    #[cfg(feature = "torch")]
    #[arg(long, requires = "model")]
    pub all_images: bool,
    /// Half precision for --model or --train's networks: float16 on CUDA, bfloat16 on the CPU.
    #[cfg(feature = "torch")]
    #[arg(long)]
    pub half: bool,
    /// Cross-validate a network: train one per fold on the other folds (the --arch, --backbone,
    /// --epochs ... flags), score each on its held-out fold, and report mean +- std accuracy and fps,
    /// as the paper's Tables I and II.
    #[cfg(feature = "torch")]
    #[arg(long, conflicts_with = "predictions")]
    pub train: bool,
    /// With --train: where the per-fold checkpoints go (fold-K/ each; existing ones resume).
    /// Default: out/checkpoints/ARCH-BACKBONE-SPLIT-sSEED.
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "DIR", requires = "train")]
    pub checkpoints: Option<PathBuf>,
    #[cfg(feature = "torch")]
    #[command(flatten)]
    pub recipe: super::learn::RecipeArgs,
    /// On a set made by `simgrasp synth`: also try each image's top prediction in physics, in the
    /// scene it was rendered from (this folder must be the scene library the set was made from),
    /// and report both scores side by side with their 2 x 2 agreement table.
    #[arg(long, value_name = "SCENES_DIR")]
    pub physics: Option<PathBuf>,
    /// With --physics: how the rectangles become gripper poses.
    #[command(flatten)]
    pub projection: super::ProjectionArgs,
    /// Score rectangles made elsewhere: PRED_DIR/**/pcdNNNNpred.txt, 4 lines of `x y` per
    /// rectangle (the cpos.txt format), best first. An image without a file counts as a miss.
    #[arg(long, value_name = "PRED_DIR")]
    pub predictions: Option<PathBuf>,
    /// An image hits when any of its first K predictions hits.
    #[arg(long = "top", value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub top_k: u32,
    /// Write this run's predictions (pcdNNNNpred.txt; not with --predictions), overlay pictures
    /// (pcdNNNNoverlay.png and the sheet overlays.png) and report.json here.
    #[arg(long, value_name = "OUT_DIR")]
    pub out: Option<PathBuf>,
    /// Write the report as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// A CI floor: exit 1 when the pooled accuracy is below this fraction (after writing the
    /// reports).
    #[arg(long, value_name = "FRACTION")]
    pub min_accuracy: Option<f64>,
    /// A CI pin for a deterministic predictor: exit 1 when the number of images that hit is not
    /// exactly this (after writing the reports).
    #[arg(long, value_name = "N")]
    pub expect_hits: Option<usize>,
}

/// `simgrasp cornell-eval`; true when a --min-accuracy or --expect-hits check failed.
pub fn run(args: CornellEvalArgs) -> Result<bool> {
    let dataset = Dataset::open(&args.dataset)?;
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
    let networks = eval_networks(&args, &dataset, &mut config)?;
    let predictor = args.predictor.build()?;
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
        None => PredictionSource::Predictor(predictor.as_ref()),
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
    print!("{}", report.table());
    let mut value = serde_json::to_value(&report).context("serialising the report")?;
    if let Some(dir) = &args.out {
        write_png(&dir.join("folds.png"), &report.fold_chart()?)?;
    }
    if let Some(scenes) = &args.physics {
        let (library, grippers) = load_library(scenes, None)?;
        let physics = simgrasp::runs::eval::physical_scores(
            &report,
            &args.dataset,
            &library,
            &grippers,
            &args.projection.config(),
        )?;
        print!("{}", physics.text());
        if let Some(dir) = &args.out {
            let (agreement, by_scene) = physics.charts(&report.predictor)?;
            write_png(&dir.join("agreement.png"), &agreement)?;
            write_png(&dir.join("lift_by_scene.png"), &by_scene)?;
        }
        value["physics"] = serde_json::to_value(&physics).context("serialising the report")?;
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
    let mut failed = false;
    if let Some(floor) = args.min_accuracy {
        let accuracy = report.accuracy.unwrap_or(0.0);
        if accuracy < floor {
            eprintln!(
                "check failed: accuracy {:.1}% ({} of {}) is below the floor of {:.1}% (--min-accuracy)",
                100.0 * accuracy,
                report.hits,
                report.images_scored,
                100.0 * floor
            );
            failed = true;
        }
    }
    if let Some(expected) = args.expect_hits
        && report.hits != expected
    {
        eprintln!(
            "check failed: {} of {} images hit, expected exactly {expected} (--expect-hits): the predictor's results changed",
            report.hits, report.images_scored
        );
        failed = true;
    }
    Ok(failed)
}

#[cfg(feature = "torch")]
/// The networks `cornell-eval` scores: per fold (`--train`, or a checkpoint's held-out fold) or
/// one for every image (a TorchScript file, `--all-images`).
pub struct EvalNetworks {
    per_fold: Vec<Option<Box<dyn Predictor>>>,
    everything: Option<Box<dyn Predictor>>,
    label: String,
}

#[cfg(feature = "torch")]
impl EvalNetworks {
    pub fn source(&self) -> simgrasp::runs::eval::PredictionSource<'_> {
        use simgrasp::runs::eval::PredictionSource;
        match &self.everything {
            Some(p) => PredictionSource::Predictor(p.as_ref()),
            None => PredictionSource::PerFold {
                predictors: self.per_fold.iter().map(|p| p.as_deref()).collect(),
                label: self.label.clone(),
            },
        }
    }
}

#[cfg(feature = "torch")]
/// Loads or trains what `cornell-eval` was asked to score; `None` when it scores no network.
/// A checkpoint's split, folds and seed replace the flags in `config`.
pub fn eval_networks(
    args: &CornellEvalArgs,
    dataset: &Dataset,
    config: &mut simgrasp::runs::eval::CornellEvalConfig,
) -> Result<Option<EvalNetworks>> {
    use simgrasp::predict::learned::NetPredictor;
    if args.train {
        let recipe = &args.recipe;
        let probe = recipe.config(config.split, config.folds, 0, config.seed, PathBuf::new());
        let name = probe.model.label();
        let root = args.checkpoints.clone().unwrap_or_else(|| {
            let split = match config.split {
                SplitKind::Image => "image",
                SplitKind::Object => "object",
            };
            PathBuf::from(format!("out/checkpoints/{name}-{split}-s{}", config.seed))
        });
        let mut per_fold = Vec::new();
        for k in 0..config.folds {
            let dir = root.join(format!("fold-{k}"));
            let fold_config =
                recipe.config(config.split, config.folds, k, config.seed, dir.clone());
            super::train::train_one(dataset, &fold_config, &format!("fold {k}/{}", config.folds))?;
            per_fold.push(Some(Box::new(simgrasp::predict::learned::with_reading(
                NetPredictor::load(&dir, recipe.device, args.half)?,
                args.script.reading(),
            )) as Box<dyn Predictor>));
        }
        tracing::info!("checkpoints in {}", root.display());
        return Ok(Some(EvalNetworks {
            per_fold,
            everything: None,
            label: format!("{name} (trained per fold)"),
        }));
    }
    let Some(path) = &args.model else {
        return Ok(None);
    };
    if !path.is_dir() || args.all_images {
        return Ok(Some(EvalNetworks {
            per_fold: Vec::new(),
            everything: Some(super::learn::load_model(
                path,
                args.recipe.device,
                args.half,
                &args.script,
            )?),
            label: String::new(),
        }));
    }
    let network = simgrasp::predict::learned::with_reading(
        NetPredictor::load(path, args.recipe.device, args.half)?,
        args.script.reading(),
    );
    let t = network.meta().training.clone();
    let names: Vec<String> = dataset.entries().iter().map(|e| e.name.clone()).collect();
    if simgrasp::predict::learned::dataset_hash(&names) != t.dataset_hash {
        tracing::warn!(
            "{} is not the dataset {} was trained on ({} images there): its fold {} here may hold training images",
            dataset.root().display(),
            path.display(),
            t.dataset_images,
            t.fold
        );
    }
    tracing::info!(
        "scoring held-out fold {} of {} ({:?} split, seed {}) as recorded in the checkpoint",
        t.fold,
        t.folds,
        t.split,
        t.seed
    );
    config.split = t.split;
    config.folds = t.folds;
    config.seed = t.seed;
    let label = network.name().to_string();
    let mut per_fold: Vec<Option<Box<dyn Predictor>>> = (0..t.folds).map(|_| None).collect();
    per_fold[t.fold] = Some(Box::new(network));
    Ok(Some(EvalNetworks {
        per_fold,
        everything: None,
        label,
    }))
}
