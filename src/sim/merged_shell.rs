//! Fewer convex parts that keep cavities: the shell's parts ([`super::shapes`]) merged greedily,
//! two at a time, while the convex hull of the pair stays within [`MERGE_BULGE_M`] of the solid
//! the mesh bounds.
//!
//! A pair's **bulge** is how far its hull reaches out of the solid: the largest distance to the
//! mesh's surface of the hull's surface points that lie outside it (sampled on each hull face on a
//! barycentric grid of at most [`SAMPLE_SPACING_M`], its corners, edge midpoints and centroid
//! among them; points inside the solid count 0). A hull that spans a mug's cavity, a bowl's
//! interior, a tape roll's hole or a handle's opening has face points in that empty space, far
//! from any surface, so it is refused; two slabs of one wall, or the parts of a solid's convex
//! region, merge with a bulge of 0. A mesh that bounds no solid (open, or not every edge shared
//! by exactly two triangles) has no inside: every sampled point must then lie within the bound of
//! its surface.
//!
//! A merge is taken only when parry builds a sound polyhedron of the merged hull ([`sound_hull`]).
//! Candidates are the pairs whose boxes, grown by the bound, overlap; the pair of least bulge is
//! merged first (ties: the lower indices), its neighbours re-measured, until no pair is within
//! the bound. A merged part keeps only its hull's vertices. The order is fixed, so the same mesh
//! gives the same parts, bit for bit.

use crate::objects::mesh::TriangleMesh;
use rapier3d::math::Vector;
use rapier3d::parry::query::PointQueryWithLocation;
use rapier3d::parry::shape::{TriMesh, TriMeshFlags};
use rapier3d::parry::transformation::try_convex_hull;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// The farthest a merged pair's hull may reach out of the solid, m (the scale of the shell's own
/// patches' sagitta; set before any figure was measured).
pub const MERGE_BULGE_M: f64 = 0.001;
/// How far a vertex of a sound hull may lie beyond one of its faces' planes, m (parry merges
/// nearly coplanar faces into one polygon, whose fan triangles then tilt by a few micrometres).
const SOUND_SLACK_M: f64 = 1e-5;
/// The widest spacing of the points sampled on a hull face, m.
pub const SAMPLE_SPACING_M: f64 = 0.004;
/// The most sample rows along a face's longest edge (a face of 64 mm or more is sampled coarser).
const MAX_SAMPLE_ROWS: usize = 16;

/// The surface a bulge is measured against.
pub(super) struct Solid {
    mesh: TriMesh,
    /// Whether the mesh is closed and oriented, so that inside counts 0.
    closed: bool,
}

impl Solid {
    /// The solid `mesh` bounds (either winding), or `None` when parry cannot build its surface.
    pub(super) fn new(mesh: &TriangleMesh) -> Option<Self> {
        let vertices: Vec<Vector> = (mesh.vertices.iter())
            .map(|v| Vector::new(v[0] as f32, v[1] as f32, v[2] as f32))
            .collect();
        // Pseudo-normals need outward winding.
        let inward = crate::objects::volume_m3(mesh) < 0.0;
        let triangles: Vec<[u32; 3]> = (mesh.triangles.iter())
            .map(|t| if inward { [t[0], t[2], t[1]] } else { *t })
            .collect();
        let closed = is_closed(mesh);
        let flags = if closed {
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES
        } else {
            TriMeshFlags::empty()
        };
        let mesh = TriMesh::with_flags(vertices, triangles, flags).ok()?;
        let closed = closed && mesh.pseudo_normals().is_some();
        Some(Self { mesh, closed })
    }

    /// Whether the mesh bounds a solid (see [`Solid::contains`]).
    pub(super) fn is_closed(&self) -> bool {
        self.closed
    }

    /// Whether `p` is inside the solid (never, for a mesh that bounds none).
    pub(super) fn contains(&self, p: Vector) -> bool {
        self.closed
            && (self.mesh)
                .project_local_point_and_get_location(p, true)
                .0
                .is_inside
    }

    /// How far `p` lies out of the solid (closed), or from the surface (open), m.
    fn outside_m(&self, p: Vector) -> f64 {
        let (projection, _) = self
            .mesh
            .project_local_point_and_get_location(p, self.closed);
        if self.closed && projection.is_inside {
            0.0
        } else {
            f64::from((projection.point - p).length())
        }
    }

