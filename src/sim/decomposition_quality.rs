//! How well a decomposition stands for its mesh, the figures the choice of
//! [`super::shapes::DECOMPOSITION`] is made on: the parts; the solid's volume and the parts'
//! (their union, on a grid); the volume of the parts out of the solid (a filled cavity); how far
//! the parts' surfaces reach out of the solid and how far the mesh's surface lies from the parts
//! (the two one-sided Hausdorff distances, sampled); and the cavity test: a small ball dropped
//! above the centre of mass comes to rest below the rim, on top, or falls through.

use super::merged_shell::{Solid, wide};
use super::shapes::{Decomposition, ObjectShape, decompose_with};
use crate::objects::mesh::TriangleMesh;
use rapier3d::math::Vector;
use rapier3d::prelude::*;
use serde::Serialize;

/// The radius of the cavity test's ball, m.
pub const CAVITY_BALL_RADIUS_M: f64 = 0.005;
/// Grid cells along the mesh box's longest side for the volumes.
const VOLUME_CELLS: f64 = 60.0;

/// Where the cavity test's ball came to rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BallRest {
    /// Below the rim, within the mesh's footprint: the cavity is open.
    Inside,
    /// At or above the top: there is no open cavity above the centre of mass.
    OnTop,
    /// Off the footprint or below the bottom: it fell past or through.
    Away,
}

/// The figures of one decomposition of one mesh (see the module docs).
#[derive(Debug, Clone, Serialize)]
pub struct DecompositionQuality {
    /// Convex parts.
    pub parts: usize,
    /// Parts parry built no sound polyhedron of ([`super::merged_shell::sound_hull`]).
    pub unsound_parts: usize,
    /// The solid's volume (the mesh's volume integral), m^3.
    pub mesh_volume_m3: f64,
    /// Whether the mesh bounds a solid (closed, every edge shared by two triangles, and oriented):
    /// without one, nothing is inside it, and the figures out of the solid are those off its
    /// surface.
    pub closed: bool,
    /// The solid on the same grid as the parts, m^3 (how far the grid is from the integral).
    pub solid_grid_m3: f64,
    /// The parts' union, m^3 (grid estimate).
    pub parts_volume_m3: f64,
    /// The parts' union out of the solid, m^3 (grid estimate; filled cavities).
    pub outside_volume_m3: f64,
    /// The farthest a part's surface reaches out of the solid, m (sampled).
    pub reach_out_m: f64,
    /// The farthest the mesh's surface lies from every part, m (sampled: vertices and centroids).
    pub uncovered_m: f64,
    /// The cavity test.
    pub ball: BallRest,
    /// The ball's rest height below the mesh's top, m.
    pub ball_below_top_m: f64,
}

/// The figures of `method` on `mesh` (the mesh frame: z up).
pub fn decomposition_quality(mesh: &TriangleMesh, method: Decomposition) -> DecompositionQuality {
    let shape = decompose_with(mesh, method);
    let solid = Solid::new(mesh);
    let (low, high) = bounds(mesh);
    let planes = part_planes(&shape);
    let (parts_volume_m3, outside_volume_m3, solid_grid_m3) =
        volumes(&planes, solid.as_ref(), low, high);
    let reach_out_m = (shape.parts.iter())
        .filter_map(|(pose, part)| {
            let (local, faces) = part.as_convex_polyhedron()?.to_trimesh();
            let vertices: Vec<Vector> = local.iter().map(|p| *pose * *p).collect();
            let solid = solid.as_ref()?;
            Some(solid.surface_outside_m(&vertices, &faces, f64::INFINITY))
        })
        .fold(0.0, f64::max);
    let uncovered_m = uncovered(mesh, &planes);
    let (ball, ball_below_top_m) = cavity_test(&shape, low, high);
    DecompositionQuality {
        parts: shape.parts.len(),
        unsound_parts: (shape.parts.iter())
            .filter(|(pose, part)| {
                part.as_convex_polyhedron().is_none_or(|poly| {
                    let points: Vec<Vector> = poly.points().iter().map(|p| *pose * *p).collect();
                    !super::merged_shell::sound_hull(&points)
                })
            })
            .count(),
        mesh_volume_m3: f64::from(shape.unit_mass.mass()).abs(),
        closed: solid.as_ref().is_some_and(Solid::is_closed),
        solid_grid_m3,
        parts_volume_m3,
        outside_volume_m3,
        reach_out_m,
        uncovered_m,
        ball,
        ball_below_top_m,
    }
}

fn bounds(mesh: &TriangleMesh) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let mut low = nalgebra::Vector3::repeat(f64::MAX);
    let mut high = nalgebra::Vector3::repeat(f64::MIN);
    for v in &mesh.vertices {
        let v = nalgebra::Vector3::from(*v);
        low = low.inf(&v);
        high = high.sup(&v);
    }
    (low, high)
}

/// A part's face planes in the object frame, each an outward unit normal, a point on it and the
/// face's area (f64, [`super::merged_shell::face_planes`]: a hull of many points has sliver faces
/// whose f32 normals were off by enough to put a point 40 mm "beyond" them).
type Planes = Vec<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>, f64)>;

