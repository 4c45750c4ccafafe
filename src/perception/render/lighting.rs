//! How a frame is lit: a key light that casts shadows (a shadow map from the light, filtered by
//! percentage-closer filtering for soft edges), a fill light without shadows, an ambient term, and
//! a Blinn-Phong highlight whose sharpness comes from a roughness. Colours are the objects'
//! diffuse colours; light terms add, and the sum is clipped to 1.
//!
//! Shadow mapping: the scene is drawn once from the key light, orthographically along its
//! direction over the box that holds every triangle, into a depth map of [`SHADOW_MAP_PX`]²
//! texels; a fragment is lit by the key light by the fraction of the 2 x 2 texels about its point
//! in the map that find it no farther from the light than what they hold, each weighted by its
//! bilinear overlap (percentage-closer filtering, Reeves, Salesin and Cook 1987, "Rendering
//! antialiased shadows with depth maps", done by the comparison sampler: one tap, because on a CPU
//! rasteriser each further tap costs as much as the rest of the shading). The penumbra is about
//! a texel wide: 0.8 mm over an 0.8 m table. A slope-scaled depth bias and a 1 mm offset along the
//! normal keep lit surfaces from shadowing themselves.

use nalgebra::{Matrix4, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The shadow map's side, texels.
pub const SHADOW_MAP_PX: u32 = 1024;

/// The frame's lights (see the module docs). Directions are the way the light travels, world
/// frame; they need not be unit length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Lighting {
    /// The key light's direction.
    pub key_direction: [f64; 3],
    /// Its strength (the diffuse term of a surface facing it).
    pub key_intensity: f64,
    /// The fill light's direction.
    pub fill_direction: [f64; 3],
    /// Its strength.
    pub fill_intensity: f64,
    /// The ambient term.
    pub ambient: f64,
    /// The highlight's strength.
    pub specular: f64,
    /// Surface roughness in (0, 1]: the highlight's exponent is 2 / roughness⁴ - 2.
    pub roughness: f64,
    /// Whether the key light casts shadows.
    pub shadows: bool,
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            // Down and away from a camera in front of the table, as the single light was.
            key_direction: [0.30, 0.45, -0.84],
            key_intensity: 0.65,
            fill_direction: [-0.5, -0.2, -0.84],
            fill_intensity: 0.15,
            ambient: 0.25,
            specular: 0.15,
            roughness: 0.5,
            shadows: true,
        }
    }
}

impl Lighting {
    /// The key light's unit direction.
    pub fn key_unit(&self) -> Vector3<f64> {
        Vector3::from(self.key_direction)
            .try_normalize(1e-12)
            .unwrap_or(-Vector3::z())
    }

    /// The fill light's unit direction.
    pub fn fill_unit(&self) -> Vector3<f64> {
        Vector3::from(self.fill_direction)
            .try_normalize(1e-12)
            .unwrap_or(-Vector3::z())
    }

    /// The highlight's exponent (Blinn-Phong from a Beckmann roughness).
    pub fn shininess(&self) -> f64 {
        let r = self.roughness.clamp(0.05, 1.0);
        (2.0 / r.powi(4) - 2.0).max(1.0)
    }

    /// The shadow map's clip space from world: an orthographic view along the key light that holds
    /// every point of `casters` (x and y to [-1, 1], distance along the light to [0, 1]) with a
    /// margin of 1% of each extent, and reaches along the light as far as the farthest of
    /// `receivers` (what only receives shadows, across the map or not: a floor farther from the
    /// light than every caster still finds their shadows).
    pub fn shadow_clip_from_world(
        &self,
        casters: impl Iterator<Item = Point3<f64>>,
        receivers: impl Iterator<Item = Point3<f64>>,
    ) -> Matrix4<f64> {
        let d = self.key_unit();
        let helper = if d.z.abs() < 0.9 {
            Vector3::z()
        } else {
            Vector3::x()
        };
        let right = d.cross(&helper).normalize();
        let up = right.cross(&d);
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in casters {
            let q = Vector3::new(right.dot(&p.coords), up.dot(&p.coords), d.dot(&p.coords));
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
        if !(lo.x.is_finite() && hi.x.is_finite()) {
            lo = Vector3::repeat(-1.0);
            hi = Vector3::repeat(1.0);
        }
        for p in receivers {
            hi.z = hi.z.max(d.dot(&p.coords));
        }
        let margin = (hi - lo).map(|e| e.max(1e-3) * 0.01);
        let (lo, hi) = (lo - margin, hi + margin);
        let scale = Vector3::new(
            2.0 / (hi.x - lo.x),
            2.0 / (hi.y - lo.y),
            1.0 / (hi.z - lo.z),
        );
        let offset = Vector3::new(
            -1.0 - lo.x * scale.x,
            -1.0 - lo.y * scale.y,
            -lo.z * scale.z,
        );
        Matrix4::new(
            scale.x * right.x,
            scale.x * right.y,
            scale.x * right.z,
            offset.x,
            scale.y * up.x,
            scale.y * up.y,
            scale.y * up.z,
            offset.y,
            scale.z * d.x,
            scale.z * d.y,
            scale.z * d.z,
            offset.z,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shadow_view_holds_the_points_and_orders_them_along_the_light() {
        let lighting = Lighting::default();
        let points = [
            Point3::new(-0.4, -0.4, 0.72),
            Point3::new(0.4, 0.4, 0.72),
            Point3::new(0.0, 0.0, 0.9),
            Point3::new(0.1, -0.3, 0.0),
        ];
        let m = lighting.shadow_clip_from_world(points.iter().copied(), std::iter::empty());
        for p in &points {
            let c = m * p.to_homogeneous();
            assert!(c.x.abs() < 1.0 && c.y.abs() < 1.0, "{c:?}");
            assert!(c.z > 0.0 && c.z < 1.0, "{c:?}");
            assert_eq!(c.w, 1.0);
        }
        // A receiver far along the light is inside the map's depth range; the casters keep their
        // map positions.
        let floor = Point3::new(0.5, 0.8, -2.0);
        let n = lighting.shadow_clip_from_world(points.iter().copied(), std::iter::once(floor));
        let c = n * floor.to_homogeneous();
        assert!(c.z > 0.0 && c.z <= 1.0, "{c:?}");
        for p in &points {
            let (a, b) = (m * p.to_homogeneous(), n * p.to_homogeneous());
            assert!((a.x - b.x).abs() < 1e-12 && (a.y - b.y).abs() < 1e-12);
        }
        // A point moved along the light keeps its map position and gets farther.
        let p = Point3::new(0.0, 0.0, 0.9);
        let q = p + lighting.key_unit() * 0.1;
        let (cp, cq) = (m * p.to_homogeneous(), m * q.to_homogeneous());
        assert!((cp.x - cq.x).abs() < 1e-12 && (cp.y - cq.y).abs() < 1e-12);
        assert!(cq.z > cp.z);
        assert!((Lighting::default().shininess() - 30.0).abs() < 1e-9);
    }
}