    /// The farthest point of the surface of the convex polyhedron `vertices`, `faces` out of the
    /// solid (see the module docs for the sampling), m; stops measuring once past `limit`.
    pub(super) fn surface_outside_m(
        &self,
        vertices: &[Vector],
        faces: &[[u32; 3]],
        limit: f64,
    ) -> f64 {
        let mut worst = 0.0f64;
        for f in faces {
            let [a, b, c] = f.map(|i| vertices[i as usize]);
            let longest = (b - a).length().max((c - b).length()).max((a - c).length());
            let rows =
                ((f64::from(longest) / SAMPLE_SPACING_M).ceil() as usize).clamp(2, MAX_SAMPLE_ROWS);
            for i in 0..=rows {
                for j in 0..=rows - i {
                    let (u, v) = (i as f32 / rows as f32, j as f32 / rows as f32);
                    worst = worst.max(self.outside_m(a + (b - a) * u + (c - a) * v));
                    if worst > limit {
                        return worst;
                    }
                }
            }
        }
        worst
    }

    /// The bulge of the hull of `points` and the hull's vertices, or `None` when they span no
    /// volume; stops measuring once past `limit`.
    fn bulge_m(&self, points: &[Vector], limit: f64) -> Option<(f64, Vec<Vector>)> {
        let (vertices, faces) = try_convex_hull(points).ok()?;
        if faces.is_empty() {
            return None;
        }
        Some((self.surface_outside_m(&vertices, &faces, limit), vertices))
    }
}

/// `p` in f64.
pub(super) fn wide(p: Vector) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z))
}

/// The face planes of the convex polyhedron `vertices`, `faces` (f64), each its unit normal
/// turned away from the vertices' centroid, a point on it and the face's area; faces under a
/// square micrometre (a cross product under 2e-12 m^2) are left out.
pub(super) fn face_planes(
    vertices: &[nalgebra::Vector3<f64>],
    faces: &[[u32; 3]],
) -> Vec<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>, f64)> {
    let centroid = vertices.iter().sum::<nalgebra::Vector3<f64>>() / vertices.len().max(1) as f64;
    (faces.iter())
        .filter_map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            let cross = (b - a).cross(&(c - a));
            (cross.norm() > 2e-12).then(|| {
                let n = cross.normalize();
                let n = if n.dot(&(centroid - a)) > 0.0 { -n } else { n };
                (n, a, cross.norm() / 2.0)
            })
        })
        .collect()
}

/// Whether parry builds a sound convex polyhedron of `points` (about their mean, as the parts
/// are stored): every face plane (f64) has every vertex behind it (within [`SOUND_SLACK_M`]) and the centroid strictly
/// behind, and its volume is within 1 % of the volume of its faces' triangles. The hull of many
/// points on a rounded surface can come out unsound (faces merged that are not coplanar): a
/// generated rounded box merged into one part held no grid point at all, and a block of one
/// such part sank 2 mm into the table.
pub(super) fn sound_hull(points: &[Vector]) -> bool {
    let centre = points.iter().fold(Vector::ZERO, |a, p| a + *p) / points.len().max(1) as f32;
    let local: Vec<Vector> = points.iter().map(|p| *p - centre).collect();
    let Some(shape) = rapier3d::prelude::SharedShape::convex_hull(&local) else {
        return false;
    };
    let Some(poly) = shape.as_convex_polyhedron() else {
        return false;
    };
    let (v, faces) = poly.to_trimesh();
    let v: Vec<nalgebra::Vector3<f64>> = v.iter().map(|p| wide(*p)).collect();
    let centroid = v.iter().sum::<nalgebra::Vector3<f64>>() / v.len().max(1) as f64;
    let mut volume = 0.0;
    for (n, a, area) in face_planes(&v, &faces) {
        let depth = n.dot(&(a - centroid));
        if depth <= 0.0 || v.iter().any(|p| n.dot(&(p - a)) > SOUND_SLACK_M) {
            return false;
        }
        volume += area * depth / 3.0;
    }
    let parry = f64::from(shape.mass_properties(1.0).mass());
    volume > 0.0 && ((parry - volume) / volume).abs() < 0.01
}

