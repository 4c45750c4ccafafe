//! The `simgrasp` command line: the command tree (each command's flags are the library's, in
//! `simgrasp::runs::flags`) and one module per command group, each turning its flags into the
//! library's config structs, showing progress and printing the library's reports. The binary
//! (`src/main.rs`) only parses and dispatches.

pub mod batch;
pub mod bench;
pub mod check;
pub mod eval;
#[cfg(feature = "torch")]
pub mod model;
pub mod objects;
#[cfg(feature = "torch")]
pub mod predict;
pub mod render;
pub mod scene;
pub mod synth;
#[cfg(feature = "torch")]
pub mod train;
pub mod trial;

use anyhow::Result;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use simgrasp::runs::flags;
use simgrasp::runs::shard::{Shard, ShardRequest};

/// simgrasp: learned robotic grasp detection in the loop with physics.
///
/// Scores grasp predictors two ways: the Cornell rectangle metric (cornell-eval), and physical
/// lift success of a URDF gripper in rapier3d (trial), on scenes rendered headless with wgpu
/// (render).
#[derive(Parser)]
#[command(version, about, long_about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Subcommand)]
pub enum Command {
    /// Score grasp rectangles on a Cornell-layout dataset with the rectangle metric.
    ///
    /// A prediction hits when its angle is within 30 degrees of some positive ground-truth
    /// rectangle and their Jaccard index exceeds 0.25. Every label file is read and checked first;
    /// a non-learned predictor or --predictions scores every image once, and the folds group the
    /// report. Prints a table per fold with mean +- std.
    CornellEval(flags::CornellEvalFlags),
    /// Check scene files: everything a run checks when it loads them, plus warnings.
    ///
    /// Loads each scene as trial, batch and synth would (every number in its documented range,
    /// meshes that bound a solid, every view's camera, the gripper's URDF), then warns about what
    /// is legal but probably not meant: objects overlapping each other or sinking into the table
    /// by more than 2 mm, objects off the table, objects starting in the air. Warnings never block
    /// a run. Exit 2 when a scene fails to load, else 0.
    Check(flags::CheckFlags),
    /// Scenes for your own objects: `scene new --mesh FILE --out scenes/x.ron` writes a complete
    /// scene (objects resting on their most stable face, both views framed); `scene ceiling-refs
    /// SCENE` adds a lifting and a failing reference grasp found in physics.
    Scene(flags::SceneFlags),
    /// Run one physics trial: place the gripper at a 7-D grasp, close, lift and hold.
    ///
    /// The scene settles; the open gripper appears back along the approach axis, approaches,
    /// closes under its force limit, lifts by the scene's lift height and holds. Prints the
    /// outcome (success, dropped, slipped, missed, collision_on_approach, unreachable,
    /// physics_unstable) and the measured figures. Exits 0 whenever the trial ran, whatever its
    /// outcome; 2 on bad input.
    Trial(flags::TrialFlags),
    /// Render a scene's RGB-D image from its camera, after the objects have settled.
    ///
    /// Writes rgb.png, depth.tiff (float32 camera-frame Z in metres, NaN = no reading), depth.png
    /// (16-bit millimetres, for viewing) and camera.json; or, with --cornell-id, pcdNNNNr.png and
    /// pcdNNNNd.tiff in the layout cornell-eval reads. Headless: Vulkan (Mesa's lavapipe without a
    /// GPU) or GL.
    Render(flags::RenderFlags),
    /// Run perturbed closed-loop trials over a folder of scenes: a physics-validated regression run.
    ///
    /// Each trial perturbs its scene (seeded per trial), renders it, predicts, projects the best
    /// rectangle and tries it. Each finished trial is appended to the JSONL results file, so a killed
    /// batch resumes and a finished one adds nothing. Prints a Markdown table; writes JSON, JUnit and
    /// Markdown reports; with --baseline, exits 1 when a scene or the whole batch is significantly
    /// worse than the baseline (trial by trial, an exact McNemar test, when the trials are the
    /// same; else a two-proportion z-test; see docs/batch.md).
    Batch(flags::BatchFlags),
    /// Train a grasp network on a Cornell-layout dataset, one fold held out for validation.
    ///
    /// The paper's two-stage recipe: stage 1 (--epochs) trains the head with the backbones frozen
    /// when --backbone-weights are given (everything trains without them); stage 2
    /// (--finetune-epochs) fine-tunes everything at a lower rate, halved on plateau. SGD, momentum
    /// 0.9, weight decay 1e-6. After every epoch: validation loss and accuracy, and the checkpoint
    /// (written atomically). Run it again on the same --out to resume.
    #[cfg(feature = "torch")]
    Train(flags::TrainFlags),
    /// Run a trained network (or a TorchScript file) on one RGB-D image: print its rectangles and
    /// draw them.
    #[cfg(feature = "torch")]
    Predict(flags::PredictFlags),
    /// Checkpoints for device checks: `model init` (randomly initialised, from a seed) and `model
    /// probe` (one checkpoint's raw outputs and speed on one device; see scripts/gpu-check).
    #[cfg(feature = "torch")]
    Model(flags::ModelCommandFlags),
    /// Make physics-labelled grasp data in the Cornell layout from randomised scenes.
    ///
    /// Each image: a scene of the library with its objects moved, turned, recoloured and their
    /// friction and mass varied, and the camera moved (ranges in docs/synth.md); rendered; candidate
    /// rectangles (antipodal from the depth, plus random ones) each tried in physics: lifted =
    /// cpos, else cneg. Writes folders of 100 (pcdNNNNr.png, d.tiff, cpos.txt, cneg.txt,
    /// camera.json), z.txt (object id = library scene) and synth.jsonl (resumes a killed run).
    Synth(flags::SynthFlags),
    /// Combine the results files of a batch's shards into one report, or (--synth) a sharded
    /// synth run's folders into one set.
    Merge(flags::MergeFlags),
    /// Measure each scene's ceiling: in every perturbed trial, try many candidate rectangles
    /// (antipodal pairs, wall and rim pinches, random) through the same projection and physics.
    ///
    /// Reports per scene the fraction of trials in which some rectangle lifts the object, and the
    /// best rectangle found; the trials are those of `batch` with the same --seed, --perturb and
    /// --view. Give the JSON to `batch --ceiling` to show each ceiling beside a predictor's rate.
    Ceiling(flags::CeilingFlags),
    /// Generate a library of objects: watertight OBJ meshes of sixteen kinds (bottles, cups,
    /// vases, bowls; blocks, bars, L and T shapes, plates, polygons; eggs, pears, rounded boxes;
    /// mugs, hammers, spray bottles), each with its metadata (size, mass, friction, difficulty),
    /// their decompositions cached beside them. The same seed gives the same bytes.
    Objects(flags::ObjectsFlags),
    /// Run the field's benchmark scenarios on a generated object library (`simgrasp objects`):
    /// isolated, packed or pile.
    ///
    /// Isolated: each object alone, --attempts tries from fresh random poses. Packed and pile: each
    /// round puts --objects-per-round objects on the table (a tight grid; or dropped into a heap)
    /// and clears it attempt by attempt: render, predict, project, try the best grasp; an attempt
    /// succeeds when exactly one object is lifted and held; what was lifted goes to the bin, the
    /// rest stay where they settled; the round ends when the table is clear or after
    /// --max-consecutive-failures. Reports grasp success and clearance with Wilson intervals; each
    /// finished round is appended to --results (resumable, shardable, mergeable with `merge`);
    /// with --baseline, exits 1 on a significant drop (see docs/bench.md).
    Bench(flags::BenchFlags),
    /// Show the build, libtorch and device information.
    Info,
}

