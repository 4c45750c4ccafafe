//! The `simgrasp` command line: a thin layer that turns flags into the library's config structs,
//! shows progress, prints reports and maps errors to exit codes (2: bad input, 1: other failure).

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use simgrasp::cornell::{Dataset, SplitKind};
use simgrasp::eval::{CornellEvalConfig, PredictionSource, cornell_eval};
use simgrasp::fsutil::write_atomic;
use simgrasp::predictor::{AnalyticPredictor, CenterPredictor, PredictionFiles, Predictor};
use std::path::PathBuf;
use std::process::ExitCode;

/// simgrasp: learned robotic grasp detection in the loop with physics.
///
/// Scores grasp predictors two ways: the Cornell rectangle metric, and (in later releases)
/// physical lift success in simulation.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Score grasp rectangles on a Cornell-layout dataset with the rectangle metric.
    ///
    /// A prediction hits when its angle is within 30 degrees of some positive ground-truth
    /// rectangle and their Jaccard index exceeds 0.25. Every label file is read and checked first;
    /// a non-learned predictor or --predictions scores every image once, and the folds group the
    /// report. Prints a table per fold with mean +- std.
    CornellEval(CornellEvalArgs),
    /// Show the build, libtorch and device information.
    Info,
}

#[derive(Clone, Copy, ValueEnum)]
enum SplitArg {
    /// Images shuffled into folds (seeded).
    Image,
    /// All images of an object in one fold (object ids from z.txt; without it, contiguous id blocks).
    Object,
}

#[derive(Clone, Copy, ValueEnum)]
enum PredictorArg {
    /// A fixed rectangle at the image centre: the chance row.
    Center,
    /// A depth-geometry baseline: the blob above the support surface, grasped across its minor axis.
    Analytic,
}

#[derive(clap::Args)]
struct CornellEvalArgs {
    /// The dataset folder: pcdNNNNr.png, pcdNNNNcpos.txt, pcdNNNNcneg.txt and depth
    /// (pcdNNNNd.tiff or the point cloud pcdNNNN.txt), flat or in subfolders 01..10.
    #[arg(long, value_name = "DIR")]
    dataset: PathBuf,
    /// How images are grouped into folds.
    #[arg(long, value_enum, default_value = "image")]
    split: SplitArg,
    /// Number of cross-validation folds.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    folds: u32,
    /// Seed of the fold shuffle.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The predictor to run on every image.
    #[arg(
        long,
        value_enum,
        default_value = "analytic",
        conflicts_with = "predictions"
    )]
    predictor: PredictorArg,
    /// Score rectangles made elsewhere: PRED_DIR/**/pcdNNNNpred.txt, 4 lines of `x y` per
    /// rectangle (the cpos.txt format), best first. An image without a file counts as a miss.
    #[arg(long, value_name = "PRED_DIR")]
    predictions: Option<PathBuf>,
    /// An image hits when any of its first K predictions hits.
    #[arg(long = "top", value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    top_k: u32,
    /// Write this run's predictions (pcdNNNNpred.txt; not with --predictions), overlay pictures
    /// (pcdNNNNoverlay.png and the sheet overlays.png) and report.json here.
    #[arg(long, value_name = "OUT_DIR")]
    out: Option<PathBuf>,
    /// Write the report as JSON to this file.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

fn progress_bar(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

fn cornell_eval_command(args: CornellEvalArgs) -> Result<()> {
    let dataset = Dataset::open(&args.dataset)?;
    let counts = dataset.label_counts();
    tracing::info!(
        images = counts.images,
        positive = counts.positive,
        negative = counts.negative,
        dropped_nan = counts.dropped_non_finite,
        "dataset read and checked"
    );
    let center = CenterPredictor::default();
    let analytic = AnalyticPredictor::default();
    let source = match &args.predictions {
        Some(dir) => {
            let files = PredictionFiles::read(dir)?;
            tracing::info!(files = files.len(), "prediction files read");
            PredictionSource::Files {
                files,
                label: format!("predictions:{}", dir.display()),
            }
        }
        None => PredictionSource::Predictor(match args.predictor {
            PredictorArg::Center => &center as &dyn Predictor,
            PredictorArg::Analytic => &analytic,
        }),
    };
    let config = CornellEvalConfig {
        split: match args.split {
            SplitArg::Image => SplitKind::Image,
            SplitArg::Object => SplitKind::Object,
        },
        folds: args.folds as usize,
        seed: args.seed,
        top_k: args.top_k as usize,
        out_dir: args.out.clone(),
        ..Default::default()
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
    let json = serde_json::to_string_pretty(&report).context("serialising the report")?;
    if let Some(dir) = &args.out {
        write_atomic(&dir.join("report.json"), json.as_bytes())?;
        println!(
            "predictions, overlays and report.json written to {}",
            dir.display()
        );
    }
    if let Some(path) = &args.json {
        write_atomic(path, json.as_bytes())?;
    }
    Ok(())
}

fn info_command() -> Result<()> {
    println!("simgrasp {}", env!("CARGO_PKG_VERSION"));
    println!("rayon threads: {}", rayon::current_num_threads());
    #[cfg(feature = "torch")]
    println!("{}", simgrasp::torch::describe());
    #[cfg(not(feature = "torch"))]
    println!("libtorch: not built in (the `torch` feature is off)");
    Ok(())
}

fn main() -> ExitCode {
    // libtorch's CUDA part is loaded by simgrasp::torch on first use, not here: commands that never
    // touch a tensor start without it.
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::CornellEval(args) => cornell_eval_command(args),
        Command::Info => info_command(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            let user_input = error.chain().any(|cause| {
                cause
                    .downcast_ref::<simgrasp::Error>()
                    .is_some_and(|e| e.is_user_input())
            });
            ExitCode::from(if user_input { 2 } else { 1 })
        }
    }
}
