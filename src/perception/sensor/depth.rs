//! A structured-light depth camera (Kinect v1 class): what it does to a perfect depth image. Each
//! step can be turned off; the defaults are the Kinect v1's.
//!
//! 1. **Projector shadow.** The pattern comes from a projector `baseline_m` beside the camera, at
//!    its +x (the image's right). A surface the projector cannot see reads nothing: beside every
//!    occluding edge, on its left, a band f·b·(1/z_near - 1/z_far) pixels wide (f: the focal length
//!    in pixels, b: the baseline). Per row, right to left: a pixel whose projector column
//!    u - f·b/z lies right of the leftmost projector column of the pixels to its right is hidden
//!    from the projector by one of them. (Khoshelham and Elberink 2012, "Accuracy and resolution of
//!    Kinect depth data for indoor mapping applications": b = 7.5 cm.)
//! 2. **Edges.** A pixel with a 4-neighbour nearer by more than `edge_jump_m` (default 0.02 m)
//!    reads nothing: the correlation window straddles two surfaces.
//! 3. **Steep surfaces.** A reading is lost with probability p(θ) = clamp((θ - θ0) / (θ1 - θ0),
//!    0, 1), θ the angle between the surface normal (from the depth gradient) and the viewing ray,
//!    θ0 = `dropout_start_deg` (60), θ1 = `dropout_full_deg` (85): at 80 degrees, 80% are lost.
//! 4. **Axial noise.** A Gaussian with sigma(z) = 1.2 mm + 1.9 mm/m² (z - 0.4 m)² (Nguyen, Izadi
//!    and Lovell 2012, "Modeling Kinect sensor noise for improved 3D reconstruction and
//!    tracking", fitted to a Kinect v1 at 10-60 degrees).
//! 5. **Quantisation.** The camera measures disparity d = f·b/z in steps of `disparity_step_px`
//!    (1/8 px; Khoshelham and Elberink 2012), so depth comes in steps of about z²·step/(f·b):
//!    2.9 mm at 1 m with f = 580 px. Rounded to the nearest step; the standard deviation of a noisy
//!    reading is then about sqrt(sigma(z)² + step(z)²/12) ([`reading_sd_m`]).
//!
//! Random choices are seeded per pixel (the seed and the pixel index), so the result does not
//! depend on how the work is split.

use crate::perception::camera::Intrinsics;
use crate::perception::rgbd::DepthImage;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The depth camera's settings (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthSensor {
    /// Projector to camera along the camera's +x, metres; 0 casts no projector shadow and, with
    /// it, no disparity to quantise (default 0.075).
    pub baseline_m: f64,
    /// A nearer 4-neighbour by more than this drops the pixel, metres (default 0.02).
    pub edge_jump_m: f64,
    /// Incidence at which readings start to be lost, degrees (default 60).
    pub dropout_start_deg: f64,
    /// Incidence past which every reading is lost, degrees (default 85).
    pub dropout_full_deg: f64,
    /// Whether the axial Gaussian noise is added (default true).
    pub axial_noise: bool,
    /// What the axial noise's sigma(z) is multiplied by: a noisier or quieter unit of the same
    /// kind (default 1; `synth`'s randomisation draws it).
    #[serde(default = "unit_scale")]
    pub noise_scale: f64,
    /// The disparity step, pixels; 0 leaves depth unquantised (default 1/8).
    pub disparity_step_px: f64,
}

impl Default for DepthSensor {
    fn default() -> Self {
        Self {
            baseline_m: 0.075,
            edge_jump_m: 0.02,
            dropout_start_deg: 60.0,
            dropout_full_deg: 85.0,
            axial_noise: true,
            noise_scale: 1.0,
            disparity_step_px: 0.125,
        }
    }
}

fn unit_scale() -> f64 {
    1.0
}

/// sigma(z) of the axial noise, metres.
pub fn axial_sigma_m(z_m: f64) -> f64 {
    0.0012 + 0.0019 * (z_m - 0.4).powi(2)
}

impl DepthSensor {
    /// Everything off but the axial noise and the steep-surface and edge dropouts: the model
    /// `render --depth-noise` applied before quantisation and the projector shadow existed, except
    /// that steep readings now fade out between 60 and 85 degrees instead of all going at 75.
    pub fn without_projector() -> Self {
        Self {
            baseline_m: 0.0,
            disparity_step_px: 0.0,
            ..Self::default()
        }
    }

