//! The renderer's view of a simulated world: every collider tessellated (cuboids exactly, round
//! shapes finely enough that rendered depth stays within 0.1 mm of the exact surface, convex parts of
//! decomposed meshes as their own faces), with its world pose and colour.

use super::convert::from_pose;
use super::world::SimWorld;
use crate::scene::LoadedScene;
use crate::snapshot::{Geometry, Instance, Snapshot};
use rapier3d::parry::shape::Shape;
use rapier3d::prelude::*;
use std::sync::Arc;

/// Segments around round shapes: 96 around a 5 cm radius deviates by r (1 - cos(pi / 96)) = 0.03 mm.
pub const ROUND_SEGMENTS: u32 = 96;

fn geometry(vertices: Vec<Vector>, triangles: Vec<[u32; 3]>) -> Geometry {
    Geometry {
        vertices: vertices.iter().map(|v| [v.x, v.y, v.z]).collect(),
        triangles,
    }
}

/// The shape's surface as triangles in the shape's frame, each with its pose in that frame (a
/// compound gives one per part). Unsupported shapes give nothing.
pub fn tessellate(shape: &dyn Shape) -> Vec<(Pose, Geometry)> {
    if let Some(c) = shape.as_cuboid() {
        let (v, t) = c.to_trimesh();
        vec![(Pose::IDENTITY, geometry(v, t))]
    } else if let Some(c) = shape.as_cylinder() {
        let (v, t) = c.to_trimesh(ROUND_SEGMENTS);
        vec![(Pose::IDENTITY, geometry(v, t))]
    } else if let Some(b) = shape.as_ball() {
        let (v, t) = b.to_trimesh(ROUND_SEGMENTS / 2, ROUND_SEGMENTS);
        vec![(Pose::IDENTITY, geometry(v, t))]
    } else if let Some(c) = shape.as_capsule() {
        let (v, t) = c.to_trimesh(ROUND_SEGMENTS, ROUND_SEGMENTS / 2);
        vec![(Pose::IDENTITY, geometry(v, t))]
    } else if let Some(p) = shape.as_convex_polyhedron() {
        let (v, t) = p.to_trimesh();
        vec![(Pose::IDENTITY, geometry(v, t))]
    } else if let Some(compound) = shape.as_compound() {
        compound
            .shapes()
            .iter()
            .flat_map(|(part_pose, part)| {
                tessellate(part.as_ref())
                    .into_iter()
                    .map(move |(pose, g)| (*part_pose * pose, g))
            })
            .collect()
    } else {
        Vec::new()
    }
}

fn push_collider(
    snapshot: &mut Snapshot,
    world: &SimWorld,
    collider: ColliderHandle,
    colour: [f32; 3],
    texture: crate::texture::Texture,
) {
    let c = &world.physics.colliders[collider];
    let world_from_collider = *c.position();
    for (pose, g) in tessellate(c.shape()) {
        snapshot.instances.push(Instance {
            geometry: Arc::new(g),
            world_from_geometry: from_pose(&(world_from_collider * pose)),
            colour,
            texture,
            casts_shadow: true,
        });
    }
}

fn rgb(c: (f64, f64, f64)) -> [f32; 3] {
    [c.0 as f32, c.1 as f32, c.2 as f32]
}

/// Grey for gripper links.
pub const GRIPPER_COLOUR: [f32; 3] = [0.25, 0.25, 0.28];

impl SimWorld {
    /// The table and objects as they are now, coloured as in `scene`; `gripper` colliders too,
    /// when given; and the scene's room around them.
    pub fn snapshot(&self, scene: &LoadedScene, gripper: &[ColliderHandle]) -> Snapshot {
        let mut snapshot = Snapshot::default();
        push_collider(
            &mut snapshot,
            self,
            self.table,
            rgb(scene.scene.table.colour),
            scene.scene.table.texture,
        );
        for (object, spec) in self.objects.iter().zip(&scene.scene.objects) {
            for &c in &object.colliders {
                push_collider(&mut snapshot, self, c, rgb(spec.colour), spec.texture);
            }
        }
        for &c in gripper {
            push_collider(&mut snapshot, self, c, GRIPPER_COLOUR, Default::default());
        }
        snapshot
            .instances
            .extend(super::room::room_instances(&scene.scene));
        snapshot
    }
}
