//! Writes a strip of evenly spaced replay frames of one closed-loop trial (the README's picture):
//! `cargo run --release --example replay_strip -- scenes/mug.ron docs/img/replay_strip_mug.png [FRAMES]
//! [TILE_WIDTH_PX]`.
//! The analytic predictor looks at the scene from its `top` view; its best rectangle is tried.

use simgrasp::gripper::GripperModel;
use simgrasp::predict::AnalyticPredictor;
use simgrasp::runs::closed_loop::{ClosedLoopConfig, run_closed_loop};
use simgrasp::scene::load_scene;
use simgrasp::sim::TrialMeshes;
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (Some(scene), Some(out)) = (args.next(), args.next()) else {
        anyhow::bail!("usage: replay_strip SCENE.ron OUT.png [FRAMES] [TILE_WIDTH_PX]");
    };
    let frames: usize = args.next().map_or(Ok(4), |f| f.parse())?;
    let tile_width: u32 = args.next().map_or(Ok(400), |f| f.parse())?;
    let scene = load_scene(&PathBuf::from(scene))?.with_view(simgrasp::scene::View::Top)?;
    let gripper = GripperModel::load(&scene.gripper_urdf)?;
    let result = run_closed_loop(
        &scene,
        &gripper,
        &AnalyticPredictor::default(),
        &ClosedLoopConfig::default(),
    )?;
    let meshes = TrialMeshes::new(&scene, &gripper)?;
    let attempt = result
        .attempts
        .first()
        .ok_or_else(|| anyhow::anyhow!("the predictor proposed nothing"))?;
    let replay = attempt
        .replay(&meshes, &scene)?
        .ok_or_else(|| anyhow::anyhow!("no trial ran: {}", attempt.reason()))?;
    let strip = replay
        .strip(frames, tile_width)
        .ok_or_else(|| anyhow::anyhow!("an empty replay"))?;
    strip.save(&out)?;
    println!(
        "{} of {} frames written to {out} ({})",
        frames,
        replay.frames.len(),
        attempt.outcome()
    );
    Ok(())
}
