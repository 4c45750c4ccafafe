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

#[cfg(feature = "torch")]
#[path = "cli/learn.rs"]
mod learn;

/// simgrasp: learned robotic grasp detection in the loop with physics.
///
/// Scores grasp predictors two ways: the Cornell rectangle metric (cornell-eval), and physical
/// lift success of a URDF gripper in rapier3d (trial), on scenes rendered headless with wgpu
/// (render).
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
    /// Run one physics trial: place the gripper at a 7-D grasp, close, lift and hold.
    ///
    /// The scene settles; the open gripper appears back along the approach axis, approaches,
    /// closes under its force limit, lifts by the scene's lift height and holds. Prints the
    /// outcome (success, dropped, slipped, missed, collision_on_approach, unreachable,
    /// physics_unstable) and the measured figures. Exits 0 whenever the trial ran, whatever its
    /// outcome; 2 on bad input.
    Trial(TrialArgs),
    /// Render a scene's RGB-D image from its camera, after the objects have settled.
    ///
    /// Writes rgb.png, depth.tiff (float32 camera-frame Z in metres, NaN = no reading), depth.png
    /// (16-bit millimetres, for viewing) and camera.json; or, with --cornell-id, pcdNNNNr.png and
    /// pcdNNNNd.tiff in the layout cornell-eval reads. Headless: Vulkan (Mesa's lavapipe without a
    /// GPU) or GL.
    Render(RenderArgs),
    /// Run perturbed closed-loop trials over a folder of scenes: a physics-validated regression run.
    ///
    /// Each trial perturbs its scene (seeded per trial), renders it, predicts, projects the best
    /// rectangle and tries it. Each finished trial is appended to the JSONL results file, so a killed
    /// batch resumes and a finished one adds nothing. Prints a Markdown table; writes JSON, JUnit and
    /// Markdown reports; with --baseline, exits 1 when a scene's success rate is significantly below
    /// the baseline's (one-sided two-proportion z-test, p < 0.01).
    Batch(BatchArgs),
    /// Train a grasp network on a Cornell-layout dataset, one fold held out for validation.
    ///
    /// The paper's two-stage recipe: stage 1 (--epochs) trains the head with the backbones frozen
    /// when --backbone-weights are given (everything trains without them); stage 2
    /// (--finetune-epochs) fine-tunes everything at a lower rate, halved on plateau. SGD, momentum
    /// 0.9, weight decay 1e-6. After every epoch: validation loss and accuracy, and the checkpoint
    /// (written atomically). Run it again on the same --out to resume.
    #[cfg(feature = "torch")]
    Train(learn::TrainArgs),
    /// Run a trained network (or a TorchScript file) on one RGB-D image: print its rectangles and
    /// draw them.
    #[cfg(feature = "torch")]
    Predict(learn::PredictArgs),
    /// Make physics-labelled grasp data in the Cornell layout from randomised scenes.
    ///
    /// Each image: a scene of the library with its objects moved, turned, recoloured and their
    /// friction and mass varied, and the camera moved (ranges in the README); rendered; candidate
    /// rectangles (antipodal from the depth, plus random ones) each tried in physics: lifted =
    /// cpos, else cneg. Writes folders of 100 (pcdNNNNr.png, d.tiff, cpos.txt, cneg.txt,
    /// camera.json), z.txt (object id = library scene) and synth.jsonl (resumes a killed run).
    Synth(SynthArgs),
    /// Combine the results files of several shards into one report.
    Merge(MergeArgs),
    /// Measure each scene's ceiling: in every perturbed trial, try many candidate rectangles
    /// (antipodal pairs, wall and rim pinches, random) through the same projection and physics.
    ///
    /// Reports per scene the fraction of trials in which some rectangle lifts the object, and the
    /// best rectangle found; the trials are those of `batch` with the same --seed, --perturb and
    /// --view. Give the JSON to `batch --ceiling` to show each ceiling beside a predictor's rate.
    Ceiling(CeilingArgs),
    /// Show the build, libtorch and device information.
    Info,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum SplitArg {
    /// Images shuffled into folds (seeded).
    Image,
    /// All images of an object in one fold (object ids from z.txt; without it, contiguous id blocks).
    Object,
}

