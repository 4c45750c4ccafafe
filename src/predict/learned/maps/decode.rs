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
//!
//! Step 3 reads the width one of two ways ([`WidthReading`]). The reference's reads the width map
//! as it is. Its training targets ([`super::targets`]) are 0 in all four maps wherever no grasp is
//! centred, so a network trained on them with a squared (or smooth L1) loss learns, at each pixel,
//! about P(grasp) x E[width | grasp] on the width map and P(grasp) on the quality map. Where the
//! quality is below 1 (a small object, a few label pixels, a blurred map), the raw width is the
//! opening scaled down by that probability. The conditional reading divides the width map by the
//! quality map at the peak, both filtered with the width's sigma, which gives E[width | grasp]:
//! the opening of the grasps the quality map found there.
//!
//! Measured 2026-12-20 (docs/history/grasp-maps.md): with `models/ggcnn-synth` it took the
//! ball's median opening from 33 px to 59 px (its labels open 61).

use super::{GraspMaps, WIDTH_SCALE_PX};
use crate::grasp::Grasp5;

/// How the opening is read from the width map at a peak (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum WidthReading {
    /// The reference's: the filtered width map x [`WIDTH_SCALE_PX`].
    #[default]
    Reference,
    /// The filtered width map divided by the quality map filtered the same way (at least the
    /// peak threshold, and at least 0.001), at most 1, x [`WIDTH_SCALE_PX`].
    Conditional,
}

impl WidthReading {
    /// The name used on the command line and in fingerprints.
    pub fn as_str(self) -> &'static str {
        match self {
            WidthReading::Reference => "reference",
            WidthReading::Conditional => "conditional",
        }
    }
}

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
    /// How the width map is read (the reference's).
    pub width_reading: WidthReading,
}

impl DecodeConfig {
    /// The reference values with the width read as `width_reading` says.
    pub fn reading(width_reading: WidthReading) -> Self {
        Self {
            width_reading,
            ..Self::default()
        }
    }
}

impl Default for DecodeConfig {
    fn default() -> Self {
        Self {
            quality_sigma_px: 2.0,
            angle_sigma_px: 2.0,
            width_sigma_px: 1.0,
            min_distance_px: 20,
            threshold: 0.2,
            width_reading: WidthReading::Reference,
        }
    }
}