    /// The depth step at `z_m` for focal length `focal_px`, metres (0 when not quantised).
    pub fn depth_step_m(&self, z_m: f64, focal_px: f64) -> f64 {
        if self.disparity_step_px <= 0.0 || self.baseline_m <= 0.0 {
            return 0.0;
        }
        z_m * z_m * self.disparity_step_px / (focal_px * self.baseline_m)
    }

    /// The standard deviation of a reading at `z_m` on a surface facing the camera: the axial
    /// noise and the quantisation's uniform error together.
    pub fn reading_sd_m(&self, z_m: f64, focal_px: f64) -> f64 {
        let axial = if self.axial_noise {
            self.noise_scale * axial_sigma_m(z_m)
        } else {
            0.0
        };
        let step = self.depth_step_m(z_m, focal_px);
        (axial * axial + step * step / 12.0).sqrt()
    }

    /// The probability that a reading at incidence `theta_deg` is lost.
    pub fn dropout_probability(&self, theta_deg: f64) -> f64 {
        let span = self.dropout_full_deg - self.dropout_start_deg;
        if span <= 0.0 {
            return if theta_deg > self.dropout_full_deg {
                1.0
            } else {
                0.0
            };
        }
        ((theta_deg - self.dropout_start_deg) / span).clamp(0.0, 1.0)
    }

    /// Which pixels the projector cannot see (true = in its shadow), row by row.
    pub fn projector_shadow(&self, depth: &DepthImage, focal_px: f64) -> Vec<bool> {
        let (w, h) = (depth.width() as usize, depth.height() as usize);
        let mut shadow = vec![false; w * h];
        if self.baseline_m <= 0.0 {
            return shadow;
        }
        let fb = focal_px * self.baseline_m;
        let z = depth.as_slice();
        for y in 0..h {
            let mut leftmost = f64::INFINITY;
            for x in (0..w).rev() {
                let d = f64::from(z[y * w + x]);
                if !(d.is_finite() && d > 0.0) {
                    continue;
                }
                let column = x as f64 - fb / d;
                if leftmost < column {
                    shadow[y * w + x] = true;
                }
                leftmost = leftmost.min(column);
            }
        }
        shadow
    }

    /// The depth image as this camera would read it, with `seed` for its random choices. Rows run
    /// in parallel; each pixel's choices come from its own stream.
    pub fn apply(&self, depth: &DepthImage, intrinsics: &Intrinsics, seed: u64) -> DepthImage {
        use rayon::prelude::*;
        let w = depth.width() as usize;
        let shadow = self.projector_shadow(depth, intrinsics.fx);
        let mut out = vec![f32::NAN; depth.as_slice().len()];
        out.par_chunks_mut(w.max(1))
            .enumerate()
            .for_each(|(y, row)| {
                for (x, value) in row.iter_mut().enumerate() {
                    if !shadow[y * w + x] {
                        *value = self.read_pixel(depth, intrinsics, seed, x, y);
                    }
                }
            });
        DepthImage::from_vec(depth.width(), depth.height(), out).expect("same size")
    }