impl From<SplitArg> for SplitKind {
    fn from(s: SplitArg) -> Self {
        match s {
            SplitArg::Image => SplitKind::Image,
            SplitArg::Object => SplitKind::Object,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum PredictorArg {
    /// A fixed rectangle at the image centre: the chance row.
    Center,
    /// A depth-geometry baseline: the blob above the support surface, grasped across its minor axis.
    Analytic,
}

#[derive(Clone, Copy, ValueEnum)]
enum ApproachArg {
    /// Straight down, along the support plane's normal (world -Z).
    SupportNormal,
    /// Along the camera's optical axis, rotated by the rectangle's angle about it.
    OpticalAxis,
}

#[derive(Clone, Copy, ValueEnum)]
enum ViewArg {
    /// Straight down from about 0.6 m above the table (the field's benchmark view).
    Top,
    /// From the front and above (the library's original view).
    Tilted,
}

impl From<ViewArg> for simgrasp::scene::View {
    fn from(v: ViewArg) -> Self {
        match v {
            ViewArg::Top => simgrasp::scene::View::Top,
            ViewArg::Tilted => simgrasp::scene::View::Tilted,
        }
    }
}

impl PredictorArg {
    /// The predictor this flag names.
    fn build(self) -> Box<dyn Predictor> {
        match self {
            PredictorArg::Center => Box::new(CenterPredictor::default()),
            PredictorArg::Analytic => Box::new(AnalyticPredictor::default()),
        }
    }
}

/// The predictor for `--model` (a checkpoint folder or a TorchScript file) or else `--predictor`.
fn choose_predictor(
    model: Option<&std::path::Path>,
    arg: PredictorArg,
) -> Result<Box<dyn Predictor>> {
    let Some(path) = model else {
        return Ok(arg.build());
    };
    #[cfg(feature = "torch")]
    {
        learn::load_model(path, learn::DeviceArg::Auto, false)
    }
    #[cfg(not(feature = "torch"))]
    {
        Err(simgrasp::Error::invalid(
            "--model",
            format!(
                "{}: this simgrasp was built without libtorch (the `torch` feature)",
                path.display()
            ),
        )
        .into())
    }
}

impl From<ApproachArg> for simgrasp::grasp::Approach {
    fn from(a: ApproachArg) -> Self {
        match a {
            ApproachArg::OpticalAxis => simgrasp::grasp::Approach::OpticalAxis,
            ApproachArg::SupportNormal => simgrasp::grasp::Approach::SupportNormal,
        }
    }
}

/// The closed loop's settings from the flags.
fn loop_config(top_k: usize, approach: ApproachArg) -> simgrasp::closed_loop::ClosedLoopConfig {
    simgrasp::closed_loop::ClosedLoopConfig {
        top_k,
        projection: simgrasp::grasp::ProjectionConfig {
            approach: approach.into(),
            ..Default::default()
        },
    }
}

#[derive(clap::Args)]
pub(crate) struct CornellEvalArgs {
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
    /// A checkpoint folder (made by `simgrasp train`): scores the fold it held out, with the split,
    /// folds and seed recorded in it (those flags are then ignored). Or a TorchScript file (see the
    /// README's contract): scores every image.
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "CKPT_DIR|FILE", conflicts_with_all = ["predictions", "train"])]
    model: Option<PathBuf>,
    /// With a checkpoint folder: score every image, not only its held-out fold.
    #[cfg(feature = "torch")]
    #[arg(long, requires = "model")]
    all_images: bool,
    /// Half precision for --model or --train's networks (CUDA only).
    #[cfg(feature = "torch")]
    #[arg(long)]
    half: bool,
    /// Cross-validate a network: train one per fold on the other folds (the --arch, --backbone,
    /// --epochs ... flags), score each on its held-out fold, and report mean +- std accuracy and fps,
    /// as the paper's Tables I and II.
    #[cfg(feature = "torch")]
    #[arg(long, conflicts_with = "predictions")]
    train: bool,
    /// With --train: where the per-fold checkpoints go (fold-K/ each; existing ones resume).
    /// Default: out/checkpoints/ARCH-BACKBONE-SPLIT-sSEED.
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "DIR", requires = "train")]
    checkpoints: Option<PathBuf>,
    #[cfg(feature = "torch")]
    #[command(flatten)]
    recipe: learn::RecipeArgs,
    /// On a set made by `simgrasp synth`: also try each image's top prediction in physics, in the
    /// scene it was rendered from (this folder must be the scene library the set was made from),
    /// and report both scores side by side with their 2 x 2 agreement table.
    #[arg(long, value_name = "SCENES_DIR")]
    physics: Option<PathBuf>,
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

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("which").args(["grasp", "grasp_quat", "reference"])))]
struct TrialArgs {
    /// The scene file (RON), e.g. scenes/mug.ron.
    #[arg(long, value_name = "FILE")]
    scene: PathBuf,
    /// The tool-frame pose and opening: "x,y,z,roll,pitch,yaw,opening_m" (world frame, metres,
    /// radians; rpy as in URDF, fixed axes X then Y then Z: roll = pi points the approach straight
    /// down). The tool frame: midway between the fingertips, +Z approach, +X closing.
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    grasp: Option<String>,
    /// The same with a quaternion: "x,y,z,qx,qy,qz,qw,opening_m".
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    grasp_quat: Option<String>,
    /// Run the scene's reference grasp of this name (and report whether it did what it expects).
    #[arg(long, value_name = "NAME")]
    reference: Option<String>,
    /// Without --grasp, --grasp-quat or --reference: the predictor that looks at the rendered scene.
    #[arg(long, value_enum, default_value = "analytic", conflicts_with = "which")]
    predictor: PredictorArg,
    /// Without a given grasp: a TorchScript grasp network instead of --predictor (input [1, 4, H, W]:
    /// RGB in [0, 1] and depth in metres; output [N, 5] rectangles, best first; see the README).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["which", "predictor"])]
    model: Option<PathBuf>,
    /// Without a given grasp: try the K best rectangles in turn, each in a fresh copy of the scene.
    #[arg(long = "top", value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "which")]
    top_k: u32,
    /// Without a given grasp: how the gripper approaches the projected grasp.
    #[arg(
        long,
        value_enum,
        default_value = "support-normal",
        conflicts_with = "which"
    )]
    approach: ApproachArg,
    /// Without a given grasp: the scene's view the predictor looks from.
    #[arg(long, value_enum, default_value = "top")]
    view: ViewArg,
    /// Without a given grasp: write the RGB-D input, the predicted rectangles drawn on it, a plot of
    /// the object's height over each trial and the JSON here.
    #[arg(long, value_name = "DIR", conflicts_with = "which")]
    out: Option<PathBuf>,
    /// Write the outcome and figures as JSON (inputs and results only: two runs write the same bytes).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write one JSON line per 1/60 s of simulated time: time, phase, tool pose and opening, object poses.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    /// Vary the scene first as a batch does: none or standard (see `batch --help`).
    #[arg(long, default_value = "none")]
    perturb: String,
    /// The perturbation's seed (a batch trial's recorded seed reruns it alone, bit for bit).
    #[arg(long, default_value_t = 0, requires = "perturb")]
    seed: u64,
}

