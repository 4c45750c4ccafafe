//! Collision shapes for rapier: scene primitives, and meshes made dynamic as a compound of convex
//! parts that follows the mesh's surface, cached per process so a mesh is decomposed once however
//! many trials use it.
//!
//! Each convex part becomes its own collider on the object's body (not one compound collider:
//! rapier's persistent contact manifolds between a compound's parts and a finger reported contacts
//! 8 to 30 mm from any part, which pushed objects the gripper never touched).
//!
//! **The decomposition** (a "shell" of convex parts): the mesh's triangles are bucketed by their
//! centroids into cubes of `PATCH_CELL_M`; within a cube, each connected patch of triangles
//! becomes one part: the convex hull of its vertices and of the same vertices moved inward along
//! each triangle's normal by the local thickness (a ray cast from the triangle inward to the
//! opposite surface, at most `SHELL_DEPTH_M`, at least 0.5 mm). A thin wall (a mug's, a bowl's, a
//! tape roll's) is covered exactly; a solid is covered to `SHELL_DEPTH_M` under its surface, deeper
//! than any contact sinks. A part bulges into empty space by the sagitta of its patch (measured,
//! `examples/decomposition_figures.rs`: 0.65 mm on the tape roll, 4.1 mm on the mug), and where
//! the inward ray finds no surface within `SHELL_DEPTH_M` across a thin feature it pokes out of
//! the far side (about 10 mm on generated spray bottles, 14.7 mm on a hammer); VHACD's parts fill
//! a mug's cavity and a bowl's interior by 1 to 5 cm, so the fingers collided with surfaces the
//! camera (which renders the mesh itself) never saw.
//!
//! **The choice** is [`DECOMPOSITION`], in this one place: the shell's parts merged while their
//! hulls keep within a millimetre of the solid (`super::merged_shell`: half the parts on generated
//! objects, under a third on the mug, every cavity the shell keeps), with the stiffer contacts it
//! needs (`TrialConfig::contact_frequency_hz`, 960 Hz: rapier's contact stiffness grows with the
//! contact points under a pad, so at 120 Hz the pads passed through a one-part shaft). The shell
//! itself and parry's VHACD ([`Decomposition`]) were measured against it
//! (docs/results.md#mesh-decomposition-issue-46-2026-12-24 and "Soft contacts on thin parts").
//!
//! Each part is stored about its own centre (a pose in the compound): parry's f32 GJK misjudges
//! a hull a few centimetres from its local origin, which once made a finger 18 mm away "touch" a
//! tape roll.
//!
//! **Mass**: the centre of mass and inertia of the solid the closed mesh bounds (its volume
//! integrals), scaled to the object's mass; a mesh that bounds no volume falls back to the parts'.

use crate::objects::mesh::{TriangleMesh, load_mesh};
use crate::scene::{MeshFile, Shape};
use crate::util::error::Result;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::parry::shape::TriMesh;
use rapier3d::prelude::{MassProperties, SharedShape};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// Edge of the cubes the surface is cut into, one convex part per connected patch in each, m.
pub const PATCH_CELL_M: f64 = 0.015;
/// The deepest a part reaches under the surface, m.
pub const SHELL_DEPTH_M: f64 = 0.01;
/// The thinnest a part is, m.
pub const THINNEST_PART_M: f64 = 0.0005;

/// An object's collision geometry: convex parts (one collider each on the object's body) and
/// the mass properties of the solid at density 1, in the object's frame.
#[derive(Clone)]
pub struct ObjectShape {
    /// The parts with their poses in the object frame.
    pub parts: Vec<(Pose, SharedShape)>,
    /// Mass properties of the solid at density 1 (scale them to the object's mass).
    pub unit_mass: MassProperties,
}

type CacheKey = (PathBuf, [u64; 3]);