    /// One pixel's reading (NaN for none), the projector's shadow aside: steps 2 to 5.
    fn read_pixel(
        &self,
        depth: &DepthImage,
        intrinsics: &Intrinsics,
        seed: u64,
        x: usize,
        y: usize,
    ) -> f32 {
        let (w, h) = (depth.width() as usize, depth.height() as usize);
        let at = |x: usize, y: usize| f64::from(depth.get(x as u32, y as u32));
        let point = |x: usize, y: usize| {
            let d = at(x, y);
            intrinsics.back_project(x as f64, y as f64, d).coords
        };
        let z = at(x, y);
        if !z.is_finite() {
            return f32::NAN;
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
            .any(|&(nx, ny)| z - at(nx, ny) > self.edge_jump_m)
        {
            return f32::NAN;
        }
        let mut rng = crate::util::rng::substream(seed, &[(y * w + x) as u64]);
        // Normal from central differences where both sides are on this surface, else one-sided;
        // neighbours across a jump (or with no reading) are another surface.
        let pick = |a: Option<(usize, usize)>, b: Option<(usize, usize)>| -> Option<Vector3<f64>> {
            let valid = |p: Option<(usize, usize)>| {
                p.filter(|&(px, py)| (at(px, py) - z).abs() <= self.edge_jump_m)
            };
            match (valid(a), valid(b)) {
                (Some(p), Some(q)) => Some(point(q.0, q.1) - point(p.0, p.1)),
                (Some(p), None) => Some(point(x, y) - point(p.0, p.1)),
                (None, Some(q)) => Some(point(q.0, q.1) - point(x, y)),
                (None, None) => None,
            }
        };
        let keep = rng.unit_f64();
        if let (Some(du), Some(dv)) = (
            pick(neighbours[0], neighbours[1]),
            pick(neighbours[2], neighbours[3]),
        ) && let Some(normal) = du.cross(&dv).try_normalize(1e-15)
        {
            let cos = normal.dot(&point(x, y).normalize()).abs().min(1.0);
            // Most surfaces are below the start of the fade: no angle to compute.
            if cos < self.dropout_start_deg.to_radians().cos() {
                let theta_deg = cos.acos().to_degrees();
                if keep < self.dropout_probability(theta_deg) {
                    return f32::NAN;
                }
            }
        }
        let mut reading = z;
        if self.axial_noise {
            reading += self.noise_scale * axial_sigma_m(z) * rng.normal();
        }
        let fb = intrinsics.fx * self.baseline_m;
        if self.disparity_step_px > 0.0 && fb > 0.0 && reading > 0.0 {
            let steps = (fb / reading / self.disparity_step_px).round().max(1.0);
            reading = fb / (steps * self.disparity_step_px);
        }
        reading as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intrinsics(w: u32, h: u32, f: f64) -> Intrinsics {
        Intrinsics {
            fx: f,
            fy: f,
            cx: (w as f64 - 1.0) / 2.0,
            cy: (h as f64 - 1.0) / 2.0,
            width: w,
            height: h,
        }
    }

    fn bits(d: &DepthImage) -> Vec<u32> {
        d.as_slice().iter().map(|v| v.to_bits()).collect()
    }

    /// The readings' mean and standard deviation about `truth`.
    fn spread(d: &DepthImage, truth: f64) -> (f64, f64, usize) {
        let values: Vec<f64> = d
            .as_slice()
            .iter()
            .filter(|v| v.is_finite())
            .map(|v| f64::from(*v) - truth)
            .collect();
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        (mean, sd, values.len())
    }

    #[test]
    fn noise_on_a_facing_plane_follows_the_formula_and_is_seeded() {
        let (w, h, f) = (200u32, 200u32, 580.0);
        let k = intrinsics(w, h, f);
        for z in [0.6, 0.8, 1.0] {
            // A plane facing the camera: depth z everywhere (the rays' incidence stays under 14
            // degrees at this field of view, so nothing drops).
            let flat = DepthImage::from_vec(w, h, vec![z as f32; (w * h) as usize]).unwrap();
            let louder = DepthSensor {
                noise_scale: 2.5,
                ..DepthSensor::without_projector()
            };
            for sensor in [
                DepthSensor::without_projector(),
                DepthSensor::default(),
                louder,
            ] {
                let a = sensor.apply(&flat, &k, 5);
                assert_eq!(bits(&a), bits(&sensor.apply(&flat, &k, 5)));
                assert_ne!(bits(&a), bits(&sensor.apply(&flat, &k, 6)));
                let (mean, sd, n) = spread(&a, z);
                assert_eq!(n, (w * h) as usize, "a facing plane reads everywhere");
                let expected = sensor.reading_sd_m(z, f);
                assert!(
                    (sd - expected).abs() < 0.1 * expected,
                    "{z} m: {sd} vs {expected}"
                );
                assert!(mean.abs() < 0.1 * expected, "{z} m: bias {mean}");
            }
        }
        // The formula's own numbers: 1.2 + 1.9 x 0.36 = 1.884 mm at 1 m; steps of 2.874 mm.
        assert!((axial_sigma_m(1.0) - 0.001884).abs() < 1e-12);
        let step = DepthSensor::default().depth_step_m(1.0, 580.0);
        assert!((step - 1.0 / (8.0 * 580.0 * 0.075)).abs() < 1e-12);
    }

    #[test]
    fn quantised_readings_sit_on_disparity_steps() {
        let (w, h, f) = (40u32, 30u32, 580.0);
        let sensor = DepthSensor {
            axial_noise: false,
            dropout_start_deg: 90.0,
            dropout_full_deg: 90.0,
            ..DepthSensor::default()
        };
        let ramp: Vec<f32> = (0..w * h).map(|i| 0.7 + 1e-4 * i as f32).collect();
        let ramp = DepthImage::from_vec(w, h, ramp).unwrap();
        let out = sensor.apply(&ramp, &intrinsics(w, h, f), 0);
        let fb = f * 0.075;
        for (truth, read) in ramp.as_slice().iter().zip(out.as_slice()) {
            let steps = fb / f64::from(*read) / 0.125;
            assert!(
                (steps - steps.round()).abs() < 1e-3,
                "{read} is not on a step"
            );
            let step = sensor.depth_step_m(f64::from(*truth), f);
            assert!((f64::from(*read) - f64::from(*truth)).abs() <= 0.5 * step + 1e-6);
        }
    }

    #[test]
    fn steep_surfaces_fade_out_as_documented() {
        let (w, h, f) = (120u32, 120u32, 5000.0);
        let k = intrinsics(w, h, f);
        let sensor = DepthSensor::without_projector();
        // The plane Z = 1 m + X tan(theta), tilted about the y axis by theta: along the ray of
        // column x, Z = 1 / (1 - tan(theta) (x - cx) / f). The long focal length keeps every ray
        // within 0.7 degrees of the axis, so the incidence is theta give or take that, evenly.
        for (theta, expected) in [(50.0f64, 0.0), (72.5, 0.5), (80.0, 0.8), (88.0, 1.0)] {
            let slope = theta.to_radians().tan();
            let plane: Vec<f32> = (0..w * h)
                .map(|i| (1.0 / (1.0 - slope * (f64::from(i % w) - k.cx) / f)) as f32)
                .collect();
            let plane = DepthImage::from_vec(w, h, plane).unwrap();
            let out = sensor.apply(&plane, &k, 3);
            // The first and last columns lose one side of the central difference; skip them.
            let (mut lost, mut total) = (0usize, 0usize);
            for y in 0..h {
                for x in 1..w - 1 {
                    total += 1;
                    lost += usize::from(out.get(x, y).is_nan());
                }
            }
            let fraction = lost as f64 / total as f64;
            // Binomial: 4 standard errors at 14 k pixels is under 1.7 points.
            let tolerance = 4.0 * (expected * (1.0 - expected) / total as f64).sqrt() + 0.01;
            assert!(
                (fraction - expected).abs() <= tolerance,
                "{theta} degrees: {fraction} lost, expected {expected}"
            );
            assert!((sensor.dropout_probability(theta) - expected).abs() < 1e-12);
        }
    }

    #[test]
    fn the_projector_shadow_is_as_wide_as_the_disparity_jump() {
        let (w, h, f) = (160u32, 8u32, 580.0);
        // A table at 1.0 m with a block at 0.8 m in columns 100..130.
        let scene: Vec<f32> = (0..w * h)
            .map(|i| {
                if (100..130).contains(&(i % w)) {
                    0.8
                } else {
                    1.0
                }
            })
            .collect();
        let scene = DepthImage::from_vec(w, h, scene).unwrap();
        let sensor = DepthSensor {
            axial_noise: false,
            disparity_step_px: 0.0,
            edge_jump_m: 1.0,
            dropout_start_deg: 90.0,
            dropout_full_deg: 90.0,
            ..DepthSensor::default()
        };
        let out = sensor.apply(&scene, &intrinsics(w, h, f), 0);
        // f b (1/0.8 - 1/1.0) = 580 x 0.075 x 0.25 = 10.875 px: columns 89.125..100 are hidden,
        // that is 90..99, ten pixels, on the block's left; nothing on its right.
        let band = 0.075 * f * (1.0 / 0.8 - 1.0);
        for y in 0..h {
            for x in 0..w {
                let hidden = (x as f64) < 100.0 && (x as f64) > 100.0 - band;
                assert_eq!(out.get(x, y).is_nan(), hidden, "column {x}");
            }
        }
        assert_eq!(
            out.valid_count(),
            (w * h) as usize - 10 * h as usize,
            "ten columns hidden"
        );
    }

    #[test]
    fn edges_drop_their_far_side() {
        let (w, h) = (32u32, 32u32);
        // Left half at 0.8 m, right half at 1.0 m: the far side of the step drops out.
        let step: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 16 { 0.8 } else { 1.0 })
            .collect();
        let step = DepthImage::from_vec(w, h, step).unwrap();
        let out = DepthSensor::without_projector().apply(&step, &intrinsics(w, h, 100.0), 1);
        assert!(out.get(16, 10).is_nan());
        assert!(out.get(15, 10).is_finite() && out.get(20, 10).is_finite());
    }
}