#[derive(clap::Args)]
struct ReportArgs {
    /// Write the report as JSON (usable later as --baseline).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write JUnit XML, one test case per scene (failed when the scene regressed).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Write the Markdown table (for a pull-request comment).
    #[arg(long, value_name = "FILE")]
    markdown: Option<PathBuf>,
    /// A previous --json report: exit 1 when a scene is significantly worse than it.
    #[arg(long, value_name = "FILE")]
    baseline: Option<PathBuf>,
    /// Draw the success rate by scene as a PNG, one bar per predictor in the results (and the
    /// ceiling's, with --ceiling).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// A `simgrasp ceiling --json` report: show each scene's ceiling beside its success rate.
    #[arg(long, value_name = "FILE")]
    ceiling: Option<PathBuf>,
}

#[derive(clap::Args)]
struct BatchArgs {
    /// The folder of scene files (*.ron).
    #[arg(long, value_name = "DIR")]
    scenes: PathBuf,
    /// Trials per scene.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    trials_per_scene: u32,
    /// How each trial varies its scene: none, or standard (objects +-1 cm, +-15 deg, friction and
    /// mass x[0.8, 1.2], camera +-1 cm).
    #[arg(long, default_value = "standard")]
    perturb: String,
    /// The batch seed; each trial's own seed derives from it and is recorded.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    jobs: Option<usize>,
    /// The predictor.
    #[arg(long, value_enum, default_value = "analytic")]
    predictor: PredictorArg,
    /// A TorchScript grasp network instead of --predictor (the contract is in the README).
    #[arg(long, value_name = "FILE", conflicts_with = "predictor")]
    model: Option<PathBuf>,
    /// How the gripper approaches the projected grasps.
    #[arg(long, value_enum, default_value = "support-normal")]
    approach: ApproachArg,
    /// The scenes' view the predictor looks from.
    #[arg(long, value_enum, default_value = "top")]
    view: ViewArg,
    /// The JSONL results file: one line per finished trial, appended; an existing file resumes.
    #[arg(long, value_name = "FILE")]
    results: PathBuf,
    /// Run only shard I of N (0-based): the trials whose position in the batch is I modulo N.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    #[command(flatten)]
    report: ReportArgs,
}

#[derive(clap::Args)]
struct SynthArgs {
    /// The scene library: a folder of *.ron scene files.
    #[arg(long, value_name = "DIR")]
    scenes: PathBuf,
    /// Images to write (exactly; ids pcd0100 onwards).
    #[arg(long, value_name = "N")]
    images: usize,
    /// Candidate rectangles tried per image (half antipodal pairs, a quarter wall and rim pinches,
    /// a quarter random).
    #[arg(long, default_value_t = 20)]
    candidates: usize,
    /// The scenes' view the images are rendered from.
    #[arg(long, value_enum, default_value = "top")]
    view: ViewArg,
    /// The output folder (Cornell layout); an existing one resumes.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The seed of every random choice.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    jobs: Option<usize>,
}

/// The scenes of a folder and each one's gripper, loaded and checked.
fn load_library(
    dir: &std::path::Path,
) -> Result<(
    Vec<simgrasp::scene::LoadedScene>,
    Vec<simgrasp::sim::GripperModel>,
)> {
    let scenes = simgrasp::scene::load_scene_dir(dir)?;
    let grippers = simgrasp::sim::load_grippers(&scenes)?;
    Ok((scenes, grippers))
}

/// Runs `work` on `jobs` worker threads (all cores when `None`).
fn with_jobs<T: Send>(
    jobs: Option<usize>,
    work: impl FnOnce() -> simgrasp::Result<T> + Send,
) -> Result<T> {
    Ok(match jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j.max(1))
            .build()
            .context("starting the worker threads")?
            .install(work)?,
        None => work()?,
    })
}

