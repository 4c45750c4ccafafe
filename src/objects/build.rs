//! Closed triangle meshes from simple constructions: a profile turned about Z, a polygon extruded
//! along Z, a superquadric, a tube swept along a path, boxes; each closed and outward-facing by
//! construction (checked by [`check_closed`]), joined into one mesh of several closed parts.

use crate::objects::mesh::TriangleMesh;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Segments around a turned profile or a superquadric.
pub const SEGMENTS: usize = 32;

/// A mesh being built.
#[derive(Debug, Clone, Default)]
pub struct MeshBuilder {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

impl MeshBuilder {
    fn vertex(&mut self, p: [f64; 3]) -> u32 {
        self.vertices.push(p);
        (self.vertices.len() - 1) as u32
    }

    /// Adds the closed parts of `other`.
    pub fn append(&mut self, other: MeshBuilder) {
        let offset = self.vertices.len() as u32;
        self.vertices.extend(other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + offset)));
    }

    /// Moves every vertex by `d`.
    pub fn translate(&mut self, d: [f64; 3]) {
        for v in &mut self.vertices {
            for k in 0..3 {
                v[k] += d[k];
            }
        }
    }

    /// The lowest and highest corner of the vertices' bounding box.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        bounds(&self.vertices)
    }

    /// The mesh, each part turned outward (a part whose signed volume is negative is flipped).
    pub fn finish(mut self) -> TriangleMesh {
        for part in parts(&self.triangles, self.vertices.len()) {
            let volume: f64 = part
                .iter()
                .map(|&t| tetra_volume(&self.vertices, &self.triangles[t]))
                .sum();
            if volume < 0.0 {
                for &t in &part {
                    self.triangles[t].swap(1, 2);
                }
            }
        }
        TriangleMesh {
            vertices: self.vertices,
            triangles: self.triangles,
        }
    }
}

/// The lowest and highest corner of the bounding box of `vertices`.
pub fn bounds(vertices: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

/// The signed volume of the tetrahedron a triangle makes with the origin, m^3.
fn tetra_volume(vertices: &[[f64; 3]], t: &[u32; 3]) -> f64 {
    let [a, b, c] = t.map(|i| Vector3::from(vertices[i as usize]));
    a.dot(&b.cross(&c)) / 6.0
}

/// The triangles of each connected part (sharing vertices).
fn parts(triangles: &[[u32; 3]], vertex_count: usize) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..vertex_count).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for t in triangles {
        let a = find(&mut parent, t[0] as usize);
        for &v in &t[1..] {
            let b = find(&mut parent, v as usize);
            parent[b] = a;
        }
    }
    let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (k, t) in triangles.iter().enumerate() {
        let root = find(&mut parent, t[0] as usize);
        by_root.entry(root).or_default().push(k);
    }
    by_root.into_values().collect()
}

/// The signed volume a mesh bounds, m^3 (positive when its triangles face outward).
pub fn volume_m3(mesh: &TriangleMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| tetra_volume(&mesh.vertices, t))
        .sum()
}

/// Why a mesh is not closed and consistently oriented: every directed edge must appear exactly
/// once and its reverse exactly once (each edge shared by two faces that wind opposite ways), and
/// no triangle may have zero area. `None` when it is.
pub fn check_closed(mesh: &TriangleMesh) -> Option<String> {
    let mut directed: std::collections::HashMap<(u32, u32), usize> = Default::default();
    for (k, t) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|i| Vector3::from(mesh.vertices[i as usize]));
        if (b - a).cross(&(c - a)).norm() < 1e-14 {
            return Some(format!("triangle {k} has zero area"));
        }
        for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *directed.entry((u, v)).or_insert(0) += 1;
        }
    }
    for (&(u, v), &n) in &directed {
        if n != 1 {
            return Some(format!("edge {u}-{v} is used {n} times in one direction"));
        }
        if directed.get(&(v, u)) != Some(&1) {
            return Some(format!("edge {u}-{v} has no face on its other side"));
        }
    }
    None
}

/// Triangles between two rings of `n` vertices each (`a` below `b`), or a fan to a pole.
fn stitch(m: &mut MeshBuilder, a: &[u32], b: &[u32]) {
    match (a.len(), b.len()) {
        (1, n) => {
            for k in 0..n {
                m.triangles.push([a[0], b[(k + 1) % n], b[k]]);
            }
        }
        (n, 1) => {
            for k in 0..n {
                m.triangles.push([a[k], a[(k + 1) % n], b[0]]);
            }
        }
        (n, nb) => {
            debug_assert_eq!(n, nb);
            for k in 0..n {
                let k1 = (k + 1) % n;
                m.triangles.push([a[k], a[k1], b[k1]]);
                m.triangles.push([a[k], b[k1], b[k]]);
            }
        }
    }
}

