//! The renderer's view of a simulated world: every collider tessellated (cuboids exactly, round
//! shapes finely enough that rendered depth stays within [`ROUND_TOLERANCE_M`] of the exact
//! surface and no finer, convex parts of decomposed meshes as their own faces), with its world
//! pose and colour.

use super::convert::from_pose;
use super::world::SimWorld;
use crate::perception::snapshot::{Geometry, Instance, Snapshot};
use crate::scene::LoadedScene;
use rapier3d::parry::shape::Shape;
use rapier3d::prelude::*;
use std::sync::Arc;

/// How far a round shape's facets may fall inside its exact surface.
pub const ROUND_TOLERANCE_M: f64 = 1e-4;

/// Segments around a cylinder of `radius_m`: the fewest (even, 8 to 512) whose chords stay within
/// [`ROUND_TOLERANCE_M`] of the arc, r (1 - cos(pi / n)) <= tolerance.
pub fn cylinder_segments(radius_m: f64) -> u32 {
    segments_within(radius_m, 1.0)
}

/// Segments around a sphere of `radius_m` (a capsule's caps too), with half as many from pole to
/// pole: the fewest whose facets stay within [`ROUND_TOLERANCE_M`] of the sphere. A facet is a
/// quad of n-th turns each way, split along a diagonal, and the diagonal's middle is its deepest
/// point, sqrt(2) pi / n from the nearest corners: r (1 - cos(sqrt(2) pi / n)) <= tolerance.
pub fn sphere_segments(radius_m: f64) -> u32 {
    segments_within(radius_m, std::f64::consts::SQRT_2)
}

/// The fewest segments n (even, 8 to 512) with r (1 - cos(spread pi / n)) <= tolerance. (A fixed
/// 96 had given a 3 cm ball 9,120 triangles, most under a pixel at 0.6 m, and the CPU rasteriser
/// shades each one as a block of pixels.)
fn segments_within(radius_m: f64, spread: f64) -> u32 {
    let ratio = 1.0 - ROUND_TOLERANCE_M / radius_m.abs().max(1e-9);
    let n = if ratio <= -1.0 {
        1.0
    } else {
        (spread * std::f64::consts::PI / ratio.acos()).ceil()
    };
    (n.clamp(8.0, 512.0) as u32).next_multiple_of(2).min(512)
}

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
        let (v, t) = c.to_trimesh(cylinder_segments(f64::from(c.radius)));
        vec![(Pose::IDENTITY, geometry(v, t))]
    } else if let Some(b) = shape.as_ball() {
        let n = sphere_segments(f64::from(b.radius));
        let (v, t) = b.to_trimesh(n, n / 2);
        vec![(Pose::IDENTITY, geometry(v, t))]
    } else if let Some(c) = shape.as_capsule() {
        let n = sphere_segments(f64::from(c.radius));
        let (v, t) = c.to_trimesh(n, n / 2);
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
    texture: crate::perception::texture::Texture,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a barycentric grid over every triangle of `g` (f64), with the triangle's unit
    /// normal.
    fn facet_points(g: &Geometry) -> Vec<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)> {
        let mut out = Vec::new();
        for tri in &g.triangles {
            let [a, b, c] = tri.map(|i| {
                let v = g.vertices[i as usize];
                nalgebra::Vector3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
            });
            let normal = (b - a).cross(&(c - a)).normalize();
            let steps = 12;
            for i in 0..=steps {
                for j in 0..=steps - i {
                    let (u, w) = (f64::from(i) / 12.0, f64::from(j) / 12.0);
                    out.push((a + (b - a) * u + (c - a) * w, normal));
                }
            }
        }
        out
    }

    /// The fewest-segments claim: two fewer would break the bound of `spread` (n = 8 is the floor).
    fn is_fewest(radius_m: f64, n: u32, spread: f64) -> bool {
        let coarser = f64::from(n - 2);
        n == 8
            || radius_m * (1.0 - (spread * std::f64::consts::PI / coarser).cos())
                > ROUND_TOLERANCE_M
    }

    #[test]
    fn round_shapes_are_tessellated_within_the_tolerance_and_no_finer() {
        // f32 vertices: allow their rounding on top of the tolerance.
        let slack_m = 1e-6;
        for radius_m in [0.004, 0.015, 0.03, 0.05, 0.12] {
            let parts = tessellate(&Ball::new(radius_m as f32));
            let g = &parts[0].1;
            let n = sphere_segments(radius_m);
            // A UV sphere with n around and n / 2 rings: two caps of n triangles, and n / 2 - 2
            // bands of 2 n.
            assert_eq!(
                g.triangles.len() as u32,
                2 * n + (n / 2 - 2) * 2 * n,
                "r {radius_m}"
            );
            let deepest = facet_points(g)
                .iter()
                .map(|(p, _)| radius_m - p.norm())
                .fold(0.0, f64::max);
            assert!(
                deepest <= ROUND_TOLERANCE_M + slack_m,
                "ball r {radius_m}: {deepest}"
            );
            assert!(
                is_fewest(radius_m, n, std::f64::consts::SQRT_2),
                "ball r {radius_m}"
            );

            // A cylinder along y: its side facets (normals across the axis) against the radius.
            let parts = tessellate(&Cylinder::new(0.05, radius_m as f32));
            let n = cylinder_segments(radius_m);
            let deepest = facet_points(&parts[0].1)
                .iter()
                .filter(|(_, normal)| normal.y.abs() < 1e-3)
                .map(|(p, _)| radius_m - p.x.hypot(p.z))
                .fold(0.0, f64::max);
            assert!(
                deepest <= ROUND_TOLERANCE_M + slack_m,
                "cylinder r {radius_m}: {deepest}"
            );
            assert!(
                deepest > 0.5 * ROUND_TOLERANCE_M,
                "cylinder r {radius_m}: {deepest}"
            );
            assert!(is_fewest(radius_m, n, 1.0), "cylinder r {radius_m}");
        }
        // A 3 cm ball: sqrt(2) pi / acos(1 - 0.1 / 30) = 54.4, so 56 around and 3,024 triangles
        // (9,120 with the fixed 96); a 3 cm can: 38.5, so 40 around.
        assert_eq!(sphere_segments(0.03), 56);
        assert_eq!(cylinder_segments(0.03), 40);
        assert_eq!(sphere_segments(1e-6), 8);
        assert_eq!(cylinder_segments(100.0), 512);
    }
}
