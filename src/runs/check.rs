//! `simgrasp check`: everything the scene loader checks (every number in range, the meshes, every
//! view's camera, the gripper's URDF), plus what is legal but probably not meant, as warnings:
//! objects that overlap each other or sink into the table by more than [`OVERLAP_WARNING_M`] as
//! written, objects whose centre is off the table, and objects that start in the air (more than
//! [`OVERLAP_WARNING_M`] from the table and from every other object: they drop when the scene
//! settles). Warnings never stop a run: piles touch, and a scene may mean to drop an object.
//!
//! The geometry is the physics engine's own: the world is built as a trial builds it (mesh objects
//! as their shells of convex parts) and measured with parry's exact queries before any step.

use crate::gripper::GripperModel;
use crate::scene::{LoadedScene, View, load_scene};
use crate::sim::SimWorld;
use crate::util::error::Result;
use rapier3d::prelude::ColliderHandle;
use std::path::{Path, PathBuf};

/// How deep an overlap, or how wide a gap under an object, goes unremarked, m.
pub const OVERLAP_WARNING_M: f64 = 0.002;

/// What `check` found in one scene file that loaded.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SceneCheck {
    /// The scene file.
    pub path: PathBuf,
    /// Its views (each checked).
    pub views: Vec<View>,
    /// The gripper's name in its URDF (read and checked).
    pub gripper: String,
    /// The scene's `name:`.
    pub name: String,
    /// What may not be meant, one sentence each; empty when nothing was found.
    pub warnings: Vec<String>,
}

/// Loads and checks the scene file at `path` (an error is what the loader would refuse), then
/// looks for overlaps, objects off the table and objects in the air.
pub fn check_scene_file(path: &Path) -> Result<SceneCheck> {
    // The loader builds and checks every view's camera, not only the selected one.
    let scene = load_scene(path)?;
    let gripper = GripperModel::load(&scene.gripper_urdf)?;
    Ok(SceneCheck {
        path: path.to_path_buf(),
        views: scene.scene.views(),
        gripper: gripper.name.clone(),
        name: scene.scene.name.clone(),
        warnings: warnings(&scene)?,
    })
}

/// Contacts between two sets of colliders: the deepest penetration (m, > 0 when they overlap)
/// and the smallest distance (0 when they touch or overlap).
fn between(world: &SimWorld, a: &[ColliderHandle], b: &[ColliderHandle]) -> (f64, f64) {
    let colliders = &world.physics.colliders;
    let (mut depth, mut gap) = (0.0f64, f64::INFINITY);
    for &ha in a {
        for &hb in b {
            let (ca, cb) = (&colliders[ha], &colliders[hb]);
            if let Ok(Some(contact)) = rapier3d::parry::query::contact(
                ca.position(),
                ca.shape(),
                cb.position(),
                cb.shape(),
                0.0,
            ) {
                depth = depth.max(-f64::from(contact.dist));
            }
            if let Ok(d) = rapier3d::parry::query::distance(
                ca.position(),
                ca.shape(),
                cb.position(),
                cb.shape(),
            ) {
                gap = gap.min(f64::from(d.distance));
            }
        }
    }
    (depth, gap)
}

/// The warnings of a loaded scene (see the module docs).
pub fn warnings(scene: &LoadedScene) -> Result<Vec<String>> {
    let world = SimWorld::build(scene)?;
    let objects = &scene.scene.objects;
    let table = &scene.scene.table;
    let limit_mm = OVERLAP_WARNING_M * 1000.0;
    let mut found = Vec::new();
    let mut gaps = vec![f64::INFINITY; objects.len()];
    for (i, body) in world.objects.iter().enumerate() {
        let (depth, gap) = between(&world, &body.colliders, &[world.table]);
        gaps[i] = gaps[i].min(gap);
        if depth > OVERLAP_WARNING_M {
            found.push(format!(
                "objects[{i}] `{}` sinks {:.1} mm into the table as written (more than {limit_mm} mm): the physics will push it out when the scene settles",
                body.name,
                depth * 1000.0
            ));
        }
        let (x, y, _) = objects[i].pose.position_m;
        let (half_x, half_y) = (table.size_m.0 / 2.0, table.size_m.1 / 2.0);
        if x.abs() > half_x || y.abs() > half_y {
            found.push(format!(
                "objects[{i}] `{}` is off the table: its centre ({x}, {y}) is outside the table's +-{half_x} x +-{half_y} m",
                body.name
            ));
        }
    }
    for i in 0..world.objects.len() {
        for j in i + 1..world.objects.len() {
            let (a, b) = (&world.objects[i], &world.objects[j]);
            let (depth, gap) = between(&world, &a.colliders, &b.colliders);
            gaps[i] = gaps[i].min(gap);
            gaps[j] = gaps[j].min(gap);
            if depth > OVERLAP_WARNING_M {
                found.push(format!(
                    "objects[{i}] `{}` and objects[{j}] `{}` overlap by {:.1} mm as written (more than {limit_mm} mm): the physics will push them apart when the scene settles",
                    a.name,
                    b.name,
                    depth * 1000.0
                ));
            }
        }
    }
    for (i, gap) in gaps.iter().enumerate() {
        if *gap > OVERLAP_WARNING_M && gap.is_finite() {
            found.push(format!(
                "objects[{i}] `{}` starts in the air: {:.1} mm from the table and from every other object; it drops when the scene settles",
                world.objects[i].name,
                gap * 1000.0
            ));
        }
    }
    Ok(found)
}