fn synth_command(args: SynthArgs) -> Result<()> {
    use simgrasp::synth::{SynthConfig, run_synth};
    let (library, grippers) = load_library(&args.scenes)?;
    let config = SynthConfig {
        images: args.images,
        candidates: args.candidates,
        seed: args.seed,
        library: library.iter().map(|s| s.scene.name.clone()).collect(),
        view: args.view.into(),
    };
    let bar = progress_bar(args.images, "synth");
    let run = || {
        run_synth(
            &library,
            &grippers,
            &args.out,
            &config,
            &simgrasp::grasp::ProjectionConfig::default(),
            &|| bar.inc(1),
        )
    };
    let summary = with_jobs(args.jobs, run)?;
    bar.finish_and_clear();
    println!(
        "{} images in {} ({} made now in {:.1} s: {:.1} images/min); {:.1} candidates tried per image, {:.1}% lifted ({:.1}% rejected by the projection, counted as failed); {} draws redrawn for want of a positive",
        summary.images,
        args.out.display(),
        summary.made,
        summary.seconds,
        summary.images_per_minute,
        summary.tried_per_image,
        100.0 * summary.positive_fraction,
        100.0 * summary.rejected_fraction,
        summary.redrawn
    );
    if !summary.rejections.is_empty() {
        let reasons: Vec<String> = summary
            .rejections
            .iter()
            .map(|(k, n)| format!("{} {n}", k.as_str()))
            .collect();
        println!("  rejected by the projection: {}", reasons.join(", "));
    }
    for (kind, count) in &summary.by_kind {
        println!(
            "  {:<10} {:>6} tried, {:>6} lifted ({:.1}%)",
            kind.as_str(),
            count.tried,
            count.lifted,
            100.0 * count.rate().unwrap_or(0.0)
        );
    }
    for (scene, (images, count)) in &summary.by_scene {
        println!(
            "  {scene:<14} {images:>5} images, {:>5} positives of {:>6} candidates ({:.1}%)",
            count.lifted,
            count.tried,
            100.0 * count.rate().unwrap_or(0.0)
        );
    }
    Ok(())
}

#[derive(clap::Args)]
struct CeilingArgs {
    /// The folder of scene files (*.ron).
    #[arg(long, value_name = "DIR")]
    scenes: PathBuf,
    /// Perturbed trials per scene.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    trials_per_scene: u32,
    /// The most candidate rectangles tried per trial (the search stops at the first that lifts).
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(1..))]
    candidates: u32,
    /// How each trial varies its scene: none, or standard (see `batch --help`).
    #[arg(long, default_value = "standard")]
    perturb: String,
    /// The batch seed each trial's seed derives from (as in `batch`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The scenes' view.
    #[arg(long, value_enum, default_value = "top")]
    view: ViewArg,
    /// How the gripper approaches.
    #[arg(long, value_enum, default_value = "support-normal")]
    approach: ApproachArg,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    jobs: Option<usize>,
    /// Write the report as JSON (for `batch --ceiling`).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

fn ceiling_command(args: CeilingArgs) -> Result<()> {
    use simgrasp::ceiling::{CeilingConfig, run_ceiling};
    let (scenes, grippers) = load_library(&args.scenes)?;
    let defaults = CeilingConfig::default();
    let config = CeilingConfig {
        trials_per_scene: args.trials_per_scene as usize,
        candidates: args.candidates as usize,
        policy: args.perturb.parse()?,
        seed: args.seed,
        view: args.view.into(),
        projection: simgrasp::grasp::ProjectionConfig {
            approach: args.approach.into(),
            ..defaults.projection
        },
        ..defaults
    };
    if let Some(path) = &args.json {
        simgrasp::fsutil::check_writable(path)?;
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

#[derive(clap::Args)]
struct MergeArgs {
    /// Results files (JSONL) of the shards.
    #[arg(required = true, value_name = "RESULTS")]
    results: Vec<PathBuf>,
    #[command(flatten)]
    report: ReportArgs,
}

fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad =
        || simgrasp::Error::invalid("--shard", format!("`{text}` is not I/N with 0 <= I < N"));
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad().into());
    }
    Ok((i, n))
}

