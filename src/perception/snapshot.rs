//! A plain picture of a scene state for the renderer: triangle meshes with world poses and colours.
//! The simulator fills it from its colliders (so what is rendered is what the physics collides
//! with); the renderer draws it without knowing anything about the physics engine.

use nalgebra::Isometry3;
use std::sync::Arc;

/// Triangles in their own frame, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Vertex positions.
    pub vertices: Vec<[f32; 3]>,
    /// Triangles, indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

/// One thing to draw.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Its triangles (shared: a mesh used by many frames is not copied).
    pub geometry: Arc<Geometry>,
    /// Where it is: world_from_geometry.
    pub world_from_geometry: Isometry3<f64>,
    /// Linear RGB in [0, 1].
    pub colour: [f32; 3],
    /// Its texture, in the geometry's frame.
    pub texture: crate::perception::texture::Texture,
    /// Whether it casts shadows (the room's floor and walls do not: the shadow map covers only
    /// what casts, so it stays fine where the objects are).
    pub casts_shadow: bool,
}

/// Everything to draw, in the world frame.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    /// The instances.
    pub instances: Vec<Instance>,
}

impl Snapshot {
    /// Total triangle count.
    pub fn triangle_count(&self) -> usize {
        self.instances
            .iter()
            .map(|i| i.geometry.triangles.len())
            .sum()
    }
}
