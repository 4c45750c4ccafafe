//! A non-learned baseline from depth alone: find what stands above the support surface, and grasp
//! the largest such blob across its minor axis.
//!
//! 1. **Support.** The background depth around each pixel is estimated locally, so that a tilted
//!    or curved support, and Cornell's range-from-base depth (not planar in the image), need no
//!    global model. The image is cut into cells of `cell_px`. Each cell's background is the value
//!    at its centre of a quadric surface fitted by least trimmed squares (four refits, each keeping
//!    the `background_keep_fraction` of the points best explained) to the depths sampled every
//!    `sample_step_px` in the cells within half of `window_fraction` x image width around it, so
//!    objects covering less than the rest of the window do not bias it. It is interpolated
//!    bilinearly between cell centres. A pixel's height is background minus its depth.
//! 2. **Objects.** A pixel is "object" when its height is above `min_height_m` and below
//!    `max_height_m`. 4-connected blobs smaller than `min_blob_px` are noise; blobs
//!    larger than `max_blob_fraction` of the image or touching its border are background structure
//!    (walls, the table's far edge), not objects on the support.
//! 3. **Choice.** The blob of highest area x exp(-(r / (0.35 x image diagonal))^2), r its
//!    centroid's distance from the image centre (a weak prior that the object is in view, not a
//!    look at any label).
//! 4. **Grasps.** From the blob's second moments: the closing direction is its minor axis. The
//!    first grasp is at the centroid; the next two at +-1/4 of the blob's length along the major
//!    axis; the fourth at the centroid across the major axis. The opening is the blob's extent
//!    along the closing direction within a band of half the plate size around the grasp line,
//!    times (1 + `opening_margin_fraction`) plus `opening_margin_px`; the plate is
//!    `plate_fraction` x opening, clamped to [`min_plate_px`, `max_plate_px`].
//!
//! **Knowing the gripper** (the closed loop, through [`Predictor::predict_for`], on images with a
//! camera and camera-frame depth; Cornell scoring uses the rules above unchanged):
//! - when nothing stands `min_height_m` out, blobs `thin_min_height_m` above the support (a card)
//!   are looked for;
//! - along the same four lines, the rectangle spans the measured width exactly (the projection
//!   adds the clearance), its plate the gripper's pad width; the pixel scale is that of the nearest
//!   surface on the line (a mug's rim, not its floor);
//! - a width up to `squeeze_m` beyond the widest rectangle the gripper executes is grasped with
//!   the widest; a wider one (a bowl, a tape roll) is pinched at its walls or rim instead: each
//!   run of pixels along the line within `rim_band_m` of the nearest surface (a depth edge bounds
//!   it) that fits the gripper becomes a pinch;
//! - order: the lines that fit, those with fewer object pixels under the two jaws (a handle, a
//!   neighbour) first, then the pinches, then the rectangles too wide to execute (which the
//!   projection rejects as `unreachable`).

use super::Predictor;
use crate::grasp::{Grasp5, GraspLimits};
use crate::perception::rgbd::{DepthKind, Rgbd};
use crate::util::error::{Error, Result};

mod background;
mod blobs;

use background::Background;
use blobs::{Blob, blobs};

/// Settings of the analytic predictor; every default is documented on its field.
#[derive(Debug, Clone, Copy)]
pub struct AnalyticConfig {
    /// Cell size of the background estimate, pixels (default 24).
    pub cell_px: u32,
    /// Spacing of the depth samples the background is fitted to, pixels (default 8).
    pub sample_step_px: u32,
    /// Width of the background window as a fraction of the image width (default 0.4).
    pub window_fraction: f64,
    /// Fraction of a window's samples each trimmed quadric refit keeps, in (0, 1] (default 0.6).
    pub background_keep_fraction: f64,
    /// Least height above the background that counts as object, metres (default 0.008).
    pub min_height_m: f64,
    /// Greatest height above the background that counts as object, metres (default 0.25):
    /// higher is a step in the background (a table edge over the floor), not a graspable object.
    pub max_height_m: f64,
    /// Smallest blob kept, pixels (default 150).
    pub min_blob_px: usize,
    /// Largest blob kept, as a fraction of the image (default 0.25).
    pub max_blob_fraction: f64,
    /// Relative margin added to the measured extent (default 0.15).
    pub opening_margin_fraction: f64,
    /// Absolute margin added to the opening, pixels (default 6).
    pub opening_margin_px: f64,
    /// Plate size as a fraction of the opening (default 0.6).
    pub plate_fraction: f64,
    /// Smallest plate, pixels (default 12).
    pub min_plate_px: f64,
    /// Largest plate, pixels (default 40).
    pub max_plate_px: f64,
    /// Knowing the gripper, with metric depth and a camera: the least height of a thin object
    /// (a card) looked for when nothing stands `min_height_m` above the support, m (default 0.0015).
    pub thin_min_height_m: f64,
    /// Knowing the gripper: how much wider than the widest rectangle an object may be and still be
    /// grasped with the widest, m (default 0.01: its jaws then clear it by less than the
    /// projection's margin, which the landing check verifies).
    pub squeeze_m: f64,
    /// Knowing the gripper: a rim or wall is the run of pixels along the grasp line within this
    /// depth of the nearest surface on the line, m (default 0.015).
    pub rim_band_m: f64,
}

