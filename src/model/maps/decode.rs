//! From four grasp maps to rectangles, best first: the reference post-processing of GG-CNN and
//! GR-ConvNet (dougsm/ggcnn `models/common.py` `post_process_output` and
//! `utils/dataset_processing/grasp.py` `detect_grasps`; skumra/robotic-grasping
//! `inference/post_process.py` and the same `detect_grasps`), one module for every map model.
//!
//! 1. Gaussian filters (scikit-image's `gaussian`: kernel truncated at 4 sigma, edges repeated)
//!    with sigma 2.0 px on the quality map, 2.0 px on the cos and sin maps and 1.0 px on the width
//!    map. The reference filters the angle after `atan2` instead of cos and sin before it; filtering
//!    cos and sin cannot smear an angle across the ±90° wrap, which the angle map's filter does.
//! 2. Local maxima of the filtered quality (scikit-image's `peak_local_max` with `min_distance=20`,
//!    `threshold_abs=0.2` and its default `exclude_border`): a pixel at least as high as every pixel
//!    within 20 px (Chebyshev), strictly above 0.2, not within 20 px of the border; highest first
//!    (ties in raster order), each dropping the lower ones within 20 px.
//! 3. At each peak: angle = atan2(sin, cos) / 2, opening = width x [`WIDTH_SCALE_PX`], plate size =
//!    opening / 2. Non-finite values in the maps count as 0.

use super::{GraspMaps, WIDTH_SCALE_PX};
use crate::grasp::Grasp5;

/// The post-processing's settings (the reference values by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodeConfig {
    /// Gaussian sigma of the quality map, pixels (2.0).
    pub quality_sigma_px: f64,
    /// Gaussian sigma of the cos and sin maps, pixels (2.0).
    pub angle_sigma_px: f64,
    /// Gaussian sigma of the width map, pixels (1.0).
    pub width_sigma_px: f64,
    /// The smallest distance between two peaks, and from a peak to the border, pixels (20).
    pub min_distance_px: usize,
    /// The quality a peak must exceed (0.2).
    pub threshold: f32,
}

impl Default for DecodeConfig {
    fn default() -> Self {
        Self {
            quality_sigma_px: 2.0,
            angle_sigma_px: 2.0,
            width_sigma_px: 1.0,
            min_distance_px: 20,
            threshold: 0.2,
        }
    }
}

/// One decoded grasp: the rectangle in the maps' pixel frame and its filtered quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapGrasp {
    /// The rectangle, in the maps' pixels.
    pub grasp: Grasp5,
    /// The filtered quality at its centre.
    pub quality: f32,
}

/// The normalised 1-D Gaussian kernel scikit-image uses: radius `round(4 sigma)`.
fn kernel(sigma: f64) -> Vec<f32> {
    if sigma <= 0.0 {
        return vec![1.0];
    }
    let radius = (4.0 * sigma + 0.5) as i64;
    let weights: Vec<f64> = (-radius..=radius)
        .map(|i| (-0.5 * (i as f64 / sigma).powi(2)).exp())
        .collect();
    let sum: f64 = weights.iter().sum();
    weights.iter().map(|w| (w / sum) as f32).collect()
}

/// A separable Gaussian filter with repeated edges; non-finite inputs count as 0.
pub fn gaussian(values: &[f32], width: usize, height: usize, sigma: f64) -> Vec<f32> {
    let k = kernel(sigma);
    let r = (k.len() / 2) as i64;
    let clean: Vec<f32> = values
        .iter()
        .map(|v| if v.is_finite() { *v } else { 0.0 })
        .collect();
    let clamp = |i: i64, n: usize| i.clamp(0, n as i64 - 1) as usize;
    let mut rows = vec![0f32; clean.len()];
    for y in 0..height {
        for x in 0..width {
            rows[y * width + x] = k
                .iter()
                .enumerate()
                .map(|(j, w)| w * clean[y * width + clamp(x as i64 + j as i64 - r, width)])
                .sum();
        }
    }
    let mut out = vec![0f32; clean.len()];
    for y in 0..height {
        for x in 0..width {
            out[y * width + x] = k
                .iter()
                .enumerate()
                .map(|(j, w)| w * rows[clamp(y as i64 + j as i64 - r, height) * width + x])
                .sum();
        }
    }
    out
}