fn cache() -> &'static Mutex<HashMap<CacheKey, ObjectShape>> {
    static CACHE: OnceLock<Mutex<HashMap<CacheKey, ObjectShape>>> = OnceLock::new();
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

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// How a mesh becomes convex parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decomposition {
    /// One part per connected patch of each [`PATCH_CELL_M`] cube (see the module docs).
    Shell,
    /// The shell's parts merged while their hulls stay within
    /// [`super::merged_shell::MERGE_BULGE_M`] of the solid ([`super::merged_shell`]).
    MergedShell,
    /// parry's VHACD at this voxel resolution and concavity, its hulls as the parts (for
    /// comparison: it fills cavities, see the module docs).
    Vhacd {
        /// Voxels along the longest axis.
        resolution: u32,
        /// The concavity a part may keep, as a fraction of the mesh's size.
        concavity: f64,
    },
}

/// The decomposition every mesh object gets: the one place it is chosen
/// (docs/results.md#decomposition has the figures that chose it).
pub const DECOMPOSITION: Decomposition = Decomposition::MergedShell;

impl Decomposition {
    /// What the parts depend on besides the mesh, for the disk cache's key.
    fn parameters(self) -> Vec<f64> {
        let shell = vec![PATCH_CELL_M, SHELL_DEPTH_M, THINNEST_PART_M];
        match self {
            // The shell's key as it was before the other methods, so its cache files stay valid.
            Self::Shell => shell,
            Self::MergedShell => [
                shell,
                vec![
                    1.0,
                    super::merged_shell::MERGE_BULGE_M,
                    super::merged_shell::SAMPLE_SPACING_M,
                ],
            ]
            .concat(),
            Self::Vhacd {
                resolution,
                concavity,
            } => vec![2.0, f64::from(resolution), concavity],
        }
    }
}

/// The decomposition of a mesh by [`DECOMPOSITION`] (see the module docs).
pub fn decompose(mesh: &TriangleMesh) -> ObjectShape {
    decompose_with(mesh, DECOMPOSITION)
}

/// The decomposition of a mesh by `method`.
pub fn decompose_with(mesh: &TriangleMesh, method: Decomposition) -> ObjectShape {
    assemble(mesh, &part_point_sets(mesh, method))
}

use super::decomposition_cache::PointSet;

/// What [`DECOMPOSITION`] depends on besides the mesh, for the disk cache's key.
fn parameters() -> Vec<f64> {
    DECOMPOSITION.parameters()
}

/// The disk-cache file of the mesh at `path` scaled by `scale` (see
/// [`super::decomposition_cache`]): where it is, or would be.
pub fn decomposition_cache_file(path: &Path, scale: [f64; 3]) -> Result<PathBuf> {
    super::decomposition_cache::cache_file(path, scale, &parameters())
}

/// The disk cache's point sets of the mesh at `path`, when it has a valid file.
pub fn cached_decomposition(path: &Path, scale: [f64; 3]) -> Result<Option<Vec<PointSet>>> {
    super::decomposition_cache::read(path, scale, &parameters())
}

/// The point sets of the parts `method` makes (see the module docs): the slow half of the
/// decomposition, what the disk cache keeps.
fn part_point_sets(mesh: &TriangleMesh, method: Decomposition) -> Vec<PointSet> {
    // Outward normals need the winding: a negative signed volume means inward-wound faces.
    let outward = if signed_volume_m3(mesh) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let parts = match method {
        Decomposition::Shell => shell_parts(mesh, outward),
        Decomposition::MergedShell => super::merged_shell::merge(mesh, shell_parts(mesh, outward)),
        Decomposition::Vhacd {
            resolution,
            concavity,
        } => vhacd_parts(mesh, resolution, concavity),
    };
    parts
        .into_iter()
        .filter(|points| !points.is_empty())
        .map(|points| {
            let centre = points.iter().fold(Vector::ZERO, |a, p| a + *p) / points.len() as f32;
            let local: Vec<Vector> = points.iter().map(|p| *p - centre).collect();
            (centre, local)
        })
        .collect()
}