/// A closed surface of revolution about Z from a profile `[(r, z), ...]` that starts and ends on
/// the axis (r = 0) and does not cross itself.
pub fn revolve(profile: &[(f64, f64)], segments: usize) -> MeshBuilder {
    let mut m = MeshBuilder::default();
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for &(r, z) in profile {
        if r <= 0.0 {
            rings.push(vec![m.vertex([0.0, 0.0, z])]);
        } else {
            rings.push(
                (0..segments)
                    .map(|k| {
                        let a = 2.0 * PI * k as f64 / segments as f64;
                        m.vertex([r * a.cos(), r * a.sin(), z])
                    })
                    .collect(),
            );
        }
    }
    for w in rings.windows(2) {
        stitch(&mut m, &w[0], &w[1]);
    }
    m
}

/// A closed prism: the simple polygon `polygon` (counter-clockwise in XY) from z = 0 to `height`.
pub fn extrude(polygon: &[[f64; 2]], height: f64) -> MeshBuilder {
    let mut m = MeshBuilder::default();
    let n = polygon.len();
    let bottom: Vec<u32> = polygon
        .iter()
        .map(|p| m.vertex([p[0], p[1], 0.0]))
        .collect();
    let top: Vec<u32> = polygon
        .iter()
        .map(|p| m.vertex([p[0], p[1], height]))
        .collect();
    for k in 0..n {
        let k1 = (k + 1) % n;
        m.triangles.push([bottom[k], bottom[k1], top[k1]]);
        m.triangles.push([bottom[k], top[k1], top[k]]);
    }
    for [a, b, c] in ear_clip(polygon) {
        m.triangles.push([top[a], top[b], top[c]]);
        m.triangles.push([bottom[a], bottom[c], bottom[b]]);
    }
    m
}

/// A box of `size` centred at `centre`.
pub fn cuboid(size: [f64; 3], centre: [f64; 3]) -> MeshBuilder {
    let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
    let mut m = extrude(&[[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]], size[2]);
    m.translate([centre[0], centre[1], centre[2] - size[2] / 2.0]);
    m
}

/// Triangles of a simple counter-clockwise polygon, by ear clipping (indices into `polygon`).
pub fn ear_clip(polygon: &[[f64; 2]]) -> Vec<[usize; 3]> {
    let cross = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let mut left: Vec<usize> = (0..polygon.len()).collect();
    let mut out = Vec::new();
    while left.len() > 3 {
        let n = left.len();
        let ear = (0..n).find(|&k| {
            let (a, b, c) = (left[(k + n - 1) % n], left[k], left[(k + 1) % n]);
            let (pa, pb, pc) = (polygon[a], polygon[b], polygon[c]);
            if cross(pa, pb, pc) <= 1e-15 {
                return false;
            }
            // No other vertex inside (or on) the ear.
            left.iter().all(|&o| {
                o == a
                    || o == b
                    || o == c
                    || cross(pa, pb, polygon[o]) < 0.0
                    || cross(pb, pc, polygon[o]) < 0.0
                    || cross(pc, pa, polygon[o]) < 0.0
            })
        });
        // A simple polygon always has an ear; degenerate input falls back to a fan.
        let k = ear.unwrap_or(0);
        out.push([left[(k + n - 1) % n], left[k], left[(k + 1) % n]]);
        left.remove(k);
    }
    out.push([left[0], left[1], left[2]]);
    out
}

/// The signed power `sign(x) |x|^e`.
fn spow(x: f64, e: f64) -> f64 {
    x.signum() * x.abs().powf(e)
}

/// A superquadric with semi-axes `a` and exponents `e1` (north-south) and `e2` (around), its
/// points then moved by `warp` (a taper or bulge that keeps the surface simple); poles on Z.
pub fn superquadric(
    a: [f64; 3],
    e1: f64,
    e2: f64,
    rings: usize,
    warp: impl Fn([f64; 3]) -> [f64; 3],
) -> MeshBuilder {
    let mut m = MeshBuilder::default();
    let mut layers: Vec<Vec<u32>> = vec![vec![m.vertex(warp([0.0, 0.0, -a[2]]))]];
    for i in 1..rings {
        let eta = -PI / 2.0 + PI * i as f64 / rings as f64;
        let layer = (0..SEGMENTS)
            .map(|k| {
                let omega = 2.0 * PI * k as f64 / SEGMENTS as f64;
                let p = [
                    a[0] * spow(eta.cos(), e1) * spow(omega.cos(), e2),
                    a[1] * spow(eta.cos(), e1) * spow(omega.sin(), e2),
                    a[2] * spow(eta.sin(), e1),
                ];
                m.vertex(warp(p))
            })
            .collect();
        layers.push(layer);
    }
    layers.push(vec![m.vertex(warp([0.0, 0.0, a[2]]))]);
    for w in layers.windows(2) {
        stitch(&mut m, &w[0], &w[1]);
    }
    m
}

