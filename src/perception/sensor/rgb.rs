//! A colour camera: what it does to a perfect rendering. In order, on linear values (the 8-bit
//! sRGB input decoded with the IEC 61966-2-1 transfer function, the output encoded with it):
//!
//! 1. **Blur**: a Gaussian point-spread function of `blur_sigma_px` (optics and demosaicing),
//!    separable, edges clamped.
//! 2. **Exposure**: every channel times 2^`exposure_ev`.
//! 3. **White balance**: each channel times its gain (a camera's imperfect estimate of the
//!    illuminant).
//! 4. **Sensor noise**: the Poissonian-Gaussian model of Foi, Trimeche, Katkovnik and Egiazarian
//!    2008 ("Practical Poissonian-Gaussian noise modeling and fitting for single-image raw-data"):
//!    a Gaussian of variance `shot_noise` · y + `read_noise`² about the value y, per channel.
//! 5. **Clipping and 8 bits**: to [0, 1], then sRGB-encoded and rounded.
//!
//! Seeded per pixel (the seed and the pixel index), so the result does not depend on how the work
//! is split.

use image::RgbImage;
use serde::{Deserialize, Serialize};

/// The colour camera's settings (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RgbSensor {
    /// Exposure change, stops (default 0).
    pub exposure_ev: f64,
    /// Gains of red, green and blue (default 1, 1, 1).
    pub white_balance: [f64; 3],
    /// The signal-dependent variance per unit of linear signal (default 0.002: a sensor of about
    /// 500 electrons at full scale).
    pub shot_noise: f64,
    /// The signal-independent standard deviation, linear (default 0.004).
    pub read_noise: f64,
    /// The point-spread function's standard deviation, pixels; 0 for none (default 0.7).
    pub blur_sigma_px: f64,
}

impl Default for RgbSensor {
    fn default() -> Self {
        Self {
            exposure_ev: 0.0,
            white_balance: [1.0, 1.0, 1.0],
            shot_noise: 0.002,
            read_noise: 0.004,
            blur_sigma_px: 0.7,
        }
    }
}

/// sRGB-encoded [0, 1] to linear.
pub fn srgb_to_linear(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear [0, 1] to sRGB-encoded.
pub fn linear_to_srgb(v: f64) -> f64 {
    if v <= 0.0031308 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The normalised taps of a Gaussian of `sigma` px out to 3 sigma (one tap of 1 for sigma 0).
fn gaussian_taps(sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 {
        return vec![1.0];
    }
    let radius = (3.0 * sigma).ceil() as i64;
    let taps: Vec<f64> = (-radius..=radius)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let total: f64 = taps.iter().sum();
    taps.into_iter().map(|t| t / total).collect()
}

/// One pass of the separable blur over `plane` (w x h), along x or y, edges clamped.
fn blur_pass(plane: &[f64], w: usize, h: usize, taps: &[f64], along_x: bool) -> Vec<f64> {
    let radius = (taps.len() / 2) as i64;
    let mut out = vec![0.0; plane.len()];
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0.0;
            for (k, t) in taps.iter().enumerate() {
                let offset = k as i64 - radius;
                let (sx, sy) = if along_x {
                    ((x as i64 + offset).clamp(0, w as i64 - 1) as usize, y)
                } else {
                    (x, (y as i64 + offset).clamp(0, h as i64 - 1) as usize)
                };
                sum += t * plane[sy * w + sx];
            }
            out[y * w + x] = sum;
        }
    }
    out
}

impl RgbSensor {
    /// Nothing but the sensor noise: no blur, exposure or colour change.
    pub fn noise_only(&self) -> Self {
        Self {
            exposure_ev: 0.0,
            white_balance: [1.0; 3],
            blur_sigma_px: 0.0,
            ..*self
        }
    }

    /// The standard deviation the noise adds at linear value `y`.
    pub fn noise_sd(&self, y: f64) -> f64 {
        (self.shot_noise * y.max(0.0) + self.read_noise * self.read_noise).sqrt()
    }

    /// The image as this camera would take it, with `seed` for the noise. Rows run in parallel;
    /// each pixel's noise comes from its own stream, so the bytes do not depend on the threads.
    pub fn apply(&self, rgb: &RgbImage, seed: u64) -> RgbImage {
        use rayon::prelude::*;
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        let taps = gaussian_taps(self.blur_sigma_px);
        let gain = 2f64.powf(self.exposure_ev);
        let decode: Vec<f64> = (0..=255u8)
            .map(|v| srgb_to_linear(f64::from(v) / 255.0))
            .collect();
        let encode = Encoder::new();
        let planes: Vec<Vec<f64>> = (0..3)
            .into_par_iter()
            .map(|c| {
                let linear: Vec<f64> = rgb.pixels().map(|p| decode[p.0[c] as usize]).collect();
                if taps.len() == 1 {
                    linear
                } else {
                    let along_x = blur_pass(&linear, w, h, &taps, true);
                    blur_pass(&along_x, w, h, &taps, false)
                }
            })
            .collect();
        let mut bytes = vec![0u8; w * h * 3];
        bytes
            .par_chunks_mut(w * 3)
            .enumerate()
            .for_each(|(y, row)| {
                for x in 0..w {
                    let index = y * w + x;
                    let mut rng = crate::util::rng::substream(seed, &[index as u64]);
                    let (n0, n1) = rng.normal_pair();
                    let n2 = rng.normal_pair().0;
                    for (c, n) in [n0, n1, n2].into_iter().enumerate() {
                        let y = planes[c][index] * gain * self.white_balance[c];
                        let noisy = y + self.noise_sd(y) * n;
                        row[x * 3 + c] = encode.byte(noisy);
                    }
                }
            });
        RgbImage::from_raw(rgb.width(), rgb.height(), bytes).expect("sized to the image")
    }
}

