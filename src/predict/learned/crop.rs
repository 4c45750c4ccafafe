//! The input pipeline: from an RGB-D image to the network's [4, S, S] input, and rectangles between
//! the image's pixel frame and the input's.
//!
//! - **Crop.** A square of side `crop_fraction` x the image's shorter side (2/3: 320 px of
//!   Cornell's 640 x 480), resized to S = 224. At evaluation it is the fixed centre crop: ground
//!   truth is never looked at. RGB is sampled bilinearly, depth at the nearest pixel.
//! - **Depth to [0, 1]** (the paper's 0-255 divided by 255), per image over the crop's valid
//!   pixels (finite and positive): `(max - d) / (max - min)`, so the nearest surface is 1 and the
//!   farthest 0; a pixel with no reading (NaN or 0) is 0; a crop with no depth range is 0.5
//!   where valid. The network replicates it to 3 channels (see [`super::grasp_net`]).
//! - **Depth from the support** ([`DepthReference::Support`], chosen when training and kept in
//!   the checkpoint): the height of each reading over the surface fitted under the crop's objects
//!   ([`super::support`]), divided by [`SUPPORT_HEIGHT_SCALE_M`] and clipped to [0, 1]: the
//!   table is 0 and anything 0.15 m or more above it is 1, in metres rather than per image, whatever
//!   the depth's definition (Cornell's distance from the robot's base, or camera Z) and the
//!   camera's pose. No reading is 0; a crop where no surface can be fitted takes the rule above.
//! - **Training augmentation** ([`Augment`]). The crop is rotated by an angle uniform in ±15° and
//!   its centre moved by up to ±10% of its side in x and y (the defaults); the rectangles go
//!   through the same map. (Any angle, ±180°, is one flag away; on the 50 shared samples it left
//!   the small network at the mean rectangle: 0% against 22% for ±15°, sin-cos encoding.)
//! - **One positive per image per step** ([`choose_positive`], the default `random` rule),
//!   uniform among the positives whose centre falls inside the crop (among all when none does),
//!   drawn from the step's seeded generator; `train`'s `nearest` rule is the alternative.
//! - **Encoding** of the target in the input's frame: see [`super::config::Encoding`].

use super::config::{Augment, DepthReference, Encoding, ModelConfig};
use crate::grasp::{Grasp5, PointPx};
use crate::perception::rgbd::DepthImage;
use crate::util::rng::SplitMix64;
use image::RgbImage;
use std::f64::consts::PI;

/// A similarity map from the network input's pixels (centres at integers, 0..S) to the image's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropFrame {
    /// The crop's centre in the image, pixels.
    pub centre_px: (f64, f64),
    /// The crop's side in the image, pixels.
    pub side_px: f64,
    /// Rotation from the input's axes to the image's, radians (image y down).
    pub angle_rad: f64,
    /// The input's side, pixels.
    pub input_px: u32,
}

impl CropFrame {
    /// The fixed centre crop used at evaluation.
    pub fn centred(width: u32, height: u32, config: &ModelConfig) -> Self {
        Self {
            centre_px: (
                (f64::from(width) - 1.0) / 2.0,
                (f64::from(height) - 1.0) / 2.0,
            ),
            side_px: f64::from(width.min(height)) * config.crop_fraction,
            angle_rad: 0.0,
            input_px: config.input_px,
        }
    }

    /// A training crop: the centre crop rotated by up to `augment.rotation_deg` and moved by up
    /// to `augment.shift` of its side, uniformly at random.
    pub fn augmented(
        width: u32,
        height: u32,
        config: &ModelConfig,
        augment: &Augment,
        rng: &mut SplitMix64,
    ) -> Self {
        let mut frame = Self::centred(width, height, config);
        frame.angle_rad = (rng.unit_f64() * 2.0 - 1.0) * augment.rotation_deg.to_radians();
        let shift = augment.shift * frame.side_px;
        frame.centre_px.0 += (rng.unit_f64() * 2.0 - 1.0) * shift;
        frame.centre_px.1 += (rng.unit_f64() * 2.0 - 1.0) * shift;
        frame
    }

    /// The crop around a rectangle for the graspability classifier: centred on it, turned so
    /// its closing direction runs along the input's x axis, side 1.5 x its longer side.
    pub fn around(grasp: &Grasp5, config: &ModelConfig) -> Self {
        Self {
            centre_px: (grasp.x_px, grasp.y_px),
            side_px: 1.5 * grasp.opening_px.max(grasp.plate_px).max(1.0),
            angle_rad: -grasp.angle_rad,
            input_px: config.input_px,
        }
    }

