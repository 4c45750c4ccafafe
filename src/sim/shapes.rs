//! Collision shapes for rapier: scene primitives, and meshes made dynamic by convex decomposition
//! (VHACD), cached per process so a mesh is decomposed once however many trials use it.

use crate::error::Result;
use crate::mesh::{TriangleMesh, load_mesh};
use crate::scene::Shape;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::transformation::vhacd::VHACDParameters;
use rapier3d::prelude::SharedShape;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// Voxel resolution of the convex decomposition (parry's default is 64).
pub const DECOMPOSITION_RESOLUTION: u32 = 64;
/// Largest concavity a convex part may hide, as a fraction of the mesh size (parry's default is
/// 0.01, which let the parts of a tape roll bulge 5 mm into its 50 mm hole; 0.002 keeps holes and
/// mug interiors open at about the same cost).
pub const DECOMPOSITION_CONCAVITY: f32 = 0.002;

type CacheKey = (PathBuf, [u64; 3]);

fn cache() -> &'static Mutex<HashMap<CacheKey, SharedShape>> {
    static CACHE: OnceLock<Mutex<HashMap<CacheKey, SharedShape>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

fn mesh_arrays(mesh: &TriangleMesh) -> (Vec<Vector>, Vec<[u32; 3]>) {
    (
        mesh.vertices
            .iter()
            .map(|v| Vector::new(v[0] as f32, v[1] as f32, v[2] as f32))
            .collect(),
        mesh.triangles.clone(),
    )
}

/// A dynamic shape for a triangle mesh: its convex decomposition.
pub fn decompose(mesh: &TriangleMesh) -> SharedShape {
    let (vertices, indices) = mesh_arrays(mesh);
    let params = VHACDParameters {
        resolution: DECOMPOSITION_RESOLUTION,
        concavity: DECOMPOSITION_CONCAVITY,
        ..Default::default()
    };
    SharedShape::convex_decomposition_with_params(&vertices, &indices, &params)
}

/// The convex decomposition of the mesh file at `path` scaled by `scale`, from the cache when it
/// was made before in this process.
pub fn decomposed_mesh(path: &Path, scale: [f64; 3]) -> Result<SharedShape> {
    let key = (path.to_path_buf(), scale.map(f64::to_bits));
    if let Some(shape) = cache().lock().expect("the shape cache lock").get(&key) {
        return Ok(shape.clone());
    }
    let mesh = load_mesh(path, scale)?;
    let shape = decompose(&mesh);
    cache()
        .lock()
        .expect("the shape cache lock")
        .insert(key, shape.clone());
    Ok(shape)
}

/// A convex hull shape for a mesh (gripper links), or `None` when the points are degenerate.
pub fn hull(mesh: &TriangleMesh) -> Option<SharedShape> {
    let (vertices, _) = mesh_arrays(mesh);
    SharedShape::convex_hull(&vertices)
}

/// The shape of a scene object and its pose in the object frame (rapier cylinders and capsules run
/// along Y, scene ones along Z: turned a quarter about X). `mesh_path` is the resolved mesh file.
pub fn object_shape(shape: &Shape, mesh_path: Option<&Path>) -> Result<(SharedShape, Pose)> {
    let along_z = Pose::from_rotation(Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2));
    Ok(match shape {
        Shape::Box { size_m } => (
            SharedShape::cuboid(
                (size_m.0 / 2.0) as f32,
                (size_m.1 / 2.0) as f32,
                (size_m.2 / 2.0) as f32,
            ),
            Pose::IDENTITY,
        ),
        Shape::Cylinder { radius_m, height_m } => (
            SharedShape::cylinder((height_m / 2.0) as f32, *radius_m as f32),
            along_z,
        ),
        Shape::Sphere { radius_m } => (SharedShape::ball(*radius_m as f32), Pose::IDENTITY),
        Shape::Capsule { radius_m, length_m } => (
            SharedShape::capsule_y((length_m / 2.0) as f32, *radius_m as f32),
            along_z,
        ),
        Shape::Mesh { scale, .. } => {
            let path = mesh_path.expect("a mesh object has a resolved mesh path");
            (decomposed_mesh(path, [*scale; 3])?, Pose::IDENTITY)
        }
    })
}