impl Default for AnalyticConfig {
    fn default() -> Self {
        Self {
            cell_px: 24,
            sample_step_px: 8,
            window_fraction: 0.4,
            background_keep_fraction: 0.6,
            min_height_m: 0.008,
            max_height_m: 0.25,
            min_blob_px: 150,
            max_blob_fraction: 0.25,
            opening_margin_fraction: 0.15,
            opening_margin_px: 6.0,
            plate_fraction: 0.6,
            min_plate_px: 12.0,
            max_plate_px: 40.0,
            thin_min_height_m: 0.0015,
            squeeze_m: 0.01,
            rim_band_m: 0.015,
        }
    }
}

/// The depth-geometry baseline (see the module docs).
#[derive(Debug, Clone, Copy, Default)]
pub struct AnalyticPredictor {
    /// Its settings.
    pub config: AnalyticConfig,
}

impl AnalyticPredictor {
    /// A predictor with the given settings.
    pub fn new(config: AnalyticConfig) -> Self {
        Self { config }
    }

    /// The pixels judged to stand above the support surface (row-major), before blob selection:
    /// what the predictor "sees". Errors when the depth image has no readings.
    pub fn object_mask(&self, rgbd: &Rgbd) -> Result<Vec<bool>> {
        self.mask_above(rgbd, self.config.min_height_m)
    }

    fn mask_above(&self, rgbd: &Rgbd, min_height_m: f64) -> Result<Vec<bool>> {
        let depth = &rgbd.depth;
        let (w, h) = (depth.width() as usize, depth.height() as usize);
        let Some(background) = Background::estimate(rgbd, &self.config) else {
            return Err(Error::Predictor {
                predictor: "analytic".into(),
                image: format!("a {w}x{h} image"),
                message: "the depth image has no readings".into(),
            });
        };
        Ok((0..w * h)
            .map(|i| {
                let d = f64::from(depth.as_slice()[i]);
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                let height_m = background.depth_at(u, v) - d;
                d.is_finite() && height_m > min_height_m && height_m < self.config.max_height_m
            })
            .collect())
    }