    fn scale(&self) -> f64 {
        self.side_px / f64::from(self.input_px)
    }

    fn half(&self) -> f64 {
        (f64::from(self.input_px) - 1.0) / 2.0
    }

    /// Input pixel to image pixel.
    pub fn to_image(&self, u: f64, v: f64) -> (f64, f64) {
        let (qx, qy) = (
            (u - self.half()) * self.scale(),
            (v - self.half()) * self.scale(),
        );
        let (s, c) = self.angle_rad.sin_cos();
        (
            self.centre_px.0 + c * qx - s * qy,
            self.centre_px.1 + s * qx + c * qy,
        )
    }

    /// Image pixel to input pixel.
    pub fn to_input(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.centre_px.0, y - self.centre_px.1);
        let (s, c) = self.angle_rad.sin_cos();
        let (qx, qy) = (c * dx + s * dy, -s * dx + c * dy);
        (
            qx / self.scale() + self.half(),
            qy / self.scale() + self.half(),
        )
    }

    fn map(&self, grasp: &Grasp5, f: impl Fn(f64, f64) -> (f64, f64)) -> Grasp5 {
        let vertices = grasp.vertices().map(|p| {
            let (x, y) = f(p.x, p.y);
            PointPx { x, y }
        });
        Grasp5::from_vertices(&vertices)
    }

    /// A rectangle in the image's frame, in the input's.
    pub fn grasp_to_input(&self, grasp: &Grasp5) -> Grasp5 {
        self.map(grasp, |x, y| self.to_input(x, y))
    }

    /// A rectangle in the input's frame, in the image's.
    pub fn grasp_to_image(&self, grasp: &Grasp5) -> Grasp5 {
        self.map(grasp, |u, v| self.to_image(u, v))
    }

    /// Whether an input-frame point lies inside the input.
    pub fn contains_input(&self, u: f64, v: f64) -> bool {
        let max = f64::from(self.input_px) - 0.5;
        (-0.5..max).contains(&u) && (-0.5..max).contains(&v)
    }
}

/// Colour channel `c` of `rgb` at (x, y), bilinear, in [0, 1]; black outside the image.
pub(crate) fn bilinear(rgb: &RgbImage, x: f64, y: f64, c: usize) -> f32 {
    let (w, h) = (i64::from(rgb.width()), i64::from(rgb.height()));
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
    let at = |xi: i64, yi: i64| -> f32 {
        if xi < 0 || yi < 0 || xi >= w || yi >= h {
            0.0
        } else {
            f32::from(rgb.get_pixel(xi as u32, yi as u32)[c])
        }
    };
    let (xi, yi) = (x0 as i64, y0 as i64);
    let top = at(xi, yi) * (1.0 - fx) + at(xi + 1, yi) * fx;
    let bottom = at(xi, yi + 1) * (1.0 - fx) + at(xi + 1, yi + 1) * fx;
    (top * (1.0 - fy) + bottom * fy) / 255.0
}

/// Height over the support that reads as 1 in the depth plane ([`DepthReference::Support`]), m.
pub const SUPPORT_HEIGHT_SCALE_M: f32 = 0.15;

/// The network input for one image and crop: 4 x S x S floats, channel-major (R, G, B in [0, 1],
/// depth by the module's per-image rule).
pub fn input_planes(rgb: &RgbImage, depth: &DepthImage, frame: &CropFrame) -> Vec<f32> {
    input_planes_from(rgb, depth, frame, DepthReference::Mean)
}

/// [`input_planes`] with depth measured from `reference` ([`DepthReference::Mean`]: the per-image
/// rule; [`DepthReference::Support`]: height over the fitted support, see the module docs).
pub fn input_planes_from(
    rgb: &RgbImage,
    depth: &DepthImage,
    frame: &CropFrame,
    reference: DepthReference,
) -> Vec<f32> {
    let s = frame.input_px as usize;
    let plane = s * s;
    let mut out = vec![0f32; 4 * plane];
    let (w, h) = (i64::from(depth.width()), i64::from(depth.height()));
    let mut raw_depth = vec![f32::NAN; plane];
    for v in 0..s {
        for u in 0..s {
            let (x, y) = frame.to_image(u as f64, v as f64);
            let i = v * s + u;
            for c in 0..3 {
                out[c * plane + i] = bilinear(rgb, x, y, c);
            }
            let (xi, yi) = (x.round() as i64, y.round() as i64);
            if xi >= 0 && yi >= 0 && xi < w && yi < h {
                raw_depth[i] = depth.get(xi as u32, yi as u32);
            }
        }
    }
    let valid = |d: f32| d.is_finite() && d > 0.0;
    let support = match reference {
        DepthReference::Support => super::support::fit_support(&raw_depth, s),
        DepthReference::Mean => None,
    };
    if let Some(surface) = support {
        for (i, &d) in raw_depth.iter().enumerate() {
            let under = surface.depth_m((i % s) as f64, (i / s) as f64) as f32;
            out[3 * plane + i] = if valid(d) {
                ((under - d) / SUPPORT_HEIGHT_SCALE_M).clamp(0.0, 1.0)
            } else {
                0.0
            };
        }
        return out;
    }
    let (lo, hi) = raw_depth
        .iter()
        .filter(|d| valid(**d))
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &d| {
            (lo.min(d), hi.max(d))
        });
    let range = hi - lo;
    for (i, &d) in raw_depth.iter().enumerate() {
        out[3 * plane + i] = if !valid(d) {
            0.0
        } else if range > 1e-6 {
            (hi - d) / range
        } else {
            0.5
        };
    }
    out
}

