//! How noisy a depth image's readings are, measured from the image itself, so that what reads
//! depth (the projection's support and landing check, the candidates' object mask) can tell a
//! sensor's scatter from geometry without being told which sensor made the image.
//!
//! The estimate: each row's second differences z(x - 1) - 2 z(x) + z(x + 1) over valid readings
//! within [`EDGE_M`] of each other (a plane's slope cancels, and surface edges are left out); for
//! independent noise of sigma their spread is sqrt(6) sigma. The mean of the smallest 80% of their
//! magnitudes keeps out what edges and curvature leave in, and is 0.5586 sqrt(6) sigma for normal
//! noise (the mean of a half-normal below its 80th percentile, q = 1.2816: sqrt(2 / pi)
//! (1 - exp(-q² / 2)) / 0.8). A rendered, exact image gives about 0 (f32 rounding).

use crate::perception::rgbd::DepthImage;

/// The mean of the smallest 80% of |X| for X standard normal.
const TRIMMED_HALF_NORMAL_MEAN: f64 = 0.5586;

/// Neighbours farther apart than this are an edge, not noise, m: 5 sigma of the difference of two
/// readings of the noisiest camera `synth` draws (4 mm sigma).
pub const EDGE_M: f64 = 0.03;

/// The fewest second differences an estimate is made from (fewer: 0).
pub const MIN_SAMPLES: usize = 20;

/// The readings' noise in the pixel box `(x0, y0, x1, y1)` (inclusive, clipped to the image),
/// one sigma, m; 0 with fewer than [`MIN_SAMPLES`] differences.
pub fn reading_noise_m(depth: &DepthImage, (x0, y0, x1, y1): (i64, i64, i64, i64)) -> f64 {
    let (w, h) = (i64::from(depth.width()), i64::from(depth.height()));
    let (x0, x1) = (x0.max(0), x1.min(w - 1));
    let (y0, y1) = (y0.max(0), y1.min(h - 1));
    let z = |x: i64, y: i64| {
        let d = f64::from(depth.get(x as u32, y as u32));
        (d.is_finite() && d > 0.0).then_some(d)
    };
    let mut second: Vec<f64> = Vec::new();
    for y in y0..=y1 {
        for x in (x0 + 1)..x1 {
            if let (Some(a), Some(b), Some(c)) = (z(x - 1, y), z(x, y), z(x + 1, y))
                && (a - b).abs() < EDGE_M
                && (c - b).abs() < EDGE_M
            {
                second.push((a - 2.0 * b + c).abs());
            }
        }
    }
    if second.len() < MIN_SAMPLES {
        return 0.0;
    }
    second.sort_by(f64::total_cmp);
    let kept = &second[..(second.len() * 4).div_ceil(5)];
    let mean = kept.iter().sum::<f64>() / kept.len() as f64;
    mean / (TRIMMED_HALF_NORMAL_MEAN * 6f64.sqrt())
}

/// [`reading_noise_m`] over the whole image.
pub fn image_noise_m(depth: &DepthImage) -> f64 {
    reading_noise_m(
        depth,
        (
            0,
            0,
            i64::from(depth.width()) - 1,
            i64::from(depth.height()) - 1,
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::SplitMix64;

    /// A plane tilted along both axes (z from 0.6 to about 0.9 m), with Gaussian noise of `sigma`.
    fn tilted_plane(sigma: f64, seed: u64) -> DepthImage {
        let (w, h) = (200u32, 150u32);
        let mut rng = SplitMix64::new(seed);
        let values = (0..w * h)
            .map(|i| {
                let (x, y) = (f64::from(i % w), f64::from(i / w));
                (0.6 + 0.001 * x + 0.0005 * y + sigma * rng.normal()) as f32
            })
            .collect();
        DepthImage::from_vec(w, h, values).unwrap()
    }

    #[test]
    fn the_estimate_recovers_the_noise_put_in_and_a_sloped_plane_alone_reads_none() {
        assert!(image_noise_m(&tilted_plane(0.0, 1)) < 1e-5);
        for sigma in [0.0005, 0.0015, 0.003] {
            let got = image_noise_m(&tilted_plane(sigma, 2));
            assert!((got - sigma).abs() < 0.05 * sigma, "{sigma}: {got}");
        }
        // A step of 5 cm across the image (an edge) is left out.
        let mut stepped = tilted_plane(0.0015, 3);
        for (i, d) in stepped.as_mut_slice().iter_mut().enumerate() {
            if i % 200 >= 100 {
                *d += 0.05;
            }
        }
        let got = image_noise_m(&stepped);
        assert!((got - 0.0015).abs() < 0.05 * 0.0015, "{got}");
        // Too few readings: no estimate.
        assert_eq!(reading_noise_m(&stepped, (0, 0, 5, 0)), 0.0);
    }
}