    /// The blob to grasp (see the module docs), if any.
    fn chosen_blob(&self, mask: &[bool], w: usize, h: usize) -> Option<Blob> {
        let (icx, icy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let scale = 0.35 * (w as f64).hypot(h as f64);
        let score = |b: &Blob| {
            let (cx, cy) = b.centroid();
            let r = (cx - icx).hypot(cy - icy) / scale;
            b.pixels.len() as f64 * (-r * r).exp()
        };
        let max_px = (self.config.max_blob_fraction * (w * h) as f64) as usize;
        blobs(mask, w, self.config.min_blob_px)
            .into_iter()
            .filter(|b| b.pixels.len() <= max_px && !b.touches_border(w, h))
            .max_by(|a, b| score(a).total_cmp(&score(b)))
    }

    /// The four grasp lines of a blob, (point, closing direction), in order (see the module docs).
    fn lines(blob: &Blob) -> [((f64, f64), (f64, f64)); 4] {
        let centre = blob.centroid();
        let major = blob.major_axis_rad();
        let major_dir = (major.cos(), major.sin());
        let minor_dir = (-major_dir.1, major_dir.0);
        let (lo, hi) = blob
            .extent(centre, major_dir, f64::INFINITY)
            .unwrap_or((0.0, 0.0));
        let quarter = (hi - lo) / 4.0;
        let along = |t: f64| (centre.0 + t * major_dir.0, centre.1 + t * major_dir.1);
        let mid = (lo + hi) / 2.0;
        [
            (centre, minor_dir),
            (along(mid - quarter), minor_dir),
            (along(mid + quarter), minor_dir),
            (centre, major_dir),
        ]
    }

    /// The blob's extent along `closing` through `at`, within a band of the plate size: (low, high)
    /// offsets along `closing`, pixels.
    fn span(&self, blob: &Blob, at: (f64, f64), closing: (f64, f64)) -> Option<(f64, f64)> {
        let c = &self.config;
        // A first plate guess from the whole blob's width, then the extent within that band.
        let (lo, hi) = blob.extent(at, closing, f64::INFINITY)?;
        let plate_guess = (c.plate_fraction * (hi - lo)).clamp(c.min_plate_px, c.max_plate_px);
        blob.extent(at, closing, plate_guess / 2.0)
    }

    fn grasp_across(&self, blob: &Blob, at: (f64, f64), closing: (f64, f64)) -> Option<Grasp5> {
        let c = &self.config;
        let (lo, hi) = self.span(blob, at, closing)?;
        let width = hi - lo + 1.0;
        let opening = width * (1.0 + c.opening_margin_fraction) + c.opening_margin_px;
        let plate = (c.plate_fraction * opening).clamp(c.min_plate_px, c.max_plate_px);
        // Centre the grasp on the blob's extent along the closing line.
        let shift = (lo + hi) / 2.0;
        let centre = (at.0 + shift * closing.0, at.1 + shift * closing.1);
        Some(Grasp5::new(
            centre.0,
            centre.1,
            (-closing.1).atan2(closing.0),
            opening,
            plate,
        ))
    }

    /// The gripper-aware rectangles (see the module docs, "Knowing the gripper").
    fn predict_for_gripper(
        &self,
        rgbd: &Rgbd,
        fx: f64,
        limits: &GraspLimits,
    ) -> Result<Vec<Grasp5>> {
        let c = &self.config;
        let (w, h) = (rgbd.depth.width() as usize, rgbd.depth.height() as usize);
        let mut mask = self.mask_above(rgbd, c.min_height_m)?;
        let mut blob = self.chosen_blob(&mask, w, h);
        if blob.is_none() {
            mask = self.mask_above(rgbd, c.thin_min_height_m)?;
            blob = self.chosen_blob(&mask, w, h);
        }
        let Some(blob) = blob else {
            return Ok(Vec::new());
        };
        let mut inside = vec![false; w * h];
        for &(x, y) in &blob.pixels {
            inside[y as usize * w + x as usize] = true;
        }
        let depth = |x: i64, y: i64| -> Option<f64> {
            (x >= 0
                && y >= 0
                && (x as usize) < w
                && (y as usize) < h
                && inside[y as usize * w + x as usize])
                .then(|| f64::from(rgbd.depth.get(x as u32, y as u32)))
                .filter(|d| d.is_finite() && *d > 0.0)
        };
        let angle = |dir: (f64, f64)| (-dir.1).atan2(dir.0);
        let (mut fitting, mut pinches, mut too_wide) = (Vec::new(), Vec::new(), Vec::new());
        for (at, dir) in Self::lines(&blob) {
            let Some((lo, hi)) = self.span(&blob, at, dir) else {
                continue;
            };
            // The nearest surface along the line sets the pixel scale (a mug's rim, not its floor).
            let samples: Vec<(f64, f64)> = ((lo.floor() as i64)..=(hi.ceil() as i64))
                .filter_map(|t| {
                    let t = t as f64;
                    let (x, y) = (at.0 + t * dir.0, at.1 + t * dir.1);
                    depth(x.round() as i64, y.round() as i64).map(|d| (t, d))
                })
                .collect();
            let Some(near) = samples.iter().map(|s| s.1).min_by(f64::total_cmp) else {
                continue;
            };
            let metres_per_px = near / fx;
            let plate = (limits.pad_width_m / metres_per_px).max(c.min_plate_px);
            let width_px = hi - lo + 1.0;
            let width_m = width_px * metres_per_px;
            let shift = (lo + hi) / 2.0;
            let centre = (at.0 + shift * dir.0, at.1 + shift * dir.1);
            if width_m <= limits.widest_m + c.squeeze_m {
                // Within the widest rectangle, or a little wider: the widest, whose jaws the
                // projection's landing check then verifies.
                // 1 mm under the widest: the projection's pixel scale (on the grasp plane) may
                // differ from this one by a fraction of a per cent.
                let opening = width_px.min((limits.widest_m - 0.001) / metres_per_px);
                let g = Grasp5::new(centre.0, centre.1, angle(dir), opening, plate);
                fitting.push((under_jaws(&mask, (w, h), &g, metres_per_px, limits), g));
                continue;
            }
            too_wide.push(Grasp5::new(centre.0, centre.1, angle(dir), width_px, plate));
            // Walls and rims: runs of pixels within the rim band of the nearest surface.
            let rim_m = near + c.rim_band_m;
            let scale = (metres_per_px, limits.widest_m);
            pinches.extend(rim_pinches(&samples, rim_m, (at, dir), scale, plate));
        }
        // Lines whose jaws come down clear first (stable: otherwise in line order).
        fitting.sort_by_key(|(blocked, _)| *blocked);
        Ok(fitting
            .into_iter()
            .map(|(_, g)| g)
            .chain(pinches)
            .chain(too_wide)
            .filter(Grasp5::is_valid)
            .collect())
    }
}

/// The pinches across the walls and rims a line crosses: each run of `samples` (position along
/// the line, depth) within `rim_m` of the camera, at least 2 px long and no wider than the widest
/// opening; `scale` is (metres per pixel, the widest opening in metres).
fn rim_pinches(
    samples: &[(f64, f64)],
    rim_m: f64,
    (at, dir): ((f64, f64), (f64, f64)),
    (metres_per_px, widest_m): (f64, f64),
    plate: f64,
) -> Vec<Grasp5> {
    let angle = (-dir.1).atan2(dir.0);
    rim_runs(samples, rim_m)
        .into_iter()
        .filter_map(|(a, b)| {
            let len_px = b - a + 1.0;
            let mid = (a + b) / 2.0;
            (len_px >= 2.0 && len_px * metres_per_px <= widest_m)
                .then(|| Grasp5::new(at.0 + mid * dir.0, at.1 + mid * dir.1, angle, len_px, plate))
        })
        .collect()
}

impl Predictor for AnalyticPredictor {
    fn name(&self) -> &str {
        "analytic"
    }