/// The shell's parts, each its points in the object frame.
fn shell_parts(mesh: &TriangleMesh, outward: f64) -> Vec<Vec<Vector>> {
    let (vertices, triangles) = mesh_arrays(mesh);
    let shells = shell_triangles(mesh, &vertices, &triangles, outward);
    let (vertex_id, vertex_count) = mesh.position_ids();
    let mut parent: Vec<usize> = (0..vertex_count).collect();
    let mut parts = Vec::new();
    for members in cells(mesh, &shells) {
        parts.extend(cell_patches(
            mesh,
            &members,
            &shells,
            &vertex_id,
            &mut parent,
        ));
    }
    parts
}

/// The shell's parts of `mesh` (either winding), for the merge's tests.
#[cfg(test)]
pub(super) fn shell_parts_for_tests(mesh: &TriangleMesh) -> Vec<Vec<Vector>> {
    let outward = if signed_volume_m3(mesh) < 0.0 {
        -1.0
    } else {
        1.0
    };
    shell_parts(mesh, outward)
}

/// parry's VHACD hulls of the mesh, each its vertices.
fn vhacd_parts(mesh: &TriangleMesh, resolution: u32, concavity: f64) -> Vec<Vec<Vector>> {
    use rapier3d::parry::transformation::vhacd::{VHACD, VHACDParameters};
    let (vertices, triangles) = mesh_arrays(mesh);
    let params = VHACDParameters {
        resolution,
        concavity: concavity as f32,
        ..VHACDParameters::default()
    };
    // parry's VHACD can panic in its hull code on some meshes (an `InternalError` unwrapped):
    // such a mesh gets no parts here, so the whole mesh's hull stands in (`assemble`).
    std::panic::catch_unwind(|| {
        VHACD::decompose(&params, &vertices, &triangles, false)
            .compute_convex_hulls(params.convex_hull_downsampling)
            .into_iter()
            .map(|(points, _)| points)
            .collect()
    })
    .unwrap_or_default()
}

/// The parts' hulls (each stored about its own centre: parry's f32 GJK misjudges a hull a few
/// centimetres from its local origin) and the solid's mass properties.
fn assemble(mesh: &TriangleMesh, sets: &[PointSet]) -> ObjectShape {
    let (vertices, triangles) = mesh_arrays(mesh);
    let signed_volume = signed_volume_m3(mesh);
    let mut parts: Vec<(Pose, SharedShape)> = sets
        .iter()
        .filter_map(|(centre, local)| {
            SharedShape::convex_hull(local).map(|hull| (Pose::from_translation(*centre), hull))
        })
        .collect();
    if parts.is_empty() {
        // Nothing usable: the hull of the whole mesh, or a millimetre ball for no mesh at all.
        let hull = SharedShape::convex_hull(&vertices).unwrap_or_else(|| SharedShape::ball(1e-3));
        parts.push((Pose::IDENTITY, hull));
    }
    let unit_mass = if signed_volume.abs() > 1e-12 {
        // An inward-wound mesh gives the same integrals with their signs flipped: take magnitudes.
        let mp = MassProperties::from_trimesh(1.0, &vertices, &triangles);
        MassProperties::with_principal_inertia_frame(
            mp.local_com,
            mp.mass().abs(),
            mp.principal_inertia().abs(),
            mp.principal_inertia_local_frame,
        )
    } else {
        parts
            .iter()
            .map(|(pose, part)| part.mass_properties(1.0).transform_by(pose))
            .sum()
    };
    ObjectShape { parts, unit_mass }
}

/// Vertex `i` of `mesh` in f64.
fn vertex(mesh: &TriangleMesh, i: u32) -> nalgebra::Vector3<f64> {
    let v = mesh.vertices[i as usize];
    nalgebra::Vector3::new(v[0], v[1], v[2])
}

/// The mesh's signed volume, m^3 (negative when its faces are wound inward).
fn signed_volume_m3(mesh: &TriangleMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertex(mesh, i));
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