/// A closed tube of radius `radius` along `path` (at least two points; capped at both ends).
pub fn tube(path: &[[f64; 3]], radius: f64, sides: usize) -> MeshBuilder {
    let mut m = MeshBuilder::default();
    let p = |k: usize| Vector3::from(path[k]);
    let n = path.len();
    let mut rings: Vec<Vec<u32>> = Vec::new();
    // A frame carried along the path (rotation-minimising by projection).
    let first = (p(1) - p(0)).normalize();
    let helper = if first.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let mut normal = first.cross(&helper).normalize();
    let start = m.vertex(path[0]);
    rings.push(vec![start]);
    for k in 0..n {
        let tangent = if k == 0 {
            p(1) - p(0)
        } else if k == n - 1 {
            p(n - 1) - p(n - 2)
        } else {
            p(k + 1) - p(k - 1)
        }
        .normalize();
        normal = (normal - tangent * normal.dot(&tangent)).normalize();
        let binormal = tangent.cross(&normal);
        let ring = (0..sides)
            .map(|s| {
                let a = 2.0 * PI * s as f64 / sides as f64;
                let q = p(k) + (normal * a.cos() + binormal * a.sin()) * radius;
                m.vertex([q.x, q.y, q.z])
            })
            .collect();
        rings.push(ring);
    }
    rings.push(vec![m.vertex(path[n - 1])]);
    for w in rings.windows(2) {
        stitch(&mut m, &w[0], &w[1]);
    }
    m
}

/// The mesh as OBJ text: a comment line, then `v` and `f` lines (1-based), 6 decimals (a
/// micrometre).
pub fn obj_text(mesh: &TriangleMesh, comment: &str) -> String {
    use std::fmt::Write as _;
    let mut out = format!("# {comment}\n");
    for v in &mesh.vertices {
        let _ = writeln!(out, "v {:.6} {:.6} {:.6}", v[0], v[1], v[2]);
    }
    for t in &mesh.triangles {
        let _ = writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructions_are_closed_with_the_volumes_of_their_formulas() {
        // A cylinder turned from a rectangle: pi r^2 h, to the polygon's own area
        // (n/2 r^2 sin(2 pi / n)).
        let (r, h) = (0.03, 0.1);
        let cylinder = revolve(&[(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)], 32).finish();
        assert_eq!(check_closed(&cylinder), None);
        let polygon_area = 16.0 * r * r * (2.0 * PI / 32.0).sin();
        assert!((volume_m3(&cylinder) - polygon_area * h).abs() < 1e-12);
        // An L prism (non-convex cap): its area is 3 unit squares of 2 cm.
        let l = [
            [0.0, 0.0],
            [0.04, 0.0],
            [0.04, 0.02],
            [0.02, 0.02],
            [0.02, 0.04],
            [0.0, 0.04],
        ];
        let prism = extrude(&l, 0.01).finish();
        assert_eq!(check_closed(&prism), None);
        assert!((volume_m3(&prism) - 3.0 * 0.02 * 0.02 * 0.01).abs() < 1e-12);
        assert_eq!(ear_clip(&l).len(), 4);
        // A superquadric with exponents 1 is an ellipsoid, to within its faceting (2%).
        let a = [0.02, 0.03, 0.04];
        let ellipsoid = superquadric(a, 1.0, 1.0, 24, |p| p).finish();
        assert_eq!(check_closed(&ellipsoid), None);
        let exact = 4.0 / 3.0 * PI * a[0] * a[1] * a[2];
        assert!((volume_m3(&ellipsoid) / exact - 1.0).abs() < 0.02);
        // A straight tube is a cylinder of its sides' polygon.
        let straight = tube(
            &[[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.1, 0.0, 0.0]],
            0.01,
            16,
        )
        .finish();
        assert_eq!(check_closed(&straight), None);
        let section = 8.0 * 0.01 * 0.01 * (2.0 * PI / 16.0).sin();
        assert!((volume_m3(&straight) - section * 0.1).abs() < 1e-12);
        // Two parts joined stay closed; an inside-out part is turned outward.
        let mut both = revolve(&[(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)], 32);
        let mut flipped = cuboid([0.01, 0.02, 0.03], [0.0, 0.0, 0.0]);
        for t in &mut flipped.triangles {
            t.swap(1, 2);
        }
        both.append(flipped);
        let both = both.finish();
        assert_eq!(check_closed(&both), None);
        assert!((volume_m3(&both) - polygon_area * h - 0.01 * 0.02 * 0.03).abs() < 1e-12);
        // A missing triangle is found.
        let mut open = cylinder.clone();
        open.triangles.pop();
        assert!(
            check_closed(&open)
                .unwrap()
                .contains("no face on its other side")
        );
    }
}