/// The sliding maximum of `line` over windows of `radius` either side, clamped to the ends (the
/// same as repeating the edge values), in O(n) with a monotone queue of indices.
fn sliding_max(line: &[f32], radius: usize, out: &mut [f32]) {
    let n = line.len();
    let mut queue: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    let mut next = 0;
    for (i, o) in out.iter_mut().enumerate().take(n) {
        let last = (i + radius).min(n - 1);
        while next <= last {
            while queue.back().is_some_and(|&b| line[b] <= line[next]) {
                queue.pop_back();
            }
            queue.push_back(next);
            next += 1;
        }
        while queue.front().is_some_and(|&f| f + radius < i) {
            queue.pop_front();
        }
        *o = queue.front().map_or(f32::NEG_INFINITY, |&f| line[f]);
    }
}

/// The maximum over a (2 radius + 1)-square window, edges repeated (separable).
fn maximum_filter(values: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    let mut rows = vec![f32::NEG_INFINITY; values.len()];
    for y in 0..height {
        let span = y * width..(y + 1) * width;
        sliding_max(&values[span.clone()], radius, &mut rows[span]);
    }
    let mut out = vec![f32::NEG_INFINITY; values.len()];
    let (mut column, mut filtered) = (vec![0f32; height], vec![0f32; height]);
    for x in 0..width {
        for y in 0..height {
            column[y] = rows[y * width + x];
        }
        sliding_max(&column, radius, &mut filtered);
        for y in 0..height {
            out[y * width + x] = filtered[y];
        }
    }
    out
}

/// The Gaussian filter of [`gaussian`] at one pixel only.
fn gaussian_at(values: &[f32], width: usize, height: usize, sigma: f64, x: usize, y: usize) -> f32 {
    let k = kernel(sigma);
    let r = (k.len() / 2) as i64;
    let clamp = |i: i64, n: usize| i.clamp(0, n as i64 - 1) as usize;
    let mut sum = 0f32;
    for (j, wy) in k.iter().enumerate() {
        let yy = clamp(y as i64 + j as i64 - r, height);
        let row: f32 = k
            .iter()
            .enumerate()
            .map(|(i, wx)| {
                let v = values[yy * width + clamp(x as i64 + i as i64 - r, width)];
                wx * if v.is_finite() { v } else { 0.0 }
            })
            .sum();
        sum += wy * row;
    }
    sum
}

/// Peaks of `values` as (column, row), highest first (see the module docs, step 2).
pub fn local_maxima(
    values: &[f32],
    width: usize,
    height: usize,
    min_distance: usize,
    threshold: f32,
    max_peaks: usize,
) -> Vec<(usize, usize)> {
    let maxima = maximum_filter(values, width, height, min_distance);
    let mut candidates: Vec<(usize, usize)> = Vec::new();
    if width > 2 * min_distance && height > 2 * min_distance {
        for y in min_distance..height - min_distance {
            for x in min_distance..width - min_distance {
                let v = values[y * width + x];
                if v > threshold && v == maxima[y * width + x] {
                    candidates.push((x, y));
                }
            }
        }
    }
    // Stable: equal heights keep raster order.
    candidates.sort_by(|a, b| values[b.1 * width + b.0].total_cmp(&values[a.1 * width + a.0]));
    let mut kept: Vec<(usize, usize)> = Vec::new();
    for c in candidates {
        if kept.len() == max_peaks {
            break;
        }
        let near = kept
            .iter()
            .any(|k| k.0.abs_diff(c.0).max(k.1.abs_diff(c.1)) <= min_distance);
        if !near {
            kept.push(c);
        }
    }
    kept
}