/// A peak threshold as [`DecodeConfig::threshold`] takes it: a quality from 0 (any peak) up to
/// but not including 1 (`--peak-threshold`, Python's `peak_threshold`); the error says what was
/// expected.
pub fn checked_threshold(q: f32) -> Result<f32, String> {
    if (0.0..1.0).contains(&q) {
        Ok(q)
    } else {
        Err(format!(
            "expected a quality from 0 (any peak) up to but not including 1, got {q}"
        ))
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

/// A separable Gaussian filter with repeated edges; non-finite inputs count as 0. Rows first,
/// then columns, each output the kernel's taps summed in order (the plain double loop's bits).
pub fn gaussian(values: &[f32], width: usize, height: usize, sigma: f64) -> Vec<f32> {
    let k = kernel(sigma);
    let clean: Vec<f32> = values
        .iter()
        .map(|v| if v.is_finite() { *v } else { 0.0 })
        .collect();
    // The row pass as a column pass of the transpose (height wide, width tall).
    let rows = transpose(
        &gaussian_columns(&transpose(&clean, width, height), height, width, &k),
        height,
        width,
    );
    gaussian_columns(&rows, width, height, &k)
}

/// `values` (`width` x `height`, row-major) transposed: `height` wide, `width` tall.
fn transpose(values: &[f32], width: usize, height: usize) -> Vec<f32> {
    let mut out = vec![0f32; values.len()];
    const TILE: usize = 32;
    for y0 in (0..height).step_by(TILE) {
        for x0 in (0..width).step_by(TILE) {
            for y in y0..(y0 + TILE).min(height) {
                for x in x0..(x0 + TILE).min(width) {
                    out[x * height + y] = values[y * width + x];
                }
            }
        }
    }
    out
}

/// The 1-D filter `k` (odd length, centred) down every column, edges repeated: whole rows at a
/// time, so the inner loop runs along contiguous memory.
fn gaussian_columns(values: &[f32], width: usize, height: usize, k: &[f32]) -> Vec<f32> {
    let r = (k.len() / 2) as i64;
    let row = |y: i64| {
        let y = y.clamp(0, height as i64 - 1) as usize;
        &values[y * width..(y + 1) * width]
    };
    let mut out = vec![0f32; values.len()];
    for (y, acc) in out.chunks_exact_mut(width.max(1)).enumerate().take(height) {
        let y = y as i64;
        for (o, v) in acc.iter_mut().zip(row(y - r)) {
            *o = k[0] * v;
        }
        for (j, w) in k.iter().enumerate().skip(1) {
            for (o, v) in acc.iter_mut().zip(row(y + j as i64 - r)) {
                *o += w * v;
            }
        }
    }
    out
}

/// The maximum down every column over windows of `radius` either side, clamped to the ends (the
/// same as repeating the edge values): van Herk and Gil-Werman's three maxima per pixel, whole
/// rows at a time. The column is cut into blocks of 2 radius + 1 rows, padded with -inf; a window
/// is the suffix maximum of the block it starts in and the prefix maximum of the one it ends in.
fn max_columns(values: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    let window = 2 * radius + 1;
    let padded = (height + 2 * radius).div_ceil(window) * window;
    // Padded row i is original row i - radius.
    let source = |i: usize| {
        (i >= radius && i - radius < height).then(|| &values[(i - radius) * width..][..width])
    };
    let mut prefix = vec![f32::NEG_INFINITY; padded * width];
    let mut suffix = vec![f32::NEG_INFINITY; padded * width];
    for i in 0..padded {
        let (done, rest) = prefix.split_at_mut(i * width);
        let current = &mut rest[..width];
        if let Some(src) = source(i) {
            current.copy_from_slice(src);
        }
        if i % window != 0 {
            for (c, p) in current.iter_mut().zip(&done[(i - 1) * width..]) {
                *c = c.max(*p);
            }
        }
    }
    for i in (0..padded).rev() {
        let (head, tail) = suffix.split_at_mut((i + 1) * width);
        let current = &mut head[i * width..];
        if let Some(src) = source(i) {
            current.copy_from_slice(src);
        }
        if (i + 1) % window != 0 {
            for (c, n) in current.iter_mut().zip(&tail[..width]) {
                *c = c.max(*n);
            }
        }
    }
    let mut out = vec![f32::NEG_INFINITY; values.len()];
    for (y, o) in out.chunks_exact_mut(width.max(1)).enumerate().take(height) {
        // Output row y spans padded rows y ..= y + 2 radius.
        let (starts, ends) = (
            &suffix[y * width..][..width],
            &prefix[(y + window - 1) * width..][..width],
        );
        for ((o, s), e) in o.iter_mut().zip(starts).zip(ends) {
            *o = s.max(*e);
        }
    }
    out
}

/// The maximum over a (2 radius + 1)-square window, edges repeated (separable: the columns, then
/// the rows as the columns of the transpose).
fn maximum_filter(values: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    let columns = max_columns(values, width, height, radius);
    transpose(
        &max_columns(&transpose(&columns, width, height), height, width, radius),
        height,
        width,
    )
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
            let width = at(&maps.width, config.width_sigma_px);
            let width = match config.width_reading {
                WidthReading::Reference => width,
                WidthReading::Conditional => {
                    // At least the threshold (a peak exceeds it), and never 0 when it is 0.
                    let quality = at(&maps.quality, config.width_sigma_px)
                        .max(f64::from(config.threshold))
                        .max(1e-3);
                    (width / quality).min(1.0)
                }
            };
            let opening_px = (width * WIDTH_SCALE_PX).max(1.0);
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

    /// The filter as a plain double loop: rows, then columns, each tap read through a clamped
    /// index and the taps summed in order.
    fn plain_gaussian(values: &[f32], width: usize, height: usize, sigma: f64) -> Vec<f32> {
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

    #[test]
    fn the_fast_filters_agree_with_the_plain_ones() {
        // Sizes above, at and below the windows (11 for the maximum, 17 and 9 for the kernels),
        // odd and even, with NaN, infinity and negative values.
        for (w, h) in [(37, 23), (11, 5), (1, 40), (40, 1), (8, 17), (300, 7)] {
            let mut v: Vec<f32> = (0..w * h)
                .map(|i| ((i * 7919) % 101) as f32 / 100.0 - 0.3)
                .collect();
            v[(w * h) / 2] = f32::NAN;
            v[(w * h) / 3] = f32::INFINITY;
            let fast = maximum_filter(&v, w, h, 5);
            for sigma in [2.0, 1.0] {
                let full = gaussian(&v, w, h, sigma);
                let plain = plain_gaussian(&v, w, h, sigma);
                let same = full
                    .iter()
                    .zip(&plain)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(
                    same,
                    "{w} x {h}, sigma {sigma}: not the plain filter's bits"
                );
            }
            let full = gaussian(&v, w, h, 2.0);
            for y in 0..h {
                for x in 0..w {
                    let mut m = f32::NEG_INFINITY;
                    for yy in y.saturating_sub(5)..(y + 6).min(h) {
                        for xx in x.saturating_sub(5)..(x + 6).min(w) {
                            m = m.max(v[yy * w + xx]);
                        }
                    }
                    // NaN never wins a maximum, in either filter.
                    assert_eq!(fast[y * w + x], m, "({x}, {y})");
                    assert!((gaussian_at(&v, w, h, 2.0, x, y) - full[y * w + x]).abs() < 1e-5);
                }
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

    #[test]
    fn a_lower_threshold_proposes_a_low_plateau_read_as_its_conditional_width() {
        // A 30 x 30 plateau of quality 0.15 (under the reference's 0.2) with width 0.06
        // everywhere: its inside, 8 px (the quality filter's reach) from its edge, filters to
        // 0.15 again, so the only peak is there and its conditional width is 0.06 / 0.15.
        let (w, h) = (100, 100);
        let mut maps = GraspMaps::zeros(w, h);
        for y in 35..65 {
            for x in 35..65 {
                maps.quality[y * w + x] = 0.15;
            }
        }
        maps.width.iter_mut().for_each(|v| *v = 0.06);
        maps.cos2.iter_mut().for_each(|v| *v = 1.0);
        let reference = DecodeConfig::reading(WidthReading::Conditional);
        assert!(decode_maps(&maps, &reference, 5).is_empty());
        let lower = DecodeConfig {
            threshold: 0.1,
            ..reference
        };
        let found = decode_maps(&maps, &lower, 5);
        assert_eq!(found.len(), 1, "{found:?}");
        let g = found[0].grasp;
        assert!(
            (43.0..57.0).contains(&g.x_px) && (43.0..57.0).contains(&g.y_px),
            "{g:?}"
        );
        assert!((found[0].quality - 0.15).abs() < 1e-5);
        let expected_px = 0.06 / 0.15 * WIDTH_SCALE_PX;
        assert!(
            (g.opening_px - expected_px).abs() < 1e-3 * expected_px,
            "{g:?}"
        );
    }
}