fn write_text(path: &std::path::Path, text: &str) -> Result<()> {
    write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// What a batch or merge report reads besides the results, read (and the output paths checked)
/// before any trial runs, so a bad path costs nothing.
struct ReportInputs {
    baseline: Option<simgrasp::batch::BatchReport>,
    ceilings: Option<std::collections::BTreeMap<String, f64>>,
}

fn report_inputs(args: &ReportArgs) -> Result<ReportInputs> {
    for path in [&args.json, &args.junit, &args.markdown, &args.plot]
        .into_iter()
        .flatten()
    {
        simgrasp::fsutil::check_writable(path)?;
    }
    Ok(ReportInputs {
        baseline: match &args.baseline {
            Some(path) => Some(simgrasp::batch::BatchReport::read(path)?),
            None => None,
        },
        ceilings: match &args.ceiling {
            Some(path) => Some(simgrasp::ceiling::CeilingReport::read(path)?.by_scene()),
            None => None,
        },
    })
}

/// Prints and writes the reports; true when a scene regressed against the baseline.
fn report_batch(
    records: &[simgrasp::batch::TrialRecord],
    args: &ReportArgs,
    inputs: &ReportInputs,
) -> Result<bool> {
    use simgrasp::batch::BatchReport;
    let mut report = BatchReport::new(records);
    let ceilings = inputs.ceilings.as_ref();
    if let Some(c) = ceilings {
        report = report.with_ceilings(c);
    }
    let regressions = match &inputs.baseline {
        Some(baseline) => report.regressions(baseline),
        None => Vec::new(),
    };
    let markdown = report.markdown(&regressions);
    print!("{markdown}");
    if let Some(path) = &args.json {
        write_text(
            path,
            &serde_json::to_string_pretty(&report).context("serialising the report")?,
        )?;
    }
    if let Some(path) = &args.junit {
        write_text(path, &report.junit(&regressions))?;
    }
    if let Some(path) = &args.markdown {
        write_text(path, &markdown)?;
    }
    if let Some(path) = &args.plot {
        simgrasp::fsutil::write_png(path, &success_chart(records, ceilings))?;
    }
    for r in &regressions {
        eprintln!("regression: {r}");
    }
    Ok(!regressions.is_empty())
}

/// Success rate by scene, one series per predictor in the records, and the ceiling when known.
fn success_chart(
    records: &[simgrasp::batch::TrialRecord],
    ceilings: Option<&std::collections::BTreeMap<String, f64>>,
) -> image::RgbImage {
    use std::collections::BTreeMap;
    let mut predictors: Vec<String> = records.iter().map(|r| r.predictor.clone()).collect();
    predictors.sort();
    predictors.dedup();
    let mut series = predictors.clone();
    if ceilings.is_some() {
        series.push("ceiling".into());
    }
    let mut counts: BTreeMap<String, BTreeMap<String, (usize, usize)>> = BTreeMap::new();
    for r in records {
        let e = counts
            .entry(r.scene.clone())
            .or_default()
            .entry(r.predictor.clone())
            .or_default();
        e.0 += 1;
        e.1 += usize::from(r.success);
    }
    let groups: Vec<(String, Vec<Option<f64>>)> = counts
        .into_iter()
        .map(|(scene, by)| {
            let mut values: Vec<Option<f64>> = predictors
                .iter()
                .map(|p| by.get(p).map(|&(n, k)| k as f64 / n as f64))
                .collect();
            if let Some(c) = ceilings {
                values.push(c.get(&scene).copied());
            }
            (scene, values)
        })
        .collect();
    simgrasp::charts::bar_chart("LIFT SUCCESS BY SCENE", &series, &groups)
}

fn batch_command(args: BatchArgs) -> Result<bool> {
    use simgrasp::batch::{BatchConfig, PerturbPolicy, plan, run_batch};
    let policy: PerturbPolicy = args.perturb.parse()?;
    let inputs = report_inputs(&args.report)?;
    let (scenes, grippers) = load_library(&args.scenes)?;
    let config = BatchConfig {
        trials_per_scene: args.trials_per_scene as usize,
        policy,
        seed: args.seed,
        shard: match &args.shard {
            Some(t) => parse_shard(t)?,
            None => (0, 1),
        },
        loop_config: loop_config(1, args.approach),
        view: args.view.into(),
    };
    let predictor = choose_predictor(args.model.as_deref(), args.predictor)?;
    let predictor = predictor.as_ref();
    let bar = progress_bar(plan(&scenes, &config).len(), "batch");
    let run = || {
        run_batch(
            &scenes,
            &grippers,
            predictor,
            &config,
            &args.results,
            &|| bar.inc(1),
        )
    };
    let records = with_jobs(args.jobs, run)?;
    bar.finish_and_clear();
    report_batch(&records, &args.report, &inputs)
}

fn merge_command(args: MergeArgs) -> Result<bool> {
    let inputs = report_inputs(&args.report)?;
    let mut seen = std::collections::HashSet::new();
    let mut records = Vec::new();
    for path in &args.results {
        if !path.is_file() {
            return Err(simgrasp::Error::dataset(path, "no such results file").into());
        }
        for r in simgrasp::batch::read_results(path)? {
            if seen.insert(r.key()) {
                records.push(r);
            }
        }
    }
    report_batch(&records, &args.report, &inputs)
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (RON), e.g. scenes/mug.ron.
    #[arg(long, value_name = "FILE")]
    scene: PathBuf,
    /// The scene's view.
    #[arg(long, value_enum, default_value = "top")]
    view: ViewArg,
    /// The output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Write pcdNNNNr.png and pcdNNNNd.tiff with this id instead of the four files.
    #[arg(long, value_name = "NNNN")]
    cornell_id: Option<u32>,
    /// Add the structured-light sensor model to the depth: Gaussian noise growing with distance,
    /// readings missing at steep angles and beside edges (see the README).
    #[arg(long)]
    depth_noise: bool,
    /// Seed of the depth noise.
    #[arg(long, default_value_t = 0, requires = "depth_noise")]
    seed: u64,
}

fn render_command(args: RenderArgs, process_start: std::time::Instant) -> Result<()> {
    use simgrasp::render::{
        DepthNoise, Renderer, apply_depth_noise, write_cornell_pair, write_render_files,
    };
    let scene = simgrasp::scene::load_scene(&args.scene)?.with_view(args.view.into())?;
    let mut world = simgrasp::sim::SimWorld::build(&scene)?;
    world.run_for(scene.scene.trial.settle_s);
    let snapshot = world.snapshot(&scene, &[]);
    let renderer = Renderer::shared()?;
    let ready_ms = process_start.elapsed().as_secs_f64() * 1000.0;
    let clip = scene.clip();
    let frame_start = std::time::Instant::now();
    let mut rgbd = renderer.render(&snapshot, &scene.camera, clip)?;
    let frame_ms = frame_start.elapsed().as_secs_f64() * 1000.0;
    if args.depth_noise {
        rgbd.depth = apply_depth_noise(
            &rgbd.depth,
            &scene.camera.intrinsics,
            &DepthNoise::with_seed(args.seed),
        );
    }
    match args.cornell_id {
        Some(id) => write_cornell_pair(&args.out, id, &rgbd)?,
        None => write_render_files(&args.out, &rgbd, clip)?,
    }
    let a = renderer.adapter();
    println!(
        "rendered {} ({}x{}, {} triangles) on {} ({}, {}): {:.1} ms for the frame with readback, {:.0} ms from process start to the first frame",
        scene.scene.name,
        rgbd.width(),
        rgbd.height(),
        snapshot.triangle_count(),
        a.name,
        a.backend,
        a.device_type,
        frame_ms,
        ready_ms + frame_ms
    );
    println!(
        "depth: {} of {} pixels hit; written to {}",
        rgbd.depth.valid_count(),
        rgbd.width() * rgbd.height(),
        args.out.display()
    );
    Ok(())
}

#[derive(serde::Serialize)]
struct TrialReport<'a> {
    scene: &'a str,
    reference: Option<&'a str>,
    expected: Option<simgrasp::outcome::OutcomeKind>,
    grasp: simgrasp::Pose7,
    #[serde(flatten)]
    result: &'a simgrasp::sim::TrialResult,
}

