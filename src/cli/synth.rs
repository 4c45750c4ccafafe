//! `simgrasp synth`: physics-labelled images in the Cornell layout.

use super::{load_library, progress_bar, with_jobs};
use anyhow::Result;
use simgrasp::runs::synth::{SceneSource, SynthConfig, SynthObjects, run_synth, run_synth_from};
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
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Make only shard I of N (0-based) of the set into --out: the images whose position
    /// (id - 100) is I modulo N; `auto` takes it from the job engine. Join the shards' folders
    /// with `simgrasp merge --synth OUT DIR...` (see docs/scale-out.md).
    #[arg(long, value_name = "I/N|auto", value_parser = super::parse_shard)]
    pub shard: Option<super::ShardArg>,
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
    let mut config = SynthConfig {
        images: args.images,
        candidates: args.candidates,
        seed: args.seed,
        library: Vec::new(),
        view: args.view,
        content_hash: None,
        shard,
        objects: None,
        sensor: simgrasp::perception::sensor::SensorModel {
            rgb: (!args.no_rgb_sensor).then(simgrasp::perception::sensor::RgbSensor::default),
            depth: (!args.no_depth_sensor).then(simgrasp::perception::sensor::DepthSensor::default),
        },
        randomisation: (!args.no_randomise).then(simgrasp::runs::synth::Randomisation::default),
    };
    let bar = progress_bar(config.ids().len(), "synth");
    let summary = match (&args.objects, &args.scenes) {
        (Some(dir), _) => {
            let gripper_urdf = match &args.gripper {
                Some(urdf) => urdf.clone(),
                None => simgrasp::gripper::resolve(super::DEFAULT_GRIPPER)?,
            };
            let library = simgrasp::runs::bench::ObjectLibrary::open(dir, &gripper_urdf)?;
            let gripper = simgrasp::gripper::GripperModel::load(&library.gripper_urdf)?;
            let settings = SynthObjects {
                dir: dir.display().to_string(),
                scenario: args.scenario,
                objects_per_scene: args.objects_per_scene as usize,
            };
            library.check_table_size(
                settings.scenario,
                settings.objects_per_scene,
                "objects-per-scene",
            )?;
            config.library = library
                .objects
                .iter()
                .map(|o| o.meta.name.clone())
                .collect();
            config.objects = Some(settings.clone());
            let source = SceneSource::Objects {
                library: &library,
                gripper: &gripper,
                settings: &settings,
            };
            with_jobs(args.jobs, || {
                run_synth_from(&source, &args.out, &config, &projection, &|| bar.inc(1))
            })?
        }
        (None, Some(scenes)) => {
            let (library, grippers) = load_library(scenes, args.gripper.as_deref())?;
            config.library = library.iter().map(|s| s.scene.name.clone()).collect();
            with_jobs(args.jobs, || {
                run_synth(
                    &library,
                    &grippers,
                    &args.out,
                    &config,
                    &projection,
                    &|| bar.inc(1),
                )
            })?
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
