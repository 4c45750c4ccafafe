//! Any predictor, told the gripper's limits: after each of its rectangles, the same rectangle
//! opened to the widest the gripper executes, when that is wider. A parallel gripper that opens
//! more than an object needs loses nothing but clearance to its neighbours, which the projection's
//! landing check verifies; a rectangle a few pixels too narrow for its object (a mug's 80 mm
//! body with a gripper that opens 100 mm) is otherwise refused as `jaws_blocked`. With the closed
//! loop's screening (`--screen`) the widened rectangle is tried when the predicted one is refused.
//!
//! The pixel scale is that of the nearest surface along the rectangle's closing line (a mug's rim,
//! not its floor), as the analytic baseline sizes its rectangles; the widest is 1 mm under the
//! gripper's widest rectangle, since the projection's scale (on the grasp plane) may differ from
//! this one by a fraction of a per cent. Images without a camera, or whose depth is not camera
//! Z, get the rectangles unchanged, as does `predict` (no limits).

use super::Predictor;
use crate::grasp::{Grasp5, GraspLimits};
use crate::perception::rgbd::{DepthKind, Rgbd};
use crate::util::error::Result;

/// The widening of [`WidestToo`]: this much under the gripper's widest rectangle, m.
const UNDER_WIDEST_M: f64 = 0.001;

/// `inner`'s rectangles, each followed by itself opened to the widest (see the module docs).
pub struct WidestToo {
    inner: Box<dyn Predictor>,
}

impl WidestToo {
    /// Wraps `inner`.
    pub fn new(inner: Box<dyn Predictor>) -> Self {
        Self { inner }
    }
}

/// Metres per pixel at the nearest surface along `g`'s closing line, over its opening.
fn metres_per_px(rgbd: &Rgbd, g: &Grasp5, fx: f64) -> Option<f64> {
    let (w, h) = (
        i64::from(rgbd.depth.width()),
        i64::from(rgbd.depth.height()),
    );
    let (sin, cos) = g.angle_rad.sin_cos();
    let half = (g.opening_px / 2.0).ceil() as i64;
    (-half..=half)
        .filter_map(|t| {
            let t = t as f64;
            // The closing direction on screen (y down), as the rectangle's angle says.
            let (x, y) = (
                (g.x_px + t * cos).round() as i64,
                (g.y_px - t * sin).round() as i64,
            );
            ((0..w).contains(&x) && (0..h).contains(&y))
                .then(|| f64::from(rgbd.depth.get(x as u32, y as u32)))
                .filter(|d| d.is_finite() && *d > 0.0)
        })
        .min_by(f64::total_cmp)
        .map(|near| near / fx)
}

impl Predictor for WidestToo {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn fingerprint(&self) -> String {
        format!("{}:widest-too", self.inner.fingerprint())
    }

    fn predict(&self, rgbd: &Rgbd) -> Result<Vec<Grasp5>> {
        self.inner.predict(rgbd)
    }

    fn predict_for(&self, rgbd: &Rgbd, limits: &GraspLimits) -> Result<Vec<Grasp5>> {
        let rectangles = self.inner.predict_for(rgbd, limits)?;
        let fx = match rgbd.camera {
            Some(camera) if rgbd.depth_kind == DepthKind::CameraZ => camera.intrinsics.fx,
            _ => return Ok(rectangles),
        };
        let mut out = Vec::with_capacity(2 * rectangles.len());
        for g in rectangles {
            out.push(g);
            let Some(scale) = metres_per_px(rgbd, &g, fx) else {
                continue;
            };
            let widest_px = (limits.widest_m - UNDER_WIDEST_M) / scale;
            if widest_px > g.opening_px + 0.5 {
                out.push(Grasp5 {
                    opening_px: widest_px,
                    ..g
                });
            }
        }
        Ok(out)
    }

    fn batch_size(&self) -> usize {
        self.inner.batch_size()
    }

    fn predict_batch(&self, images: &[Rgbd]) -> Result<Vec<Vec<Grasp5>>> {
        self.inner.predict_batch(images)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::camera::{Camera, Intrinsics};
    use crate::perception::rgbd::DepthImage;
    use crate::predict::Fixed;
    use image::RgbImage;
    use nalgebra::Isometry3;

    fn rect(x_px: f64, y_px: f64, angle_rad: f64, opening_px: f64) -> Grasp5 {
        Grasp5 {
            x_px,
            y_px,
            angle_rad,
            opening_px,
            plate_px: 10.0,
        }
    }

    /// A table 0.8 m from the camera with a block 0.1 m nearer over columns 140-179, fx 500 px.
    fn scene(camera: bool) -> Rgbd {
        let (w, h) = (320u32, 240u32);
        let mut depth = DepthImage::empty(w, h);
        for (i, d) in depth.as_mut_slice().iter_mut().enumerate() {
            let u = i as u32 % w;
            *d = if (140..180).contains(&u) { 0.7 } else { 0.8 };
        }
        let intrinsics = Intrinsics {
            fx: 500.0,
            fy: 500.0,
            cx: 160.0,
            cy: 120.0,
            width: w,
            height: h,
        };
        Rgbd {
            rgb: RgbImage::new(w, h),
            depth,
            depth_kind: DepthKind::CameraZ,
            camera: camera.then_some(Camera {
                intrinsics,
                world_from_camera: Isometry3::identity(),
            }),
        }
    }

    #[test]
    fn each_rectangle_is_followed_by_itself_opened_to_the_widest_at_its_nearest_depth() {
        let limits = GraspLimits {
            widest_m: 0.09,
            pad_width_m: 0.02,
            finger_thickness_m: 0.01,
            clearance_per_side_m: 0.005,
        };
        let on_block = rect(160.0, 120.0, 0.0, 30.0);
        // Closing along the rows at column 100: only the table under it.
        let on_table = rect(100.0, 120.0, -std::f64::consts::FRAC_PI_2, 20.0);
        let already_wide = rect(160.0, 60.0, 0.0, 70.0);
        let predictor = WidestToo::new(Box::new(Fixed(vec![on_block, on_table, already_wide])));
        let out = predictor.predict_for(&scene(true), &limits).unwrap();
        // 89 mm at 0.7 m / 500 px per m (the block is the nearest surface across the first) and
        // at 0.8 m / 500 for the second (the depths as the f32 image holds them); the third is already wider than 0.089 * 500 / 0.7 px.
        let widened = |g: Grasp5, depth_m: f64| Grasp5 {
            opening_px: 0.089 * 500.0 / depth_m,
            ..g
        };
        let expected = [
            on_block,
            widened(on_block, f64::from(0.7f32)),
            on_table,
            widened(on_table, f64::from(0.8f32)),
            already_wide,
        ];
        assert_eq!(out.len(), expected.len(), "{out:?}");
        for (got, want) in out.iter().zip(&expected) {
            assert!(
                (got.opening_px - want.opening_px).abs() < 1e-6,
                "{got:?} {want:?}"
            );
            assert_eq!(
                (got.x_px, got.y_px, got.angle_rad, got.plate_px),
                (want.x_px, want.y_px, want.angle_rad, want.plate_px)
            );
        }
        // No camera, or no limits (`predict`): the rectangles as proposed.
        assert_eq!(
            predictor.predict_for(&scene(false), &limits).unwrap(),
            vec![on_block, on_table, already_wide]
        );
        assert_eq!(predictor.predict(&scene(true)).unwrap().len(), 3);
        assert_eq!(predictor.fingerprint(), "fixed:widest-too");
        assert_eq!(predictor.name(), "fixed");
    }
}
