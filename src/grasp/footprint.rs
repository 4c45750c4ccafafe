//! The depth points in a gripper's footprint, in the grasp frame: the image being projected from
//! ([`View`]), the grasp plane's frame ([`GraspPlane`]), and the points within the pads' band
//! along the closing line ([`local_points`]), which the projection's landing check
//! ([`super::project`]) and the object's width between the jaws ([`super::object_width`]) both read.

use super::geometry::GripperGeometry;
use crate::perception::camera::Camera;
use nalgebra::{Point3, Vector3};

/// A depth point in the grasp frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Local {
    /// Along the closing direction from the centre, m.
    pub(super) u: f64,
    /// Across it (tool Y), m.
    pub(super) v: f64,
    /// Height, m.
    pub(super) h: f64,
    /// The world point.
    pub(super) world: Point3<f64>,
}

/// The image being projected from: its camera, its depth and the approach direction.
pub(super) struct View<'a> {
    pub(super) camera: Camera,
    pub(super) depth: &'a crate::perception::rgbd::DepthImage,
    pub(super) approach: Vector3<f64>,
}

impl View<'_> {
    /// Height of `p` along the approach, upwards.
    pub(super) fn height(&self, p: &Point3<f64>) -> f64 {
        -self.approach.dot(&p.coords)
    }

    /// The image size, pixels.
    pub(super) fn size(&self) -> (i64, i64) {
        (
            i64::from(self.depth.width()),
            i64::from(self.depth.height()),
        )
    }

    /// The world point pixel (x, y) sees; `None` without a valid depth reading.
    pub(super) fn point_at(&self, x: i64, y: i64) -> Option<Point3<f64>> {
        let d = f64::from(self.depth.get(x as u32, y as u32));
        (d.is_finite() && d > 0.0).then(|| self.camera.back_project_world(x as f64, y as f64, d))
    }
}

/// The grasp plane's frame: where the rectangle's centre and closing direction meet it.
#[derive(Debug, Clone, Copy)]
pub(super) struct GraspPlane {
    /// The rectangle's centre on the plane, world.
    pub(super) centre: Point3<f64>,
    /// The closing direction (tool +X), perpendicular to the approach.
    pub(super) x_axis: Vector3<f64>,
    /// Across the closing direction (tool +Y).
    pub(super) y_axis: Vector3<f64>,
    /// The first top height the plane is at, m.
    pub(super) first_top_m: f64,
    /// The rectangle's width on the plane, m.
    pub(super) width_m: f64,
}

/// The depth profile in the gripper's footprint.
pub(super) struct Profile {
    pub(super) points: Vec<Local>,
    /// The object's nearest surface between the jaws, m.
    pub(super) surface_m: f64,
    /// The support around the grasp, m.
    pub(super) support_m: f64,
    /// The depth readings' noise in the footprint, one sigma, m
    /// ([`crate::perception::depth_noise::reading_noise_m`]).
    pub(super) noise_m: f64,
}

/// The pads' common band across the closing line (tool Y), m.
pub(super) fn pad_band(gripper: &GripperGeometry) -> (f64, f64) {
    (
        gripper.fingers[0].y_m.0.max(gripper.fingers[1].y_m.0),
        gripper.fingers[0].y_m.1.min(gripper.fingers[1].y_m.1),
    )
}

/// The depth points within `reach_u` of the centre along the closing direction and within
/// `v_range` across it, in the grasp frame, and the pixel box they were read from.
pub(super) fn local_points(
    view: &View<'_>,
    plane: &GraspPlane,
    reach_u: f64,
    v_range: (f64, f64),
) -> ((i64, i64, i64, i64), Vec<Local>) {
    // The region's corners from 0.5 m below to 0.3 m above the grasp plane.
    let mut corners = Vec::new();
    for su in [-1.0, 1.0] {
        for v in [v_range.0, v_range.1] {
            for dh in [-0.5, 0.3] {
                corners.push(
                    plane.centre + plane.x_axis * su * reach_u + plane.y_axis * v
                        - view.approach * dh,
                );
            }
        }
    }
    let pixels = footprint_pixels(view, &corners);
    let points = footprint_points(view, pixels, |p| {
        let r = p - plane.centre;
        let local = Local {
            u: r.dot(&plane.x_axis),
            v: r.dot(&plane.y_axis),
            h: view.height(&p),
            world: p,
        };
        (local.u.abs() <= reach_u && local.v >= v_range.0 && local.v <= v_range.1).then_some(local)
    });
    (pixels, points)
}

/// The pixel box where the footprint (`corners`, world points) can appear: the bounding box of
/// the corners' pixels (the whole image when one is behind the camera), inclusive.
fn footprint_pixels(view: &View<'_>, corners: &[Point3<f64>]) -> (i64, i64, i64, i64) {
    let (w, h) = view.size();
    let mut bounds = Some((
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ));
    for c in corners {
        match (bounds, view.camera.project_world(c)) {
            (Some((x0, y0, x1, y1)), Some((u, v))) if u.is_finite() && v.is_finite() => {
                bounds = Some((x0.min(u), y0.min(v), x1.max(u), y1.max(v)));
            }
            _ => bounds = None,
        }
    }
    match bounds {
        Some((x0, y0, x1, y1)) => (
            (x0.floor() as i64).clamp(0, w - 1),
            (y0.floor() as i64).clamp(0, h - 1),
            (x1.ceil() as i64).clamp(0, w - 1),
            (y1.ceil() as i64).clamp(0, h - 1),
        ),
        None => (0, 0, w - 1, h - 1),
    }
}

/// The depth points `keep` accepts, read from the pixel box (inclusive) where the footprint can
/// appear ([`footprint_pixels`]).
fn footprint_points(
    view: &View<'_>,
    (x0, y0, x1, y1): (i64, i64, i64, i64),
    keep: impl Fn(Point3<f64>) -> Option<Local>,
) -> Vec<Local> {
    let mut out = Vec::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            if let Some(p) = view.point_at(x, y)
                && let Some(l) = keep(p)
            {
                out.push(l);
            }
        }
    }
    out
}
