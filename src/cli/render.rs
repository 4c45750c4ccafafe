//! `simgrasp render`: the RGB-D image of a settled scene from one of its views.

use anyhow::Result;
use simgrasp::runs::flags::RenderFlags;

/// `simgrasp render`; `process_start` times the first frame from the start of `main`.
pub fn run(args: RenderFlags, process_start: std::time::Instant) -> Result<()> {
    args.paths().check()?;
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