/// Every part's planes (parry's `contains_point` on a convex polyhedron said "inside" of points
/// outside its faces).
fn part_planes(shape: &ObjectShape) -> Vec<Planes> {
    (shape.parts.iter())
        .filter_map(|(pose, part)| {
            let (local, faces) = part.as_convex_polyhedron()?.to_trimesh();
            let v: Vec<nalgebra::Vector3<f64>> = local.iter().map(|p| wide(*pose * *p)).collect();
            Some(super::merged_shell::face_planes(&v, &faces))
        })
        .collect()
}

/// Whether `p` is in any part of `planes`.
fn in_parts(planes: &[Planes], p: Vector) -> bool {
    let p = wide(p);
    planes
        .iter()
        .any(|part| part.iter().all(|(n, a, _)| n.dot(&(p - a)) <= 0.0))
}

/// The union of the parts of `planes`, its part out of the solid, and the solid, m^3, on a grid
/// over the box.
fn volumes(
    planes: &[Planes],
    solid: Option<&Solid>,
    low: nalgebra::Vector3<f64>,
    high: nalgebra::Vector3<f64>,
) -> (f64, f64, f64) {
    let size = high - low;
    let cell = size.max() / VOLUME_CELLS;
    let counts = size.map(|s| (s / cell).ceil().max(1.0) as usize);
    let (mut parts, mut outside, mut inside) = (0usize, 0usize, 0usize);
    for i in 0..counts.x {
        for j in 0..counts.y {
            for k in 0..counts.z {
                let p = low
                    + nalgebra::Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * cell;
                let p = Vector::new(p.x as f32, p.y as f32, p.z as f32);
                let in_solid = solid.is_some_and(|s| s.contains(p));
                inside += usize::from(in_solid);
                if in_parts(planes, p) {
                    parts += 1;
                    outside += usize::from(!in_solid);
                }
            }
        }
    }
    let v = cell.powi(3);
    (parts as f64 * v, outside as f64 * v, inside as f64 * v)
}

/// The farthest a mesh vertex or triangle centroid lies from every part of `planes`, m: per part, the
/// largest distance of the point beyond one of its face planes (0 inside; the distance itself when
/// a face is nearest, a lower bound near an edge or corner: parry's distance to a large hull was
/// off by up to a millimetre).
fn uncovered(mesh: &TriangleMesh, planes: &[Planes]) -> f64 {
    let point = |v: [f64; 3]| Vector::new(v[0] as f32, v[1] as f32, v[2] as f32);
    let mut samples: Vec<Vector> = mesh.vertices.iter().map(|v| point(*v)).collect();
    samples.extend(mesh.triangles.iter().map(|t| {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        point([0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0))
    }));
    samples
        .iter()
        .map(|p| {
            (planes.iter())
                .map(|part| {
                    (part.iter())
                        .map(|(n, a, _)| n.dot(&(wide(*p) - a)).max(0.0))
                        .fold(0.0, f64::max)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// Drops a [`CAVITY_BALL_RADIUS_M`] ball from 2 cm above the top, over the centre of mass, onto
/// the fixed parts; where it rests after 2 s (1/240 s steps), and how far below the top.
fn cavity_test(
    shape: &ObjectShape,
    low: nalgebra::Vector3<f64>,
    high: nalgebra::Vector3<f64>,
) -> (BallRest, f64) {
    let mut world = PhysicsWorld {
        gravity: Vector::new(0.0, 0.0, -9.81),
        ..Default::default()
    };
    world.integration_parameters.dt = 1.0 / 240.0;
    world.integration_parameters.length_unit = 0.1;
    let object = world.bodies.insert(RigidBodyBuilder::fixed().build());
    for (pose, part) in &shape.parts {
        world.colliders.insert_with_parent(
            ColliderBuilder::new(part.clone()).position(*pose).build(),
            object,
            &mut world.bodies,
        );
    }
    let com = shape.unit_mass.local_com;
    let r = CAVITY_BALL_RADIUS_M as f32;
    let ball = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(com.x, com.y, high.z as f32 + 0.02 + r))
            .ccd_enabled(true)
            .build(),
    );
    world.colliders.insert_with_parent(
        ColliderBuilder::ball(r).density(1000.0).build(),
        ball,
        &mut world.bodies,
    );
    for _ in 0..480 {
        world.step_with_events(&(), &());
    }
    let at = world.bodies[ball].translation();
    let (x, y, z) = (f64::from(at.x), f64::from(at.y), f64::from(at.z));
    let below_top_m = high.z - (z - CAVITY_BALL_RADIUS_M);
    let within = x > low.x && x < high.x && y > low.y && y < high.y && z > low.z;
    let rest = if !within {
        BallRest::Away
    } else if below_top_m > CAVITY_BALL_RADIUS_M {
        BallRest::Inside
    } else {
        BallRest::OnTop
    };
    (rest, below_top_m)
}