/// Whether every edge of `mesh` (its vertices merged by position, as the shell's patches are)
/// is shared by exactly two triangles.
fn is_closed(mesh: &TriangleMesh) -> bool {
    let (id, _) = mesh.position_ids();
    let mut edges: HashMap<(usize, usize), u32> = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (id[t[k] as usize], id[t[(k + 1) % 3] as usize]);
            if a != b {
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
    }
    !edges.is_empty() && edges.values().all(|&n| n == 2)
}

/// A candidate merge, ordered so the heap pops the least bulge first, then the lower indices.
struct Candidate {
    bulge_m: f64,
    pair: (usize, usize),
    versions: (u32, u32),
    hull: Vec<Vector>,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        (other.bulge_m.total_cmp(&self.bulge_m)).then_with(|| other.pair.cmp(&self.pair))
    }
}

/// A part being merged: its points (world), its box grown by the bound, its version.
struct Part {
    points: Vec<Vector>,
    low: Vector,
    high: Vector,
    version: u32,
}

impl Part {
    fn new(points: Vec<Vector>, version: u32) -> Self {
        let grow = Vector::splat(MERGE_BULGE_M as f32);
        let low = points
            .iter()
            .fold(Vector::splat(f32::MAX), |a, p| a.min(*p))
            - grow;
        let high = points
            .iter()
            .fold(Vector::splat(f32::MIN), |a, p| a.max(*p))
            + grow;
        Self {
            points,
            low,
            high,
            version,
        }
    }

    fn touches(&self, other: &Part) -> bool {
        self.low.cmple(other.high).all() && other.low.cmple(self.high).all()
    }
}

