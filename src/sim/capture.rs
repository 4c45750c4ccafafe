//! What a scene's camera sees once its objects have settled: the one place physics and rendering
//! meet to make an input image (the simulator hands the renderer a plain snapshot).

use crate::perception::render::Renderer;
use crate::perception::rgbd::Rgbd;
use crate::perception::snapshot::Snapshot;
use crate::scene::LoadedScene;
use crate::sim::SimWorld;
use crate::util::error::Result;

/// Settles `scene` for its `trial.settle_s` and renders it from its selected view's camera. The
/// physics is deterministic, so the image is the same for the same scene, bit for bit.
pub fn render_settled(scene: &LoadedScene) -> Result<Rgbd> {
    let mut world = SimWorld::build(scene)?;
    world.run_for(scene.scene.trial.settle_s);
    render_world(scene, &world)
}

/// `world` (a state of `scene`'s world, such as [`crate::sim::Trial::settled`]) from the scene's
/// selected view: [`render_settled`] without settling again.
pub fn render_world(scene: &LoadedScene, world: &SimWorld) -> Result<Rgbd> {
    render_snapshot(scene, &world.snapshot(scene, &[]))
}

/// `snapshot` (a state of `scene`'s world) from the scene's selected view, in its lighting: how
/// every picture of a scene as its camera sees it is made.
pub fn render_snapshot(scene: &LoadedScene, snapshot: &Snapshot) -> Result<Rgbd> {
    Renderer::shared()?.render_lit(
        snapshot,
        &scene.camera,
        scene.clip(),
        [0.0; 3],
        &scene.scene.lighting,
    )
}
