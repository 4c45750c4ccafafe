//! `simgrasp render`: the RGB-D image of a settled scene from one of its views.

use super::ViewArg;
use anyhow::Result;
use std::path::PathBuf;

/// The flags of `render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (RON), e.g. scenes/mug.ron.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// The scene's view.
    #[arg(long, value_enum, default_value = "top")]
    pub view: ViewArg,
    /// The output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write pcdNNNNr.png and pcdNNNNd.tiff with this id instead of the four files.
    #[arg(long, value_name = "NNNN")]
    pub cornell_id: Option<u32>,
    /// Add the structured-light sensor model to the depth: Gaussian noise growing with distance,
    /// readings missing at steep angles and beside edges (see docs/render.md).
    #[arg(long)]
    pub depth_noise: bool,
    /// Seed of the depth noise.
    #[arg(long, default_value_t = 0, requires = "depth_noise")]
    pub seed: u64,
}

/// `simgrasp render`; `process_start` times the first frame from the start of `main`.
pub fn run(args: RenderArgs, process_start: std::time::Instant) -> Result<()> {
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