/// Picks the training target: one positive, uniform among those whose centre is inside the crop
/// (among all when none is). `None` when there are no positives.
pub fn choose_positive<'a>(
    positives: &'a [Grasp5],
    frame: &CropFrame,
    rng: &mut SplitMix64,
) -> Option<&'a Grasp5> {
    let inside: Vec<&Grasp5> = positives
        .iter()
        .filter(|g| {
            let (u, v) = frame.to_input(g.x_px, g.y_px);
            frame.contains_input(u, v)
        })
        .collect();
    if inside.is_empty() {
        if positives.is_empty() {
            return None;
        }
        return positives.get(rng.below(positives.len() as u64) as usize);
    }
    Some(inside[rng.below(inside.len() as u64) as usize])
}

/// The regression target of an input-frame rectangle.
pub fn encode(grasp: &Grasp5, encoding: Encoding, input_px: u32) -> Vec<f32> {
    let s = f64::from(input_px);
    let mut t = vec![grasp.x_px / s, grasp.y_px / s];
    match encoding {
        Encoding::SinCos => {
            t.push((2.0 * grasp.angle_rad).cos());
            t.push((2.0 * grasp.angle_rad).sin());
        }
        Encoding::Angle => t.push(grasp.angle_rad / (PI / 2.0)),
    }
    t.push(grasp.opening_px / s);
    t.push(grasp.plate_px / s);
    t.into_iter().map(|v| v as f32).collect()
}

