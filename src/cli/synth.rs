//! `simgrasp synth`: physics-labelled images in the Cornell layout.

use super::{JobsArg, progress_bar};
use anyhow::Result;
use simgrasp::runs::synth::{SynthConfig, SynthObjects, run_synth, run_synth_on_objects};
use simgrasp::scene::View;
use std::path::PathBuf;

/// The flags of `synth`.
#[derive(clap::Args)]
pub struct SynthArgs {
    /// The scene library: a folder of *.ron scene files.
    #[arg(
        long,
        value_name = "DIR",
        required_unless_present = "objects",
        conflicts_with = "objects"
    )]
    pub scenes: Option<PathBuf>,
    /// Draw the scenes from a generated object library (`simgrasp objects`) instead: each image
    /// a fresh table of --scenario; a candidate is positive when exactly one object is lifted
    /// and held.
    #[arg(long, value_name = "DIR")]
    pub objects: Option<PathBuf>,
    /// With --objects: how the objects are put on the table (as `simgrasp bench` does).
    #[arg(long, value_enum, default_value = "isolated", requires = "objects")]
    pub scenario: simgrasp::runs::bench::Scenario,
    /// With --objects: objects per packed or pile table.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=50))]
    pub objects_per_scene: u32,
    /// The gripper: a URDF, or a name in robots/ (default: with --scenes each scene file's, with
    /// --objects parallel_gripper).
    #[arg(long, value_name = "NAME|URDF", value_parser = super::parse_gripper)]
    pub gripper: Option<PathBuf>,
    #[command(flatten)]
    pub projection: super::ProjectionArgs,
    /// Images to write (exactly; ids pcd0100 onwards).
    #[arg(long, value_name = "N")]
    pub images: usize,
    /// Candidate rectangles tried per image (half antipodal pairs, a quarter wall and rim pinches,
    /// a quarter random).
    #[arg(long, default_value_t = 20)]
    pub candidates: usize,
    /// The scenes' view the images are rendered from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// The output folder (Cornell layout); an existing one resumes.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub jobs: JobsArg,
    /// Make only shard I of N (0-based) of the set into --out: the images whose position
    /// (id - 100) is I modulo N; `auto` takes it from the job engine. Join the shards' folders
    /// with `simgrasp merge --synth OUT DIR...` (see docs/scale-out.md).
    #[arg(long, value_name = "I/N|auto", value_parser = simgrasp::runs::shard::ShardRequest::parse)]
    pub shard: Option<simgrasp::runs::shard::ShardRequest>,
    /// Write the colour as rendered, without the camera model (blur, exposure, white balance and
    /// sensor noise; on by default, docs/render.md#sensor-models).
    #[arg(long)]
    pub no_rgb_sensor: bool,
    /// Write the depth as rendered, without the structured-light model (projector shadow, lost
    /// readings, noise, disparity steps; on by default).
    #[arg(long)]
    pub no_depth_sensor: bool,
    /// Keep every image in its library scene's own lights, surfaces and camera, and the sensor
    /// models at their nominal noise (domain randomisation is on by default: docs/synth.md#domain-randomisation).
    #[arg(long)]
    pub no_randomise: bool,
}

/// `simgrasp synth`.
pub fn run(args: SynthArgs) -> Result<()> {
    let shard = Some(super::resolve_shard(args.shard)?).filter(|s| s.count > 1);
    let projection = args.projection.config();
    let config = SynthConfig {
        images: args.images,
        candidates: args.candidates,
        seed: args.seed,
        library: Vec::new(),
        view: args.view,
        content_hash: None,
        shard,
        objects: None,
        sensor: simgrasp::perception::sensor::SensorModel::of_streams(
            !args.no_rgb_sensor,
            !args.no_depth_sensor,
        ),
        randomisation: (!args.no_randomise).then(simgrasp::runs::synth::Randomisation::default),
    };
    let bar = progress_bar(config.ids().len(), "synth");
    let done = || bar.inc(1);
    let summary = match (&args.objects, &args.scenes) {
        (Some(dir), _) => {
            let gripper_urdf = match &args.gripper {
                Some(urdf) => urdf.clone(),
                None => simgrasp::gripper::resolve(super::DEFAULT_GRIPPER)?,
            };
            let settings = SynthObjects {
                dir: dir.display().to_string(),
                scenario: args.scenario,
                objects_per_scene: args.objects_per_scene as usize,
            };
            args.jobs.run(|| {
                let (out, urdf) = (&args.out, &gripper_urdf);
                run_synth_on_objects(&settings, urdf, out, &config, &projection, &done)
            })?
        }
        (None, Some(scenes)) => {
            let gripper = args.gripper.as_deref();
            let (library, grippers) = simgrasp::gripper::load_scene_library(scenes, gripper)?;
            let config = SynthConfig {
                library: library.iter().map(|s| s.scene.name.clone()).collect(),
                ..config
            };
            args.jobs
                .run(|| run_synth(&library, &grippers, &args.out, &config, &projection, &done))?
        }
        (None, None) => unreachable!("clap requires --scenes or --objects"),
    };
    bar.finish_and_clear();
    print!("{}", summary.text(&args.out));
    Ok(())
}

/// `simgrasp merge --synth OUT DIR...`.
pub fn merge(out: &std::path::Path, dirs: &[PathBuf]) -> Result<()> {
    let merged = simgrasp::runs::synth::merge_synth(out, dirs)?;
    println!(
        "{} images from {} shards in {} ({} files copied)",
        merged.images,
        merged.shards,
        out.display(),
        merged.files
    );
    Ok(())
}
