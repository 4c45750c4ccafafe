//! Procedural surface textures: a pattern that modulates a surface's colour, computed in the
//! renderer's fragment shader from the point's position in its own object's frame (so a texture
//! moves with its object), seeded. Set per object and for the table in a scene file (`texture:
//! (pattern: Wood, scale_m: 0.02, contrast: 0.3, seed: 4)`), plain by default.
//!
//! Patterns (p: the point in the object's frame divided by `scale_m`, shifted by the seed; n(p):
//! smooth value noise in [0, 1], summed over 3 octaves for "fbm"; the colour is multiplied by
//! 1 + `contrast` x (t - 1/2) x 2 for the pattern's value t in [0, 1]):
//! - `Plain`: t = 1/2 (no change);
//! - `Noise`: t = fbm(p), a mottled surface;
//! - `Paper`: t = fbm of p stretched 6 times along y (fibres along x), at a fine scale;
//! - `Wood`: rings about an axis along the frame's z through a point the seed puts metres away (a
//!   plank cut far from the tree's heart: nearly straight grain), r = |p.xy| + 0.6 n(p/2) (the
//!   grain wobbles), dark where r is near a whole number;
//! - `Cloth`: a plain weave, t = the product of two square waves of threads along x and y, half a
//!   thread out of phase, softened by noise.

use serde::{Deserialize, Serialize};

/// Which pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Pattern {
    /// No texture.
    #[default]
    Plain,
    /// Mottled noise.
    Noise,
    /// Paper's fibres.
    Paper,
    /// Wood's rings and grain.
    Wood,
    /// A woven cloth.
    Cloth,
}

impl Pattern {
    /// Every pattern, in the order of their codes.
    pub const ALL: [Pattern; 5] = [
        Pattern::Plain,
        Pattern::Noise,
        Pattern::Paper,
        Pattern::Wood,
        Pattern::Cloth,
    ];

    /// The shader's code for the pattern (its index in [`Pattern::ALL`]).
    pub fn code(self) -> f32 {
        match self {
            Pattern::Plain => 0.0,
            Pattern::Noise => 1.0,
            Pattern::Paper => 2.0,
            Pattern::Wood => 3.0,
            Pattern::Cloth => 4.0,
        }
    }
}

/// A surface's texture (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Texture {
    /// The pattern (default `Plain`).
    pub pattern: Pattern,
    /// The pattern's feature size, metres (default 0.02: a wood ring, a noise blob, a thread
    /// pair of 2 cm).
    pub scale_m: f64,
    /// How strongly it changes the colour, 0 to 1 (default 0.3).
    pub contrast: f64,
    /// Its seed: another seed, another piece of the same material.
    pub seed: u64,
}

impl Default for Texture {
    fn default() -> Self {
        Self {
            pattern: Pattern::Plain,
            scale_m: 0.02,
            contrast: 0.3,
            seed: 0,
        }
    }
}

impl Texture {
    /// The four numbers the shader reads: pattern code, 1 / scale (per metre), contrast, and a
    /// domain offset in [0, 512) from the seed.
    pub fn shader_params(&self) -> [f32; 4] {
        let offset = (crate::util::rng::derive_seed(self.seed, &[7]) % (1 << 20)) as f32 / 2048.0;
        [
            self.pattern.code(),
            (1.0 / self.scale_m.max(1e-4)) as f32,
            self.contrast.clamp(0.0, 1.0) as f32,
            offset,
        ]
    }
}
