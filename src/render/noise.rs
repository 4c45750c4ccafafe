//! An optional depth-sensor model, off by default: what a structured-light camera (Kinect v1 class)
//! does to a perfect depth image.
//!
//! - Axial noise: a per-pixel Gaussian with sigma(z) = 1.2 mm + 1.9 mm/m^2 x (z - 0.4 m)^2 (Nguyen,
//!   Izadi and Lovell 2012, fitted to a Kinect).
//! - Missing readings at steep angles: where the surface normal (from the depth gradient) is more
//!   than `max_incidence_deg` from the viewing ray (default 75 degrees).
//! - Missing readings at edges: a pixel is dropped when a 4-neighbour is nearer by more than
//!   `edge_jump_m` (default 0.02 m): the projector's shadow falls beside foreground edges.
//!
//! Seeded per pixel (SplitMix64 of the seed and the pixel index), so the result does not depend on
//! how the work is split.

use crate::camera::Intrinsics;
use crate::rgbd::DepthImage;
use crate::rng::SplitMix64;
use nalgebra::Vector3;

/// The model's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthNoise {
    /// Seed of the Gaussian noise.
    pub seed: u64,
    /// Largest angle between the surface normal and the viewing ray that still reads, degrees
    /// (default 75).
    pub max_incidence_deg: f64,
    /// A nearer 4-neighbour by more than this drops the pixel, metres (default 0.02).
    pub edge_jump_m: f64,
}

impl DepthNoise {
    /// The documented defaults with `seed`.
    pub fn with_seed(seed: u64) -> Self {
        Self {
            seed,
            max_incidence_deg: 75.0,
            edge_jump_m: 0.02,
        }
    }
}

/// sigma(z) of the axial noise, metres.
pub fn axial_sigma_m(z_m: f64) -> f64 {
    0.0012 + 0.0019 * (z_m - 0.4).powi(2)
}

fn gaussian(rng: &mut SplitMix64) -> f64 {
    // Box-Muller; 1 - u keeps the logarithm finite.
    let u1 = 1.0 - rng.unit_f64();
    let u2 = rng.unit_f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The depth image as the modelled sensor would read it (see the module docs).
pub fn apply_depth_noise(
    depth: &DepthImage,
    intrinsics: &Intrinsics,
    noise: &DepthNoise,
) -> DepthImage {
    let (w, h) = (depth.width() as usize, depth.height() as usize);
    let at = |x: usize, y: usize| f64::from(depth.get(x as u32, y as u32));
    let point = |x: usize, y: usize| {
        let d = at(x, y);
        intrinsics.back_project(x as f64, y as f64, d).coords
    };
    let cos_limit = noise.max_incidence_deg.to_radians().cos();
    let mut out = vec![f32::NAN; w * h];
    for y in 0..h {
        for x in 0..w {
            let z = at(x, y);
            if !z.is_finite() {
                continue;
            }
            let neighbours = [
                (x > 0).then(|| (x - 1, y)),
                (x + 1 < w).then(|| (x + 1, y)),
                (y > 0).then(|| (x, y - 1)),
                (y + 1 < h).then(|| (x, y + 1)),
            ];
            if neighbours
                .iter()
                .flatten()
                .any(|&(nx, ny)| z - at(nx, ny) > noise.edge_jump_m)
            {
                continue;
            }
            // Normal from central differences where both sides are on this surface, else one-sided.
            let pick =
                |a: Option<(usize, usize)>, b: Option<(usize, usize)>| -> Option<Vector3<f64>> {
                    // Neighbours across a jump (or with no reading) belong to another surface.
                    let valid = |p: Option<(usize, usize)>| {
                        p.filter(|&(px, py)| (at(px, py) - z).abs() <= noise.edge_jump_m)
                    };
                    match (valid(a), valid(b)) {
                        (Some(p), Some(q)) => Some(point(q.0, q.1) - point(p.0, p.1)),
                        (Some(p), None) => Some(point(x, y) - point(p.0, p.1)),
                        (None, Some(q)) => Some(point(q.0, q.1) - point(x, y)),
                        (None, None) => None,
                    }
                };
            if let (Some(du), Some(dv)) = (
                pick(neighbours[0], neighbours[1]),
                pick(neighbours[2], neighbours[3]),
            ) && let Some(normal) = du.cross(&dv).try_normalize(1e-15)
            {
                let ray = point(x, y).normalize();
                if normal.dot(&ray).abs() < cos_limit {
                    continue;
                }
            }
            let index = y * w + x;
            let mut rng = crate::rng::substream(noise.seed, &[index as u64]);
            out[index] = (z + axial_sigma_m(z) * gaussian(&mut rng)) as f32;
        }
    }
    DepthImage::from_vec(depth.width(), depth.height(), out).expect("same size")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intrinsics(w: u32, h: u32) -> Intrinsics {
        Intrinsics {
            fx: 100.0,
            fy: 100.0,
            cx: (w as f64 - 1.0) / 2.0,
            cy: (h as f64 - 1.0) / 2.0,
            width: w,
            height: h,
        }
    }

    #[test]
    fn noise_matches_the_model_and_is_seeded() {
        let (w, h) = (64u32, 64u32);
        let flat = DepthImage::from_vec(w, h, vec![1.0; (w * h) as usize]).unwrap();
        let a = apply_depth_noise(&flat, &intrinsics(w, h), &DepthNoise::with_seed(5));
        let b = apply_depth_noise(&flat, &intrinsics(w, h), &DepthNoise::with_seed(5));
        let c = apply_depth_noise(&flat, &intrinsics(w, h), &DepthNoise::with_seed(6));
        let bits = |d: &DepthImage| d.as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&c));
        let values: Vec<f64> = a.as_slice().iter().map(|v| f64::from(*v)).collect();
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        let expected = axial_sigma_m(1.0);
        assert!(
            (mean - 1.0).abs() < 3.0 * expected / n.sqrt() + 1e-6,
            "{mean}"
        );
        assert!((sd - expected).abs() < 0.1 * expected, "{sd} vs {expected}");
    }

    #[test]
    fn edges_and_steep_surfaces_lose_their_readings() {
        let (w, h) = (32u32, 32u32);
        // Left half at 0.8 m, right half at 1.0 m: the far side of the step drops out.
        let step: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 16 { 0.8 } else { 1.0 })
            .collect();
        let step = DepthImage::from_vec(w, h, step).unwrap();
        let out = apply_depth_noise(&step, &intrinsics(w, h), &DepthNoise::with_seed(1));
        assert!(out.get(16, 10).is_nan());
        assert!(out.get(15, 10).is_finite() && out.get(20, 10).is_finite());
        // A plane seen at about 80 degrees (1.5 cm deeper per 2-3 mm pixel, below the edge jump).
        let steep: Vec<f32> = (0..w * h).map(|i| 1.0 + 0.015 * (i % w) as f32).collect();
        let steep = DepthImage::from_vec(w, h, steep).unwrap();
        let narrow = Intrinsics {
            fx: 500.0,
            fy: 500.0,
            ..intrinsics(w, h)
        };
        let out = apply_depth_noise(&steep, &narrow, &DepthNoise::with_seed(1));
        assert_eq!(out.valid_count(), 0);
        // The same plane facing the camera reads everywhere.
        let facing = DepthImage::from_vec(w, h, vec![1.0; (w * h) as usize]).unwrap();
        assert_eq!(
            apply_depth_noise(&facing, &narrow, &DepthNoise::with_seed(1)).valid_count(),
            (w * h) as usize
        );
    }
}