fn trial_command(args: TrialArgs) -> Result<()> {
    use simgrasp::scene::load_scene;
    use simgrasp::sim::{GripperModel, Trial};
    use std::io::Write as _;
    let policy: simgrasp::batch::PerturbPolicy = args.perturb.parse()?;
    let scene = simgrasp::batch::perturb(
        &load_scene(&args.scene)?.with_view(args.view.into())?,
        policy,
        args.seed,
    )?;
    let gripper = GripperModel::load(&scene.gripper_urdf)?;
    if args.grasp.is_none() && args.grasp_quat.is_none() && args.reference.is_none() {
        return closed_loop_command(&args, &scene, &gripper);
    }
    let (grasp, reference) = if let Some(text) = &args.grasp {
        (simgrasp::Pose7::parse_rpy(text, "--grasp")?, None)
    } else if let Some(text) = &args.grasp_quat {
        (simgrasp::Pose7::parse_quat(text, "--grasp-quat")?, None)
    } else {
        let name = args.reference.as_deref().unwrap_or_default();
        let r = scene.reference(name)?;
        let pose = r.pose.pose7();
        (pose, Some(r))
    };
    let mut recorder = match &args.record {
        Some(path) => Some(std::io::BufWriter::new(
            std::fs::File::create(path).map_err(|e| simgrasp::Error::io(path, e))?,
        )),
        None => None,
    };
    let mut record_error: Option<std::io::Error> = None;
    let mut sink = |sample: simgrasp::sim::TrialSample| {
        if let Some(out) = recorder.as_mut()
            && record_error.is_none()
        {
            let line = serde_json::to_string(&sample).expect("samples serialise");
            if let Err(e) = writeln!(out, "{line}") {
                record_error = Some(e);
            }
        }
    };
    let trial = Trial::new(&scene, &gripper);
    let result = if args.record.is_some() {
        trial.run(&grasp, Some(&mut sink))?
    } else {
        trial.run(&grasp, None)?
    };
    if let (Some(path), Some(mut out)) = (&args.record, recorder) {
        if let Some(e) = record_error {
            return Err(simgrasp::Error::io(path, e).into());
        }
        out.flush().map_err(|e| simgrasp::Error::io(path, e))?;
    }
    let position = grasp.position_m;
    let (roll, pitch, yaw) = grasp.orientation.euler_angles();
    println!(
        "scene: {} ({}), gripper: {}",
        scene.scene.name,
        args.scene.display(),
        gripper.name
    );
    println!(
        "grasp: position ({:.4}, {:.4}, {:.4}) m, rpy ({:.4}, {:.4}, {:.4}) rad, opening {:.4} m{}",
        position.x,
        position.y,
        position.z,
        roll,
        pitch,
        yaw,
        grasp.opening_m,
        reference
            .map(|r| format!(
                " (reference `{}`, expected {})",
                r.name,
                r.expected.as_str()
            ))
            .unwrap_or_default()
    );
    println!("outcome: {}: {}", result.outcome, result.reason);
    println!(
        "  object rose {:.4} m, slipped {:.4} m in the hand; grip force peak {:.2} N, final {:.2} N; {} finger(s) in contact; closed at {:.4} m; {} steps ({:.2} s simulated)",
        result.lift_height_m,
        result.slip_m,
        result.peak_grip_force_n,
        result.final_grip_force_n,
        result.fingers_in_contact,
        result.closed_opening_m,
        result.steps,
        result.steps as f64 * scene.scene.trial.dt_s
    );
    if let Some(r) = reference {
        let verdict = if r.expected == result.outcome {
            "as expected"
        } else {
            "NOT as expected"
        };
        println!(
            "reference `{}`: expected {}, got {}: {verdict}",
            r.name,
            r.expected.as_str(),
            result.outcome
        );
    }
    if let Some(path) = &args.json {
        let report = TrialReport {
            scene: &scene.scene.name,
            reference: reference.map(|r| r.name.as_str()),
            expected: reference.map(|r| r.expected),
            grasp,
            result: &result,
        };
        let json = serde_json::to_string_pretty(&report).context("serialising the trial")?;
        write_atomic(path, json.as_bytes())?;
    }
    Ok(())
}