/// Each triangle's outward normal and the depth of its shell (to the surface behind it, within
/// [`THINNEST_PART_M`], [`SHELL_DEPTH_M`]); `None` for a degenerate triangle.
fn shell_triangles(
    mesh: &TriangleMesh,
    vertices: &[Vector],
    triangles: &[[u32; 3]],
    outward: f64,
) -> Vec<Option<(nalgebra::Vector3<f64>, f64)>> {
    let caster = TriMesh::new(vertices.to_vec(), triangles.to_vec()).ok();
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertex(mesh, i));
            let n = ((b - a).cross(&(c - a)) * outward).try_normalize(1e-15)?;
            let origin = (a + b + c) / 3.0 - n * 1e-6;
            let depth = caster
                .as_ref()
                .and_then(|m| {
                    let ray = Ray::new(
                        Vector::new(origin.x as f32, origin.y as f32, origin.z as f32),
                        Vector::new(-n.x as f32, -n.y as f32, -n.z as f32),
                    );
                    m.cast_local_ray(&ray, SHELL_DEPTH_M as f32, false)
                })
                .map_or(SHELL_DEPTH_M, f64::from)
                .clamp(THINNEST_PART_M, SHELL_DEPTH_M);
            Some((n, depth))
        })
        .collect()
}

/// The non-degenerate triangles grouped by the [`PATCH_CELL_M`] cube their centroid is in, cubes
/// in index order, triangles in mesh order.
fn cells(mesh: &TriangleMesh, shells: &[Option<(nalgebra::Vector3<f64>, f64)>]) -> Vec<Vec<usize>> {
    let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (k, t) in mesh.triangles.iter().enumerate() {
        if shells[k].is_some() {
            let [a, b, c] = t.map(|i| vertex(mesh, i));
            let centroid = (a + b + c) / 3.0;
            cells
                .entry(centroid.map(|x| (x / PATCH_CELL_M).floor() as i64).into())
                .or_default()
                .push(k);
        }
    }
    let mut keyed: Vec<([i64; 3], Vec<usize>)> = cells.into_iter().collect();
    keyed.sort_unstable_by_key(|(key, _)| *key);
    keyed.into_iter().map(|(_, members)| members).collect()
}

/// The points of each connected patch (triangles sharing a vertex) of one cube's triangles:
/// every vertex and its copy pushed in by the triangle's shell depth. `parent` is a union-find
/// over merged vertex ids, all roots on entry and on return.
fn cell_patches(
    mesh: &TriangleMesh,
    members: &[usize],
    shells: &[Option<(nalgebra::Vector3<f64>, f64)>],
    vertex_id: &[usize],
    parent: &mut [usize],
) -> Vec<Vec<Vector>> {
    for &k in members {
        let t = mesh.triangles[k];
        let r0 = find(parent, vertex_id[t[0] as usize]);
        for &v in &t[1..] {
            let r = find(parent, vertex_id[v as usize]);
            parent[r] = r0;
        }
    }
    let mut patches: Vec<(usize, Vec<Vector>)> = Vec::new();
    for &k in members {
        let t = mesh.triangles[k];
        let root = find(parent, vertex_id[t[0] as usize]);
        let (n, depth) = shells[k].expect("bucketed triangles have a normal");
        let points = match patches.iter_mut().find(|(r, _)| *r == root) {
            Some((_, p)) => p,
            None => {
                patches.push((root, Vec::new()));
                &mut patches.last_mut().expect("just pushed").1
            }
        };
        for &v in &t {
            let p = vertex(mesh, v);
            let q = p - n * depth;
            points.push(Vector::new(p.x as f32, p.y as f32, p.z as f32));
            points.push(Vector::new(q.x as f32, q.y as f32, q.z as f32));
        }
    }
    // Reset the union-find for the next cube.
    for &k in members {
        for &v in &mesh.triangles[k] {
            let id = vertex_id[v as usize];
            parent[id] = id;
        }
    }
    patches.into_iter().map(|(_, points)| points).collect()
}