/// The top `top_k` grasps of the maps, best first, in the maps' pixel frame.
pub fn decode_maps(maps: &GraspMaps, config: &DecodeConfig, top_k: usize) -> Vec<MapGrasp> {
    let (w, h) = (maps.width_px, maps.height_px);
    if w == 0 || h == 0 || top_k == 0 {
        return Vec::new();
    }
    let quality = gaussian(&maps.quality, w, h, config.quality_sigma_px);
    let peaks = local_maxima(
        &quality,
        w,
        h,
        config.min_distance_px,
        config.threshold,
        top_k,
    );
    if peaks.is_empty() {
        return Vec::new();
    }
    // The other maps matter only at the peaks: filtered there alone.
    peaks
        .into_iter()
        .map(|(x, y)| {
            let at = |m: &[f32], sigma: f64| f64::from(gaussian_at(m, w, h, sigma, x, y));
            let angle_rad = 0.5
                * at(&maps.sin2, config.angle_sigma_px)
                    .atan2(at(&maps.cos2, config.angle_sigma_px));
            let opening_px = (at(&maps.width, config.width_sigma_px) * WIDTH_SCALE_PX).max(1.0);
            MapGrasp {
                grasp: Grasp5::new(
                    x as f64,
                    y as f64,
                    angle_rad,
                    opening_px,
                    (opening_px / 2.0).max(1.0),
                ),
                quality: quality[y * w + x],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernel_is_scikit_images() {
        // sigma 1: radius 4, weights exp(-i^2/2) normalised.
        let k = kernel(1.0);
        assert_eq!(k.len(), 9);
        let sum: f64 = (-4..=4).map(|i: i32| (-0.5 * f64::from(i * i)).exp()).sum();
        assert!((f64::from(k[4]) - 1.0 / sum).abs() < 1e-6);
        assert_eq!(kernel(2.0).len(), 17);
    }

    #[test]
    fn a_constant_survives_the_filter_and_nan_counts_as_zero() {
        let mut v = vec![0.5f32; 30 * 20];
        let out = gaussian(&v, 30, 20, 2.0);
        assert!(out.iter().all(|x| (x - 0.5).abs() < 1e-5));
        v[0] = f32::NAN;
        assert!(gaussian(&v, 30, 20, 2.0).iter().all(|x| x.is_finite()));
    }

    #[test]
    fn the_fast_filters_agree_with_the_plain_ones() {
        let (w, h) = (37, 23);
        let v: Vec<f32> = (0..w * h)
            .map(|i| ((i * 7919) % 101) as f32 / 100.0)
            .collect();
        let fast = maximum_filter(&v, w, h, 5);
        let full = gaussian(&v, w, h, 2.0);
        for y in 0..h {
            for x in 0..w {
                let mut m = f32::NEG_INFINITY;
                for yy in y.saturating_sub(5)..(y + 6).min(h) {
                    for xx in x.saturating_sub(5)..(x + 6).min(w) {
                        m = m.max(v[yy * w + xx]);
                    }
                }
                assert_eq!(fast[y * w + x], m, "({x}, {y})");
                assert!((gaussian_at(&v, w, h, 2.0, x, y) - full[y * w + x]).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn peaks_keep_their_distance_and_the_border() {
        let (w, h) = (130, 120);
        let mut v = vec![0f32; w * h];
        v[40 * w + 50] = 0.9; // kept
        v[40 * w + 60] = 0.8; // 10 px from a higher one: not a local maximum
        v[40 * w + 90] = 0.7; // 30 px from the 0.8: kept
        v[5 * w + 50] = 1.0; // inside the 20 px border band: dropped
        v[70 * w + 100] = 0.15; // under the threshold
        // A plateau: two equal pixels 10 px apart are both maxima; the first in raster order stays.
        v[90 * w + 40] = 0.5;
        v[90 * w + 50] = 0.5;
        let peaks = local_maxima(&v, w, h, 20, 0.2, 10);
        assert_eq!(peaks, vec![(50, 40), (90, 40), (40, 90)]);
        assert_eq!(local_maxima(&v, w, h, 20, 0.2, 1), vec![(50, 40)]);
    }
}