#[derive(serde::Serialize)]
struct ClosedLoopReport<'a> {
    scene: &'a str,
    predictor: &'a str,
    lifted: bool,
    rectangles_proposed: usize,
    attempts: &'a [simgrasp::closed_loop::Attempt],
}

fn closed_loop_command(
    args: &TrialArgs,
    scene: &simgrasp::scene::LoadedScene,
    gripper: &simgrasp::sim::GripperModel,
) -> Result<()> {
    use simgrasp::closed_loop::run_closed_loop;
    let predictor = choose_predictor(args.model.as_deref(), args.predictor)?;
    let predictor = predictor.as_ref();
    let config = loop_config(args.top_k as usize, args.approach);
    let result = run_closed_loop(scene, gripper, predictor, &config)?;
    println!(
        "scene: {} ({}), gripper: {}, predictor: {}",
        scene.scene.name,
        args.scene.display(),
        gripper.name,
        predictor.name()
    );
    if result.rectangles.is_empty() {
        println!("the predictor proposed no grasp: nothing was tried");
    }
    for a in &result.attempts {
        let r = &a.rectangle;
        println!(
            "#{}: rectangle centre ({:.1}, {:.1}) px, angle {:.1} deg, opening {:.1} px, plate {:.1} px",
            a.rank,
            r.x_px,
            r.y_px,
            r.angle_rad.to_degrees(),
            r.opening_px,
            r.plate_px
        );
        match (&a.projection, &a.trial, &a.rejection) {
            (Some(p), Some(t), _) => {
                let g = &p.pose;
                let (roll, pitch, yaw) = g.orientation.euler_angles();
                println!(
                    "    grasp: position ({:.4}, {:.4}, {:.4}) m, rpy ({:.4}, {:.4}, {:.4}) rad, opening {:.4} m",
                    g.position_m.x, g.position_m.y, g.position_m.z, roll, pitch, yaw, g.opening_m
                );
                println!(
                    "    heights: nearest surface between the jaws {:.4} m, support {:.4} m, fingertips {:.4} m ({:.4} m in{})",
                    p.surface_m,
                    p.support_m,
                    p.fingertip_m,
                    p.insertion_m,
                    if p.raised {
                        ", raised by the landing check"
                    } else {
                        ""
                    }
                );
                println!("    outcome: {}: {}", t.outcome, t.reason);
                println!(
                    "    (object rose {:.4} m, slipped {:.4} m, final grip {:.2} N)",
                    t.lift_height_m, t.slip_m, t.final_grip_force_n
                );
            }
            (_, _, Some(r)) => println!(
                "    rejected ({}, counted as a failed attempt): {}",
                r.kind.as_str(),
                r.reason
            ),
            _ => println!("    not tried"),
        }
    }
    println!("lifted: {}", if result.lifted() { "yes" } else { "no" });
    let report = ClosedLoopReport {
        scene: &scene.scene.name,
        predictor: predictor.name(),
        lifted: result.lifted(),
        rectangles_proposed: result.rectangles.len(),
        attempts: &result.attempts,
    };
    let json = serde_json::to_string_pretty(&report).context("serialising the loop")?;
    if let Some(path) = &args.json {
        write_atomic(path, json.as_bytes())?;
    }
    if let Some(dir) = &args.out {
        simgrasp::render::write_render_files(dir, &result.rgbd, scene.clip())?;
        let drawn =
            simgrasp::eval::overlay(&result.rgbd.rgb, &[], &[], &result.rectangles, config.top_k);
        simgrasp::fsutil::write_png(&dir.join("overlay.png"), &drawn)?;
        let trial = &scene.scene.trial;
        for a in &result.attempts {
            if a.samples.is_empty() {
                continue;
            }
            let start_z = a.samples[0].objects[0].position_m[2];
            let points: Vec<(f64, f64)> = a
                .samples
                .iter()
                .map(|s| (s.t_s, s.objects[0].position_m[2] - start_z))
                .collect();
            let mut marks = Vec::new();
            for pair in a.samples.windows(2) {
                if pair[0].phase != pair[1].phase {
                    marks.push(pair[1].t_s);
                }
            }
            let axes = simgrasp::plot::Axes {
                x_range: (0.0, (points.last().map_or(0.0, |p| p.0) * 2.0).ceil() / 2.0),
                y_range: (-0.02, trial.lift_height_m * 1.2),
                x_tick: 0.5,
                y_tick: 0.05,
            };
            let picture = simgrasp::plot::line_plot(
                &points,
                &axes,
                &marks,
                Some(trial.success_lift_fraction * trial.lift_height_m),
                640,
                360,
            );
            simgrasp::fsutil::write_png(&dir.join(format!("height_{}.png", a.rank)), &picture)?;
        }
        write_atomic(&dir.join("trial.json"), json.as_bytes())?;
        println!(
            "RGB-D input, overlay.png, height_K.png and trial.json written to {}",
            dir.display()
        );
    }
    Ok(())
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
    let mut config = CornellEvalConfig {
        split: args.split.into(),
        folds: args.folds as usize,
        seed: args.seed,
        top_k: args.top_k as usize,
        out_dir: args.out.clone(),
        ..Default::default()
    };
    #[cfg(feature = "torch")]
    let networks = learn::eval_networks(&args, &dataset, &mut config)?;
    let predictor = args.predictor.build();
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
        let folds: Vec<f64> = report.folds.iter().filter_map(|f| f.accuracy).collect();
        let chart = simgrasp::charts::box_plot(
            "ACCURACY PER FOLD",
            &[(report.predictor.chars().take(16).collect(), folds)],
        );
        simgrasp::fsutil::write_png(&dir.join("folds.png"), &chart)?;
    }
    if let Some(scenes) = &args.physics {
        let physics = physics_report(&report, &args.dataset, scenes)?;
        if let Some(dir) = &args.out {
            let chart = simgrasp::charts::agreement_chart("METRIC VS PHYSICS", &physics.agreement);
            simgrasp::fsutil::write_png(&dir.join("agreement.png"), &chart)?;
            let groups: Vec<(String, Vec<Option<f64>>)> = physics
                .by_scene
                .iter()
                .map(|(s, n, k)| (s.clone(), vec![Some(*k as f64 / (*n).max(1) as f64)]))
                .collect();
            let chart = simgrasp::charts::bar_chart(
                "LIFT SUCCESS BY SCENE",
                std::slice::from_ref(&report.predictor),
                &groups,
            );
            simgrasp::fsutil::write_png(&dir.join("lift_by_scene.png"), &chart)?;
        }
        value["physics"] = serde_json::to_value(&physics).context("serialising the report")?;
    }
    let json = serde_json::to_string_pretty(&value).context("serialising the report")?;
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