/// Linear light to the nearest 8-bit sRGB code: the code is the number of the 255 linear
/// thresholds (the linear values of codes k - 1/2) at or below the value, after clipping to
/// [0, 1]; the same as rounding 255 x [`linear_to_srgb`], without a power per value.
struct Encoder {
    thresholds: [f64; 255],
}

impl Encoder {
    fn new() -> Self {
        let mut thresholds = [0.0; 255];
        for (k, t) in thresholds.iter_mut().enumerate() {
            *t = srgb_to_linear((k as f64 + 0.5) / 255.0);
        }
        Self { thresholds }
    }

    fn byte(&self, linear: f64) -> u8 {
        let v = linear.clamp(0.0, 1.0);
        self.thresholds.partition_point(|&t| t <= v) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_encoder_rounds_like_the_transfer_function() {
        let encode = Encoder::new();
        for i in 0..=100_000 {
            let v = f64::from(i) / 100_000.0;
            let direct = (linear_to_srgb(v) * 255.0).round() as u8;
            // Away from a rounding tie (within 1e-9 of one, either code is right).
            let tie = ((linear_to_srgb(v) * 255.0).fract() - 0.5).abs() < 1e-9;
            if !tie {
                assert_eq!(encode.byte(v), direct, "{v}");
            }
        }
        assert_eq!((encode.byte(-0.2), encode.byte(1.7)), (0, 255));
    }

    #[test]
    fn the_transfer_functions_invert_each_other() {
        for v in 0..=255u8 {
            let x = f64::from(v) / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(x)) - x).abs() < 1e-12);
        }
        // IEC 61966-2-1's mid grey: 50% linear encodes as 0.7354.
        assert!((linear_to_srgb(0.5) - 0.735_356_983).abs() < 1e-6);
    }

    #[test]
    fn noise_on_a_flat_grey_follows_the_model() {
        let (w, h) = (200u32, 200u32);
        let sensor = RgbSensor::default().noise_only();
        for grey in [60u8, 128, 200] {
            let flat = RgbImage::from_pixel(w, h, image::Rgb([grey; 3]));
            let a = sensor.apply(&flat, 9);
            assert_eq!(a, sensor.apply(&flat, 9));
            assert_ne!(a, sensor.apply(&flat, 10));
            // Back to linear, the spread of each channel is the model's at that level (the 8-bit
            // rounding adds under 1% at these levels).
            let y = srgb_to_linear(f64::from(grey) / 255.0);
            for c in 0..3 {
                let values: Vec<f64> = a
                    .pixels()
                    .map(|p| srgb_to_linear(f64::from(p.0[c]) / 255.0))
                    .collect();
                let n = values.len() as f64;
                let mean = values.iter().sum::<f64>() / n;
                let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
                let expected = sensor.noise_sd(y);
                assert!(
                    (sd - expected).abs() < 0.1 * expected,
                    "{grey}: {sd} vs {expected}"
                );
                assert!(
                    (mean - y).abs() < 0.1 * expected,
                    "{grey}: mean {mean} vs {y}"
                );
            }
        }
    }

    #[test]
    fn exposure_and_white_balance_scale_linear_light() {
        let sensor = RgbSensor {
            exposure_ev: -1.0,
            white_balance: [1.2, 1.0, 0.5],
            shot_noise: 0.0,
            read_noise: 0.0,
            blur_sigma_px: 0.0,
        };
        let flat = RgbImage::from_pixel(4, 4, image::Rgb([150, 150, 150]));
        let out = sensor.apply(&flat, 0);
        let y = srgb_to_linear(150.0 / 255.0);
        for (c, g) in [1.2, 1.0, 0.5].iter().enumerate() {
            let expected = (linear_to_srgb(y * 0.5 * g) * 255.0).round() as u8;
            assert_eq!(out.get_pixel(2, 2).0[c], expected);
        }
    }

    #[test]
    fn blur_spreads_an_edge_by_its_sigma() {
        let sensor = RgbSensor {
            shot_noise: 0.0,
            read_noise: 0.0,
            blur_sigma_px: 1.5,
            ..RgbSensor::default()
        };
        // Black left of column 20, white from it: blurred, the linear profile is the Gaussian's
        // cumulative distribution about 19.5.
        let edge = RgbImage::from_fn(40, 3, |x, _| image::Rgb([if x < 20 { 0 } else { 255 }; 3]));
        let out = sensor.apply(&edge, 0);
        // erf by Abramowitz and Stegun 7.1.26 (error under 1.5e-7).
        let erf = |x: f64| {
            let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
            let poly = t
                * (0.254_829_592
                    + t * (-0.284_496_736
                        + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
            (1.0 - poly * (-x * x).exp()).copysign(x)
        };
        for x in 14..26 {
            let expected = 0.5 * (1.0 + erf((f64::from(x) - 19.5) / (1.5 * 2f64.sqrt())));
            let read = srgb_to_linear(f64::from(out.get_pixel(x, 1).0[0]) / 255.0);
            // Half an 8-bit step near white is 0.0045 linear; the sampled kernel is within 0.005
            // of the continuous one.
            assert!(
                (read - expected).abs() < 0.012,
                "column {x}: {read} vs {expected}"
            );
        }
        assert_eq!(out.get_pixel(19, 1).0[0], out.get_pixel(19, 0).0[0]);
    }
}
