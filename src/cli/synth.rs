//! `simgrasp synth`: physics-labelled images in the Cornell layout.

use super::progress_bar;
use anyhow::Result;
use simgrasp::runs::flags::SynthFlags;
use simgrasp::runs::synth::{SynthConfig, SynthObjects, run_synth, run_synth_on_objects};
use std::path::PathBuf;

/// `simgrasp synth`.
pub fn run(args: SynthFlags) -> Result<()> {
    args.paths().check()?;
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
    let bar = progress_bar(config.ids()?.len(), "synth");
    let done = || bar.inc(1);
    let summary = match (&args.objects, &args.scenes) {
        (Some(dir), _) => {
            let gripper_urdf = match &args.gripper {
                Some(urdf) => urdf.clone(),
                None => simgrasp::gripper::resolve(simgrasp::gripper::DEFAULT_GRIPPER)?,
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