    fn predict(&self, rgbd: &Rgbd) -> Result<Vec<Grasp5>> {
        let (w, h) = (rgbd.depth.width() as usize, rgbd.depth.height() as usize);
        let mask = self.object_mask(rgbd)?;
        let Some(blob) = self.chosen_blob(&mask, w, h) else {
            return Ok(Vec::new());
        };
        Ok(Self::lines(&blob)
            .iter()
            .filter_map(|&(at, dir)| self.grasp_across(&blob, at, dir))
            .filter(Grasp5::is_valid)
            .collect())
    }

    fn predict_for(&self, rgbd: &Rgbd, limits: &GraspLimits) -> Result<Vec<Grasp5>> {
        match rgbd.camera {
            Some(camera) if rgbd.depth_kind == DepthKind::CameraZ => {
                self.predict_for_gripper(rgbd, camera.intrinsics.fx, limits)
            }
            _ => self.predict(rgbd),
        }
    }
}

/// Object pixels of `mask` beside `g` where its two jaws come down (a handle, a neighbour): from
/// the rectangle's edge out past the jaw (its clearance and its thickness), across the pad with
/// the same clearance either side.
fn under_jaws(
    mask: &[bool],
    (w, h): (usize, usize),
    g: &Grasp5,
    metres_per_px: f64,
    limits: &GraspLimits,
) -> usize {
    let (sin, cos) = g.angle_rad.sin_cos();
    let (dx, dy) = (cos, -sin);
    let inner = g.opening_px / 2.0 + 1.0;
    let outer = inner + (limits.clearance_per_side_m + limits.finger_thickness_m) / metres_per_px;
    let half_pad = (limits.pad_width_m / 2.0 + limits.clearance_per_side_m) / metres_per_px;
    let reach = outer.hypot(half_pad).ceil() as i64;
    let (cx, cy) = (g.x_px.round() as i64, g.y_px.round() as i64);
    let mut n = 0;
    for y in (cy - reach).max(0)..=(cy + reach).min(h as i64 - 1) {
        for x in (cx - reach).max(0)..=(cx + reach).min(w as i64 - 1) {
            let (ox, oy) = (x as f64 - g.x_px, y as f64 - g.y_px);
            let along = (ox * dx + oy * dy).abs();
            let across = (-ox * dy + oy * dx).abs();
            if along >= inner && along <= outer && across <= half_pad {
                n += usize::from(mask[y as usize * w + x as usize]);
            }
        }
    }
    n
}

/// The runs (first, last position along the line) of `samples` (position, depth) nearer than
/// `depth_limit_m`, gaps of up to 2 pixels bridged.
fn rim_runs(samples: &[(f64, f64)], depth_limit_m: f64) -> Vec<(f64, f64)> {
    let mut run: Option<(f64, f64)> = None;
    let mut runs = Vec::new();
    for &(t, d) in samples {
        if d <= depth_limit_m {
            run = Some(match run {
                Some((a, b)) if t - b <= 2.0 => (a, t),
                Some(r) => {
                    runs.push(r);
                    (t, t)
                }
                None => (t, t),
            });
        }
    }
    runs.extend(run);
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::rgbd::{DepthImage, DepthKind};
    use image::RgbImage;

    /// A tilted table at camera-Z depth with a box 4 cm tall, 80 x 30 px, turned 30 degrees.
    fn scene() -> Rgbd {
        let (w, h) = (320u32, 240u32);
        let mut depth = DepthImage::empty(w, h);
        let angle: f64 = 30f64.to_radians();
        for v in 0..h {
            for u in 0..w {
                let table = 1.0 / (1.0 / 0.8 + 0.0004 * f64::from(u) - 0.0002 * f64::from(v));
                let (dx, dy) = (f64::from(u) - 170.0, f64::from(v) - 110.0);
                let along = dx * angle.cos() - dy * angle.sin();
                let across = dx * angle.sin() + dy * angle.cos();
                let inside = along.abs() <= 40.0 && across.abs() <= 15.0;
                let d = if inside { table - 0.04 } else { table };
                depth.as_mut_slice()[(v * w + u) as usize] = d as f32;
            }
        }
        Rgbd {
            rgb: RgbImage::new(w, h),
            depth,
            depth_kind: DepthKind::CameraZ,
            camera: None,
        }
    }

    #[test]
    fn grasps_a_box_across_its_narrow_side() {
        let grasps = AnalyticPredictor::default().predict(&scene()).unwrap();
        assert_eq!(grasps.len(), 4);
        let g = grasps[0];
        assert!(
            (g.x_px - 170.0).abs() < 1.5 && (g.y_px - 110.0).abs() < 1.5,
            "{g:?}"
        );
        // Major axis at 30 degrees counter-clockwise on screen; closing across it: -60 degrees.
        let expected = (-60f64).to_radians();
        assert!(
            crate::grasp::angle_difference_rad(g.angle_rad, expected) < 3f64.to_radians(),
            "{g:?}"
        );
        // 30 px across plus margins.
        assert!(g.opening_px > 30.0 && g.opening_px < 50.0, "{g:?}");
        // The last candidate closes along the box's length.
        let along = grasps[3];
        assert!(along.opening_px > 80.0, "{along:?}");
    }

    #[test]
    fn flat_table_gives_no_grasp_and_no_depth_is_an_error() {
        let mut rgbd = scene();
        for (i, d) in rgbd.depth.as_mut_slice().iter_mut().enumerate() {
            let (u, v) = ((i % 320) as f64, (i / 320) as f64);
            *d = (1.0 / (1.0 / 0.8 + 0.0004 * u - 0.0002 * v)) as f32;
        }
        assert!(
            AnalyticPredictor::default()
                .predict(&rgbd)
                .unwrap()
                .is_empty()
        );
        rgbd.depth = DepthImage::empty(320, 240);
        assert!(AnalyticPredictor::default().predict(&rgbd).is_err());
    }
}