/// Tries the top predictions of a synth-set evaluation in physics and prints both scores.
fn physics_report(
    report: &simgrasp::eval::Report,
    dataset: &std::path::Path,
    scenes: &std::path::Path,
) -> Result<simgrasp::eval::PhysicsReport> {
    let (library, grippers) = load_library(scenes)?;
    let physics = simgrasp::eval::physical_scores(
        report,
        dataset,
        &library,
        &grippers,
        &simgrasp::grasp::ProjectionConfig::default(),
    )?;
    let pct = |v: Option<f64>| v.map_or_else(|| "-".into(), |v| format!("{:.1}%", 100.0 * v));
    println!(
        "physics: top prediction lifted the object in {} of {} images ({}); the two scores agree on {}",
        physics.images.iter().filter(|s| s.lifted).count(),
        physics.images.len(),
        pct(physics.lift_rate),
        pct(physics.agreement.agreement())
    );
    print!("{}", physics.agreement.markdown());
    for (scene, n, lifted) in &physics.by_scene {
        println!("  {scene:<14} {lifted:>3} of {n:>3} lifted");
    }
    Ok(physics)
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

/// Mesa's lavapipe complains on every start when XDG_RUNTIME_DIR is unset (harmless); give it a
/// private folder. Called first thing in main, before any thread exists.
fn quiet_lavapipe() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let dir = std::env::temp_dir().join(format!("simgrasp-runtime-{}", std::process::id()));
        if std::fs::create_dir_all(&dir).is_ok() {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            // SAFETY: no other thread exists yet.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

fn main() -> ExitCode {
    let process_start = std::time::Instant::now();
    quiet_lavapipe();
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
        Command::CornellEval(args) => cornell_eval_command(args).map(|()| false),
        Command::Trial(args) => trial_command(args).map(|()| false),
        Command::Render(args) => render_command(args, process_start).map(|()| false),
        Command::Batch(args) => batch_command(args),
        Command::Merge(args) => merge_command(args),
        Command::Ceiling(args) => ceiling_command(args).map(|()| false),
        Command::Synth(args) => synth_command(args).map(|()| false),
        #[cfg(feature = "torch")]
        Command::Train(args) => learn::train_command(args).map(|()| false),
        #[cfg(feature = "torch")]
        Command::Predict(args) => learn::predict_command(args).map(|()| false),
        Command::Info => info_command().map(|()| false),
    };
    match result {
        Ok(false) => ExitCode::SUCCESS,
        Ok(true) => ExitCode::from(1),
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