/// The shell's parts (each its points, object frame) merged as the module docs say. A mesh parry
/// cannot build a surface of keeps its parts as they were.
pub fn merge(mesh: &TriangleMesh, parts: Vec<Vec<Vector>>) -> Vec<Vec<Vector>> {
    let Some(solid) = Solid::new(mesh) else {
        return parts;
    };
    let mut live: Vec<Option<Part>> = parts.into_iter().map(|p| Some(Part::new(p, 0))).collect();
    let mut heap = BinaryHeap::new();
    let measure = |live: &[Option<Part>], i: usize, j: usize| -> Option<Candidate> {
        let (a, b) = (live[i].as_ref()?, live[j].as_ref()?);
        if !a.touches(b) {
            return None;
        }
        let union: Vec<Vector> = a.points.iter().chain(&b.points).copied().collect();
        let (bulge_m, hull) = solid.bulge_m(&union, MERGE_BULGE_M)?;
        (bulge_m <= MERGE_BULGE_M && sound_hull(&hull)).then_some(Candidate {
            bulge_m,
            pair: (i, j),
            versions: (a.version, b.version),
            hull,
        })
    };
    for i in 0..live.len() {
        for j in i + 1..live.len() {
            heap.extend(measure(&live, i, j));
        }
    }
    while let Some(c) = heap.pop() {
        let (i, j) = c.pair;
        let current =
            |k: usize, version: u32| live[k].as_ref().is_some_and(|p| p.version == version);
        if !current(i, c.versions.0) || !current(j, c.versions.1) {
            continue;
        }
        let version = c.versions.0.max(c.versions.1) + 1;
        live[j] = None;
        live[i] = Some(Part::new(c.hull, version));
        for k in (0..live.len()).filter(|&k| k != i) {
            heap.extend(measure(&live, i.min(k), i.max(k)));
        }
    }
    live.into_iter().flatten().map(|p| p.points).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::decomposition_quality::{BallRest, decomposition_quality};
    use crate::sim::shapes::Decomposition;

    /// A closed box of `size` (outward winding), 12 triangles.
    fn box_mesh(size: [f64; 3]) -> TriangleMesh {
        let [x, y, z] = size.map(|s| s / 2.0);
        let vertices = (0..8)
            .map(|i| {
                [
                    if i & 1 == 0 { -x } else { x },
                    if i & 2 == 0 { -y } else { y },
                    if i & 4 == 0 { -z } else { z },
                ]
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriangleMesh {
            vertices,
            triangles,
        }
    }

    /// The library's mug, as its scene loads it.
    fn mug() -> TriangleMesh {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes/mug.obj");
        crate::objects::mesh::load_mesh(&path, [1.0; 3]).unwrap()
    }

    #[test]
    fn a_convex_solid_merges_into_one_part_of_its_volume() {
        // Every pair's hull lies in the box, so every merge is taken: one part, the box itself
        // (its volume 6 x 5 x 4 cm = 120 cm^3, its corners the box's).
        let mesh = box_mesh([0.06, 0.05, 0.04]);
        let shell = decomposition_quality(&mesh, Decomposition::Shell);
        let merged = decomposition_quality(&mesh, Decomposition::MergedShell);
        assert!(shell.parts > 1, "{shell:?}");
        assert_eq!(merged.parts, 1, "{merged:?}");
        assert!((merged.mesh_volume_m3 - 120e-6).abs() < 1e-9, "{merged:?}");
        // The grid counts cell centres: 60 x 50 x 40 cells of 1 mm, all of them in the part.
        assert!((merged.parts_volume_m3 - 120e-6).abs() < 1e-7, "{merged:?}");
        assert_eq!(merged.outside_volume_m3, 0.0);
    }

    #[test]
    fn the_mug_keeps_its_cavity_with_under_a_third_of_the_parts() {
        let mesh = mug();
        let shell = decomposition_quality(&mesh, Decomposition::Shell);
        let merged = decomposition_quality(&mesh, Decomposition::MergedShell);
        // The ball dropped over the centre of mass comes to rest on the mug's floor: its bottom
        // below the top by the mug's inner depth, within a millimetre of where it rests on the
        // shell's parts (the same floor).
        assert_eq!(
            (shell.ball, merged.ball),
            (BallRest::Inside, BallRest::Inside)
        );
        assert!(
            (merged.ball_below_top_m - shell.ball_below_top_m).abs() < 1e-3,
            "{shell:?} {merged:?}"
        );
        assert!(merged.parts * 3 < shell.parts, "{shell:?} {merged:?}");
        // Merging adds only what lies within the bound of the solid: the volume out of it grows
        // by at most the bound over the mug's surface (about 0.04 m^2 inside and out: 40 cm^3 at
        // 1 mm), here by far less.
        assert!(
            merged.outside_volume_m3 <= shell.outside_volume_m3 + 2e-6,
            "{shell:?} {merged:?}"
        );
        assert!(merged.reach_out_m <= shell.reach_out_m.max(MERGE_BULGE_M) + 1e-4);
    }

    #[test]
    fn the_same_mesh_merges_to_the_same_bits() {
        let mesh = mug();
        let bits = |parts: Vec<Vec<Vector>>| -> Vec<Vec<[u32; 3]>> {
            (parts.iter())
                .map(|p| p.iter().map(|v| v.to_array().map(f32::to_bits)).collect())
                .collect()
        };
        let shell = || crate::sim::shapes::shell_parts_for_tests(&mesh);
        assert_eq!(bits(merge(&mesh, shell())), bits(merge(&mesh, shell())));
    }
}

#[cfg(test)]
mod coverage {
    use super::*;

    /// Whether `p` lies in the hull of `points` (its face planes, 1 micrometre of slack).
    fn in_hull(points: &[Vector], p: Vector) -> bool {
        let (v, faces) = try_convex_hull(points).unwrap();
        let centroid = v.iter().fold(Vector::ZERO, |a, q| a + *q) / v.len() as f32;
        faces.iter().all(|t| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            let Some(n) = (b - a).cross(c - a).try_normalize() else {
                return true;
            };
            let n = if n.dot(centroid - a) > 0.0 { -n } else { n };
            n.dot(p - a) <= 1e-6
        })
    }

    #[test]
    fn every_point_of_the_shell_lies_in_a_merged_part() {
        for name in ["tape_roll.obj", "mug.obj"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenes/meshes")
                .join(name);
            let mesh = crate::objects::mesh::load_mesh(&path, [1.0; 3]).unwrap();
            let shell = crate::sim::shapes::shell_parts_for_tests(&mesh);
            let merged = merge(&mesh, shell.clone());
            let lost = (shell.iter().flatten())
                .filter(|p| !merged.iter().any(|part| in_hull(part, **p)))
                .count();
            assert_eq!(
                lost, 0,
                "{name}: {lost} shell points outside every merged part"
            );
        }
    }
}
