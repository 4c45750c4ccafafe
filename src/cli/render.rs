//! `simgrasp render`: the RGB-D image of a settled scene from one of its views.

use anyhow::Result;
use simgrasp::scene::View;
use std::path::PathBuf;

/// The flags of `render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (RON), e.g. scenes/mug.ron.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// The scene's view.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// The output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write pcdNNNNr.png and pcdNNNNd.tiff with this id instead of the four files.
    #[arg(long, value_name = "NNNN")]
    pub cornell_id: Option<u32>,
    /// Pass the depth through the structured-light camera model: the projector's shadow, lost
    /// readings beside edges and on steep surfaces, noise growing with distance, disparity steps
    /// (docs/render.md#sensor-models).
    #[arg(long, alias = "depth-noise")]
    pub depth_sensor: bool,
    /// Pass the colour through the camera model: blur, exposure, white balance, sensor noise.
    #[arg(long)]
    pub rgb_sensor: bool,
    /// Seed of the sensor models.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// `simgrasp render`; `process_start` times the first frame from the start of `main`.
pub fn run(args: RenderArgs, process_start: std::time::Instant) -> Result<()> {
    use simgrasp::perception::render::{Renderer, write_cornell_pair, write_render_files};
    let sensor =
        simgrasp::perception::sensor::SensorModel::of_streams(args.rgb_sensor, args.depth_sensor);
    if !sensor.is_active() && args.seed != 0 {
        return Err(simgrasp::Error::invalid(
            "seed",
            "seeds the sensor models: give --depth-sensor or --rgb-sensor with it",
        )
        .into());
    }
    let scene = simgrasp::scene::load_scene(&args.scene)?.with_view(args.view)?;
    let mut world = simgrasp::sim::SimWorld::build(&scene)?;
    world.run_for(scene.scene.trial.settle_s);
    let snapshot = world.snapshot(&scene, &[]);
    let renderer = Renderer::shared()?;
    let ready_ms = process_start.elapsed().as_secs_f64() * 1000.0;
    let clip = scene.clip();
    let frame_start = std::time::Instant::now();
    let mut rgbd = simgrasp::sim::capture::render_snapshot(&scene, &snapshot)?;
    let frame_ms = frame_start.elapsed().as_secs_f64() * 1000.0;
    if sensor.is_active() {
        rgbd = sensor.apply(&rgbd, args.seed)?;
    }
    match args.cornell_id {
        Some(id) => write_cornell_pair(&args.out, id, &rgbd)?,
        None => write_render_files(&args.out, &rgbd, clip)?,
    }
    println!(
        "rendered {} ({}x{}, {} triangles) on {}: {:.1} ms for the frame with readback, {:.0} ms from process start to the first frame",
        scene.scene.name,
        rgbd.width(),
        rgbd.height(),
        snapshot.triangle_count(),
        renderer.adapter(),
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