/// An input-frame rectangle from a network output row. Non-finite outputs give `None`; sides are
/// at least one pixel.
pub fn decode(output: &[f32], encoding: Encoding, input_px: u32) -> Option<Grasp5> {
    if output.len() != encoding.outputs() as usize || output.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let s = f64::from(input_px);
    let o: Vec<f64> = output.iter().map(|&v| f64::from(v)).collect();
    let (angle, rest) = match encoding {
        Encoding::SinCos => (0.5 * o[3].atan2(o[2]), &o[4..]),
        Encoding::Angle => (o[2].clamp(-1.0, 1.0) * PI / 2.0, &o[3..]),
    };
    Some(Grasp5::new(
        o[0] * s,
        o[1] * s,
        angle,
        (rest[0] * s).max(1.0),
        (rest[1] * s).max(1.0),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::predict::learned::config::{Arch, Backbone};

    fn config() -> ModelConfig {
        ModelConfig::new(Arch::Multimodal, Backbone::Tiny)
    }

    #[test]
    fn frames_invert_and_carry_rectangles() {
        let mut rng = SplitMix64::new(3);
        let frame = CropFrame::augmented(640, 480, &config(), &Augment::default(), &mut rng);
        let (u, v) = frame.to_input(300.0, 200.0);
        let (x, y) = frame.to_image(u, v);
        assert!((x - 300.0).abs() < 1e-9 && (y - 200.0).abs() < 1e-9);
        let g = Grasp5::new(310.0, 250.0, 0.4, 60.0, 20.0);
        let back = frame.grasp_to_image(&frame.grasp_to_input(&g));
        assert!((back.x_px - g.x_px).abs() < 1e-6);
        assert!((back.opening_px - g.opening_px).abs() < 1e-6);
        assert!(crate::grasp::angle_difference_rad(back.angle_rad, g.angle_rad) < 1e-6);
        // The centre crop scales sides by 224/320.
        let centred = CropFrame::centred(640, 480, &config());
        let inside = centred.grasp_to_input(&g);
        assert!((inside.opening_px - 60.0 * 224.0 / 320.0).abs() < 1e-6);
    }

    #[test]
    fn a_rectangle_crop_turns_its_closing_axis_horizontal() {
        let g = Grasp5::new(310.0, 250.0, 0.7, 60.0, 20.0);
        let frame = CropFrame::around(&g, &config());
        let local = frame.grasp_to_input(&g);
        assert!(local.angle_rad.abs() < 1e-6, "{}", local.angle_rad);
        assert!((local.x_px - 111.5).abs() < 1e-6);
    }

    #[test]
    fn encodings_round_trip() {
        for encoding in [Encoding::SinCos, Encoding::Angle] {
            let g = Grasp5::new(100.0, 120.0, -0.6, 50.0, 25.0);
            let back = decode(&encode(&g, encoding, 224), encoding, 224).unwrap();
            assert!((back.x_px - 100.0).abs() < 1e-3);
            assert!((back.angle_rad + 0.6).abs() < 1e-5);
            assert!((back.plate_px - 25.0).abs() < 1e-3);
        }
        assert!(decode(&[f32::NAN; 6], Encoding::SinCos, 224).is_none());
        let tiny = decode(&[0.5, 0.5, 0.0, 0.0, -3.0, 0.0], Encoding::SinCos, 224).unwrap();
        assert!(tiny.is_valid());
    }

    #[test]
    fn depth_without_readings_is_zero_and_nearest_is_one() {
        let rgb = RgbImage::new(64, 48);
        let mut values = vec![1.0f32; 64 * 48];
        values[0] = f32::NAN;
        values[1] = 0.0;
        values[64 * 24 + 32] = 0.5;
        let depth = DepthImage::from_vec(64, 48, values).unwrap();
        let frame = CropFrame {
            centre_px: (31.5, 23.5),
            side_px: 48.0,
            angle_rad: 0.0,
            input_px: 48,
        };
        let planes = input_planes(&rgb, &depth, &frame);
        let d = &planes[3 * 48 * 48..];
        assert!(d.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)));
        assert_eq!(d.iter().filter(|&&v| v == 1.0).count(), 1);
        let all_nan = DepthImage::from_vec(64, 48, vec![f32::NAN; 64 * 48]).unwrap();
        assert!(
            input_planes(&rgb, &all_nan, &frame)
                .iter()
                .all(|v| *v == 0.0)
        );
    }

    #[test]
    fn depth_from_the_support_is_height_over_the_table_in_metres() {
        // A table falling away 2 mm a column and rising 1 mm a row (Cornell-like slopes), with a
        // block 30 mm above it over 12 x 10 pixels and one pixel without a reading.
        let (w, h) = (64u32, 48u32);
        let table = |x: u32, y: u32| 0.9 + 0.002 * f64::from(x) - 0.001 * f64::from(y);
        let block = |x: u32, y: u32| (20..32).contains(&x) && (10..20).contains(&y);
        let values = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let d = table(x, y) - if block(x, y) { 0.03 } else { 0.0 };
                if (x, y) == (40, 30) {
                    f32::NAN
                } else {
                    d as f32
                }
            })
            .collect();
        let depth = DepthImage::from_vec(w, h, values).unwrap();
        let frame = CropFrame {
            centre_px: (31.5, 23.5),
            side_px: 48.0,
            angle_rad: 0.0,
            input_px: 48,
        };
        let planes = input_planes_from(
            &RgbImage::new(w, h),
            &depth,
            &frame,
            DepthReference::Support,
        );
        // Input pixel (u, v) reads image pixel (u + 8, v).
        let at = |x: u32, y: u32| planes[3 * 48 * 48 + (y as usize) * 48 + (x as usize - 8)];
        let block_value = 0.03 / SUPPORT_HEIGHT_SCALE_M;
        for y in 0..h {
            for x in 8..56 {
                let want = if (x, y) == (40, 30) {
                    0.0
                } else if block(x, y) {
                    block_value
                } else {
                    0.0
                };
                assert!(
                    (at(x, y) - want).abs() < 1e-4,
                    "({x}, {y}): {} against {want}",
                    at(x, y)
                );
            }
        }
        // The per-image rule reads it by the crop's range instead, where the table's slope
        // spans more than the block: at (25, 15), (1.01 - 0.905) / (1.01 - 0.869), the farthest
        // reading at (55, 0) and the nearest at (8, 47).
        let by_range = input_planes(&RgbImage::new(w, h), &depth, &frame);
        let want = (1.01 - 0.905) / (1.01 - 0.869);
        assert!((by_range[3 * 48 * 48 + 15 * 48 + 17] - want).abs() < 1e-4);
    }
}
