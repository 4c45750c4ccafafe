//! From a 5-D image rectangle to a 7-D gripper pose, with the depth image and the camera.
//!
//! 1. **Depth.** The median of the valid depths inside the central part of the rectangle (the
//!    middle `window_frac` of its opening and of its plate size), not one pixel: holes and a stray
//!    pixel do not move it, and, unlike a low percentile, it is unbiased on a tilted surface (the
//!    window is symmetric about the centre pixel, so a plane's depths straddle the centre's).
//! 2. **Position.** The centre pixel back-projected at that depth (camera frame, then world with
//!    `world_from_camera`), then moved `grasp_depth_m` further along the approach, so the
//!    fingertips end below the surface seen.
//! 3. **Orientation.** Tool +Z (approach) along the camera's optical axis, or, with
//!    `Approach::SupportNormal`, straight down (world -Z); tool +X (closing) along the rectangle's
//!    closing direction as the camera sees it, made perpendicular to the approach.
//! 4. **Opening.** opening_px x depth / fx plus `opening_margin_m`, clamped to the gripper's range.

use super::pose::Pose7;
use super::rect::Grasp5;
use crate::error::{Error, Result};
use crate::rgbd::{DepthKind, Rgbd};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Which way the gripper approaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Approach {
    /// Along the camera's optical axis (default).
    #[default]
    OpticalAxis,
    /// Straight down, along the support plane's normal (world -Z).
    SupportNormal,
}

/// Settings of the projection; every default is on its field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionConfig {
    /// The central fraction of the rectangle's opening and plate size whose depths count
    /// (default 0.5).
    pub window_frac: f64,
    /// How far past the surface seen the tool-frame origin (the fingertips) goes, m (default 0.02).
    pub grasp_depth_m: f64,
    /// Added to the opening seen in the image, m (default 0.02: 1 cm of clearance per side).
    pub opening_margin_m: f64,
    /// The approach direction (default along the optical axis).
    pub approach: Approach,
}

impl Default for ProjectionConfig {
    fn default() -> Self {
        Self {
            window_frac: 0.5,
            grasp_depth_m: 0.02,
            opening_margin_m: 0.02,
            approach: Approach::OpticalAxis,
        }
    }
}

/// The median depth inside the central window of `rect` (see the module docs).
pub fn robust_depth_m(rect: &Grasp5, rgbd: &Rgbd, window_frac: f64) -> Option<f64> {
    let (sin, cos) = rect.angle_rad.sin_cos();
    let (close_x, close_y) = (cos, -sin);
    let half_open = (rect.opening_px * window_frac / 2.0).max(1.0);
    let half_plate = (rect.plate_px * window_frac / 2.0).max(1.0);
    let reach = half_open.hypot(half_plate).ceil() as i64;
    let (cx, cy) = (rect.x_px.round() as i64, rect.y_px.round() as i64);
    let mut depths = Vec::new();
    for y in cy - reach..=cy + reach {
        for x in cx - reach..=cx + reach {
            if x < 0 || y < 0 || x >= i64::from(rgbd.width()) || y >= i64::from(rgbd.height()) {
                continue;
            }
            let (dx, dy) = (x as f64 - rect.x_px, y as f64 - rect.y_px);
            let along = dx * close_x + dy * close_y;
            let across = -dx * close_y + dy * close_x;
            let d = f64::from(rgbd.depth.get(x as u32, y as u32));
            if along.abs() <= half_open && across.abs() <= half_plate && d.is_finite() && d > 0.0 {
                depths.push(d);
            }
        }
    }
    if depths.is_empty() {
        return None;
    }
    let mid = depths.len() / 2;
    Some(*depths.select_nth_unstable_by(mid, f64::total_cmp).1)
}

/// Projects `rect` to a gripper pose (see the module docs); `opening_range_m` is the gripper's
/// (narrowest, widest) opening.
pub fn project(
    rect: &Grasp5,
    rgbd: &Rgbd,
    config: &ProjectionConfig,
    opening_range_m: (f64, f64),
) -> Result<Pose7> {
    let camera = rgbd.camera.ok_or_else(|| {
        Error::invalid(
            "rgbd",
            "projecting a grasp needs the camera (intrinsics and pose); this image has none",
        )
    })?;
    if rgbd.depth_kind != DepthKind::CameraZ {
        return Err(Error::invalid(
            "rgbd",
            "projecting a grasp needs camera-frame Z depth (Cornell's range from the robot base cannot be back-projected)",
        ));
    }
    let depth = robust_depth_m(rect, rgbd, config.window_frac).ok_or_else(|| {
        Error::invalid(
            "grasp",
            format!(
                "no depth reading inside the rectangle at ({:.1}, {:.1}) px",
                rect.x_px, rect.y_px
            ),
        )
    })?;
    let k = &camera.intrinsics;
    let surface = camera.back_project_world(rect.x_px, rect.y_px, depth);
    let rotation = camera.world_from_camera.rotation;
    let (sin, cos) = rect.angle_rad.sin_cos();
    // The closing direction in the camera frame: image x right = camera x, image y down = camera y.
    let closing_world = rotation * Vector3::new(cos, -sin, 0.0);
    let approach = match config.approach {
        Approach::OpticalAxis => camera.optical_axis_world(),
        Approach::SupportNormal => -Vector3::z(),
    };
    let x = (closing_world - approach * closing_world.dot(&approach))
        .try_normalize(1e-9)
        .ok_or_else(|| {
            Error::invalid("grasp", "the closing direction is parallel to the approach")
        })?;
    let y = approach.cross(&x);
    let orientation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[x, y, approach]),
    ));
    let opening_m = (rect.opening_px * depth / k.fx + config.opening_margin_m)
        .clamp(opening_range_m.0, opening_range_m.1);
    Ok(Pose7::new(
        surface.coords + approach * config.grasp_depth_m,
        orientation,
        opening_m,
    ))
}