/// The shard this process runs (the whole run when none is given); `auto` prints on stderr
/// which engine it came from.
pub fn resolve_shard(request: Option<ShardRequest>) -> Result<Shard> {
    let (shard, engine) = ShardRequest::resolve(request, |name| std::env::var(name).ok())?;
    if let Some(engine) = engine {
        eprintln!("shard {shard} (from the {engine})");
    }
    Ok(shard)
}

/// A merge that lacks `missing` (in words) of its `whole` (a batch, a run): exit 2 naming it, or
/// with `partial` the line the report opens with; none when nothing is missing.
pub fn missing_note(missing: Option<String>, whole: &str, partial: bool) -> Result<Option<String>> {
    let Some(missing) = missing else {
        return Ok(None);
    };
    if !partial {
        return Err(simgrasp::Error::invalid(
            "RESULTS",
            format!(
                "the results are not the whole {whole}: {missing}; give every shard's file (or --partial for a report over what was found)"
            ),
        )
        .into());
    }
    eprintln!("partial: {missing}");
    Ok(Some(format!("**Partial merge**: {missing}.")))
}

/// A progress bar of `len` steps labelled `what` (hidden when stderr is not a terminal).
pub fn progress_bar(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// `simgrasp info`.
pub fn info() -> Result<()> {
    println!("simgrasp {}", env!("CARGO_PKG_VERSION"));
    println!("rayon threads: {}", rayon::current_num_threads());
    #[cfg(feature = "torch")]
    println!("{}", simgrasp::util::torch::describe());
    #[cfg(not(feature = "torch"))]
    println!("libtorch: not built in (the `torch` feature is off)");
    // The renderer's adapter and driver: frame times on a CPU rasteriser depend on its version.
    match simgrasp::perception::render::Renderer::shared() {
        Ok(renderer) => println!("renderer: {}", renderer.adapter()),
        Err(e) => println!("renderer: none ({e})"),
    }
    Ok(())
}
