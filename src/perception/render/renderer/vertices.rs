//! A snapshot flattened into one vertex buffer: the shadow casters first, each side in runs of one
//! texture pattern, with where each run lies.

use super::*;

/// Where each kind of triangle lies in the flattened vertices.
pub(super) struct DrawRanges {
    /// What casts shadows (the shadow pass draws these).
    pub(super) casters: std::ops::Range<u32>,
    /// Every triangle in runs of one pattern: the casters' runs, then the receivers'.
    pub(super) runs: Vec<(Pattern, std::ops::Range<u32>)>,
}

/// `pattern`'s place in [`Pattern::ALL`] (and so in the renderer's pipelines).
pub(super) fn pattern_index(pattern: Pattern) -> usize {
    Pattern::ALL
        .iter()
        .position(|p| *p == pattern)
        .expect("every pattern is in Pattern::ALL")
}

/// World-space vertices, three per triangle, with the face normal and the colour: the casters
/// first (so the shadow pass draws one run), each side in one run per pattern; and the runs.
/// Casters come first in the scene pass too: they are in front of the room's floor and walls,
/// which the depth test then skips.
pub(super) fn flatten(snapshot: &Snapshot) -> (Vec<Vertex>, DrawRanges) {
    let mut out = Vec::with_capacity(snapshot.triangle_count() * 3);
    let mut runs = Vec::new();
    let mut casters_end = 0;
    for casts in [true, false] {
        for pattern in Pattern::ALL {
            let start = out.len() as u32;
            for instance in snapshot
                .instances
                .iter()
                .filter(|i| i.casts_shadow == casts && i.texture.pattern == pattern)
            {
                push_triangles(&mut out, instance);
            }
            runs.push((pattern, start..out.len() as u32));
        }
        if casts {
            casters_end = out.len() as u32;
        }
    }
    let ranges = DrawRanges {
        casters: 0..casters_end,
        runs,
    };
    (out, ranges)
}

/// One instance's triangles as world-space vertices.
pub(super) fn push_triangles(
    out: &mut Vec<Vertex>,
    instance: &crate::perception::snapshot::Instance,
) {
    let t = &instance.world_from_geometry;
    let texture = instance.texture.shader_params();
    let world: Vec<Point3<f64>> = instance
        .geometry
        .vertices
        .iter()
        .map(|v| t * Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2])))
        .collect();
    for tri in &instance.geometry.triangles {
        let [a, b, c] = tri.map(|i| world[i as usize]);
        let local = tri.map(|i| instance.geometry.vertices[i as usize]);
        let normal = (b - a)
            .cross(&(c - a))
            .try_normalize(1e-18)
            .unwrap_or_else(Vector3::z);
        let n = [normal.x as f32, normal.y as f32, normal.z as f32];
        for (p, local) in [a, b, c].into_iter().zip(local) {
            out.push(Vertex {
                position: [p.x as f32, p.y as f32, p.z as f32],
                normal: n,
                colour: instance.colour,
                local,
                texture,
            });
        }
    }
}