/// The decomposition of the mesh file at `path` scaled by `scale`: from this process's cache
/// when it was made before, else from the disk cache beside the mesh when that matches (see
/// [`super::decomposition_cache`]), else made (and written there).
pub fn decomposed_mesh(path: &Path, scale: [f64; 3]) -> Result<ObjectShape> {
    let key = (path.to_path_buf(), scale.map(f64::to_bits));
    if let Some(shape) = cache().lock().expect("the shape cache lock").get(&key) {
        return Ok(shape.clone());
    }
    let mesh = load_mesh(path, scale)?;
    let shape = match cached_decomposition(path, scale)? {
        Some(sets) => assemble(&mesh, &sets),
        None => {
            let sets = part_point_sets(&mesh, DECOMPOSITION);
            super::decomposition_cache::write(path, scale, &parameters(), &sets);
            assemble(&mesh, &sets)
        }
    };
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

/// The collision geometry of a scene object in its frame (rapier cylinders and capsules run along
/// Y, scene ones along Z: turned a quarter about X). `mesh` is the resolved mesh file of a mesh
/// or URDF object.
pub fn object_shape(shape: &Shape, mesh: Option<&MeshFile>) -> Result<ObjectShape> {
    let along_z = Pose::from_rotation(Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2));
    let (primitive, pose) = match shape {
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
        Shape::Mesh { .. } | Shape::Urdf { .. } => {
            let mesh = mesh.expect("a mesh or URDF object has a resolved mesh");
            return decomposed_mesh(&mesh.path, [mesh.scale; 3]);
        }
    };
    Ok(ObjectShape {
        unit_mass: primitive.mass_properties(1.0).transform_by(&pose),
        parts: vec![(pose, primitive)],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every part's hull vertices, as bits.
    fn bits(shape: &ObjectShape) -> Vec<Vec<u32>> {
        shape
            .parts
            .iter()
            .map(|(pose, part)| {
                let hull = part.as_convex_polyhedron().expect("a hull");
                let mut v: Vec<u32> = pose.translation.to_array().map(f32::to_bits).to_vec();
                v.extend(
                    hull.points()
                        .iter()
                        .flat_map(|p| p.to_array().map(f32::to_bits)),
                );
                v
            })
            .collect()
    }

    #[test]
    fn a_decomposition_from_the_disk_cache_is_the_same_bits() {
        let dir = tempfile::tempdir().unwrap();
        let mesh_path = dir.path().join("mug.obj");
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes/mug.obj");
        std::fs::copy(&source, &mesh_path).unwrap();
        let mesh = load_mesh(&mesh_path, [1.0; 3]).unwrap();
        let fresh = decompose(&mesh);
        // The first call decomposes and writes the cache file; the file then gives the same parts.
        let first = decomposed_mesh(&mesh_path, [1.0; 3]).unwrap();
        let file = decomposition_cache_file(&mesh_path, [1.0; 3]).unwrap();
        assert!(file.is_file());
        let sets = cached_decomposition(&mesh_path, [1.0; 3])
            .unwrap()
            .expect("the cache file reads back");
        let cached = assemble(&mesh, &sets);
        assert_eq!(bits(&fresh), bits(&first));
        assert_eq!(bits(&fresh), bits(&cached));
        assert_eq!(
            fresh.unit_mass.mass().to_bits(),
            cached.unit_mass.mass().to_bits()
        );
        // Another scale is another key; an edited mesh is another key (the old file unread).
        let other = decomposition_cache_file(&mesh_path, [2.0; 3]).unwrap();
        assert_ne!(file, other);
        let mut text = std::fs::read_to_string(&mesh_path).unwrap();
        text.push_str("\n# edited\n");
        std::fs::write(&mesh_path, text).unwrap();
        assert!(
            cached_decomposition(&mesh_path, [1.0; 3])
                .unwrap()
                .is_none()
        );
    }
}
