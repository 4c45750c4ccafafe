//! A trial's geometry for replaying it: each body's render triangles in the body's own frame (the
//! table's in the world), tessellated once from the same colliders the physics uses, so any
//! recorded instant ([`TrialSample`]: body poses) becomes a [`Snapshot`] without the simulator.
//! Gripper links take their URDF material colours.

use super::convert::from_pose;
use super::gripper::GripperBodies;
use super::tessellate::{GRIPPER_COLOUR, tessellate};
use super::trial::{ObjectSample, TrialSample};
use super::world::SimWorld;
use crate::gripper::GripperModel;
use crate::perception::snapshot::{Geometry, Instance, Snapshot};
use crate::scene::LoadedScene;
use crate::util::error::Result;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use rapier3d::prelude::ColliderHandle;
use std::sync::Arc;

/// One body's triangles.
#[derive(Debug, Clone)]
pub struct BodyMeshes {
    /// The scene's object name, the URDF link name, or `table`.
    pub name: String,
    /// Its colour, RGB in [0, 1].
    pub colour: [f32; 3],
    /// Its texture.
    pub texture: crate::perception::texture::Texture,
    /// Its parts: body_from_part (world_from_part for the table) and the triangles.
    pub parts: Vec<(Isometry3<f64>, Arc<Geometry>)>,
}

/// Every body of a trial (see the module docs).
#[derive(Debug, Clone)]
pub struct TrialMeshes {
    /// The table, in the world frame.
    pub table: BodyMeshes,
    /// The scene's objects, in scene order.
    pub objects: Vec<BodyMeshes>,
    /// The gripper's palm, then its two fingers (the order of [`TrialSample::gripper_links`]).
    pub gripper_links: Vec<BodyMeshes>,
}

/// Which bodies a snapshot holds besides the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shown {
    /// The objects.
    pub objects: bool,
    /// The gripper.
    pub gripper: bool,
}

impl Shown {
    /// Everything.
    pub const ALL: Shown = Shown {
        objects: true,
        gripper: true,
    };
}

fn body_meshes(
    world: &SimWorld,
    name: &str,
    (colour, texture): ([f32; 3], crate::perception::texture::Texture),
    colliders: &[ColliderHandle],
    in_world: bool,
) -> BodyMeshes {
    let mut parts = Vec::new();
    for &handle in colliders {
        let c = &world.physics.colliders[handle];
        let frame = if in_world {
            Some(*c.position())
        } else {
            c.position_wrt_parent().copied()
        };
        let body_from_collider = frame.map_or_else(Isometry3::identity, |p| from_pose(&p));
        for (pose, g) in tessellate(c.shape()) {
            parts.push((body_from_collider * from_pose(&pose), Arc::new(g)));
        }
    }
    BodyMeshes {
        name: name.to_string(),
        colour,
        texture,
        parts,
    }
}

fn rgb(c: (f64, f64, f64)) -> [f32; 3] {
    [c.0 as f32, c.1 as f32, c.2 as f32]
}

/// A recorded pose as an isometry (a non-unit quaternion is normalised).
pub fn sample_pose(s: &ObjectSample) -> Isometry3<f64> {
    let [x, y, z, w] = s.orientation_xyzw;
    Isometry3::from_parts(
        Translation3::new(s.position_m[0], s.position_m[1], s.position_m[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

impl BodyMeshes {
    fn push(&self, snapshot: &mut Snapshot, world_from_body: &Isometry3<f64>) {
        for (body_from_part, geometry) in &self.parts {
            snapshot.instances.push(Instance {
                geometry: geometry.clone(),
                world_from_geometry: world_from_body * body_from_part,
                colour: self.colour,
                texture: self.texture,
                casts_shadow: true,
            });
        }
    }
}

impl TrialMeshes {
    /// The meshes of `scene`'s table and objects and of `gripper`'s links.
    pub fn new(scene: &LoadedScene, gripper: &GripperModel) -> Result<Self> {
        let mut world = SimWorld::build(scene)?;
        let bodies =
            GripperBodies::insert(&mut world, gripper, &Isometry3::identity(), [0.0; 2], None);
        let table = body_meshes(
            &world,
            "table",
            (rgb(scene.scene.table.colour), scene.scene.table.texture),
            &[world.table],
            true,
        );
        let objects = world
            .objects
            .iter()
            .zip(&scene.scene.objects)
            .map(|(o, spec)| {
                body_meshes(
                    &world,
                    &o.name,
                    (rgb(spec.colour), spec.texture),
                    &o.colliders,
                    false,
                )
            })
            .collect();
        let palm: Vec<ColliderHandle> = bodies
            .colliders
            .iter()
            .filter(|c| !bodies.finger_colliders.iter().flatten().any(|f| f == *c))
            .copied()
            .collect();
        let links = [
            &gripper.palm,
            &gripper.fingers[0].link,
            &gripper.fingers[1].link,
        ];
        let colliders = [
            &palm,
            &bodies.finger_colliders[0],
            &bodies.finger_colliders[1],
        ];
        let gripper_links = links
            .iter()
            .zip(colliders)
            .map(|(link, cs)| {
                body_meshes(
                    &world,
                    &link.name,
                    (
                        link.colour_rgb.unwrap_or(GRIPPER_COLOUR),
                        Default::default(),
                    ),
                    cs,
                    false,
                )
            })
            .collect();
        Ok(Self {
            table,
            objects,
            gripper_links,
        })
    }

    /// The scene at a recorded instant: the table, and the objects and the gripper as `shown`.
    pub fn snapshot(&self, sample: &TrialSample, shown: Shown) -> Snapshot {
        let mut snapshot = Snapshot::default();
        self.table.push(&mut snapshot, &Isometry3::identity());
        if shown.objects {
            for (mesh, pose) in self.objects.iter().zip(&sample.objects) {
                mesh.push(&mut snapshot, &sample_pose(pose));
            }
        }
        if shown.gripper {
            for (mesh, pose) in self.gripper_links.iter().zip(&sample.gripper_links) {
                mesh.push(&mut snapshot, &sample_pose(pose));
            }
        }
        snapshot
    }
}
