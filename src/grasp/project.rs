//! From a 5-D image rectangle to a 7-D gripper pose, with the depth image, the camera and the
//! gripper's geometry; or a reason why the rectangle cannot be executed. Every rule and default is
//! here (the fields of [`ProjectionConfig`] carry the numbers).
//!
//! Heights are measured along the approach, upwards: `h(P) = -approach . P` (with the default
//! straight-down approach, the world Z of P). The steps:
//!
//! 1. **Approach.** Straight down along the support normal (world -Z, which a robot knows; the
//!    default), or along the camera's optical axis.
//! 2. **The grasp plane.** The valid depth pixels inside the image rectangle, back-projected, give
//!    a first top height (their 99th percentile). The rays through the rectangle's centre and its
//!    two closing edges meet the plane at that height, perpendicular to the approach: the
//!    centre, the closing direction (made perpendicular to the approach) and the rectangle's
//!    width in metres, all measured where the fingers will act.
//! 3. **Opening.** The width plus `opening_margin_m` (1 cm each side). A rectangle that needs more
//!    than the gripper's widest opening is rejected as `unreachable`, never clamped; a narrower
//!    one than its narrowest opens to the narrowest.
//! 4. **The depth profile.** Every valid depth pixel within the gripper's footprint (its boxes at
//!    that opening, grown by `surround_m`) is back-projected into the grasp frame (along the
//!    closing direction, across it, height). The object's nearest surface is the 99th percentile
//!    height between the jaws (inner faces apart by the opening, across the pads' width): for a
//!    mug, its rim. The support under the jaws is the 2nd percentile height of the whole
//!    footprint (the table around the object).
//! 5. **Grasp height.** The fingertips go `insertion_fraction` x the finger length below the
//!    nearest surface, but no lower than `clearance_m` above the support (so a 2 mm card can be
//!    pinched at its edges). Hollow objects are grasped around their wall: the height comes from
//!    the rim, never from the cavity.
//! 6. **Landing check.** Each finger's box, and each palm box, at that height must be free: every
//!    depth point in its footprint (grown sideways by `footprint_margin_m`) stays below the box's
//!    lowest point by `clearance_m` where it is the support (within `clearance_m` of it) and by
//!    `object_clearance_m` elsewhere. When one is not free, the fingertips go up until all are, as
//!    long as at least `min_insertion_fraction` x the finger length of insertion remains below the
//!    nearest surface; otherwise the rectangle is rejected (`jaws_blocked`), naming the part and
//!    the surface it would land on.
//!
//! The tool frame's origin goes where the fingertips' target is (less the fingertips' own offset
//! from the tool origin, for a URDF whose tool link is not at the tips); +Z along the approach, +X
//! along the closing direction.

use super::geometry::GripperGeometry;
use super::pose::Pose7;
use super::rect::Grasp5;
use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::rgbd::{DepthKind, Rgbd};
use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Which way the gripper approaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Approach {
    /// Straight down, along the support plane's normal (world -Z); the default.
    #[default]
    SupportNormal,
    /// Along the camera's optical axis.
    OpticalAxis,
}

impl Approach {
    /// The name used on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Approach::SupportNormal => "support-normal",
            Approach::OpticalAxis => "optical-axis",
        }
    }
}

/// Settings of the projection; every default is on its field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProjectionConfig {
    /// The approach direction (default straight down, along the support normal).
    pub approach: Approach,
    /// How far the fingertips go below the object's nearest surface, as a fraction of the finger
    /// length (default 0.7).
    pub insertion_fraction: f64,
    /// The least insertion the landing check may leave when it raises the fingertips, as a fraction
    /// of the finger length (default 0.3).
    pub min_insertion_fraction: f64,
    /// The least gap between the fingertips and the support surface, m (default 0.001); depth
    /// points within this of the support are the support.
    pub clearance_m: f64,
    /// The least gap between any part of the gripper and a surface under it other than the
    /// support (an object's top, a neighbour), m (default 0.005: the physics shapes of meshes are
    /// convex decompositions, whose surfaces can stand a few millimetres proud of the rendered
    /// mesh).
    pub object_clearance_m: f64,
    /// How far each finger's and palm box's footprint is grown sideways for the landing check, m
    /// (default 0.002).
    pub footprint_margin_m: f64,
    /// Added to the rectangle's width, m (default 0.02: 1 cm of clearance per side).
    pub opening_margin_m: f64,
    /// How far beyond the gripper's footprint the depth is read to find the support, m
    /// (default 0.03).
    pub surround_m: f64,
}

impl Default for ProjectionConfig {
    fn default() -> Self {
        Self {
            approach: Approach::SupportNormal,
            insertion_fraction: 0.7,
            min_insertion_fraction: 0.3,
            clearance_m: 0.001,
            object_clearance_m: 0.005,
            footprint_margin_m: 0.002,
            opening_margin_m: 0.02,
            surround_m: 0.03,
        }
    }
}

/// The quantile of the heights between the jaws taken as the object's nearest surface.
pub const SURFACE_QUANTILE: f64 = 0.99;
/// The quantile of the heights around the grasp taken as the support surface.
pub const SUPPORT_QUANTILE: f64 = 0.02;

/// Why a rectangle was not turned into a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectionKind {
    /// It needs a wider opening than the gripper has.
    Unreachable,
    /// A finger or the palm would land on something, even at the least insertion.
    JawsBlocked,
    /// No depth reading where the grasp would be.
    NoDepth,
}

impl RejectionKind {
    /// The snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            RejectionKind::Unreachable => "unreachable",
            RejectionKind::JawsBlocked => "jaws_blocked",
            RejectionKind::NoDepth => "no_depth",
        }
    }
}

/// A rectangle the projection refused, and why in words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rejection {
    /// The kind of reason.
    pub kind: RejectionKind,
    /// The reason, with the numbers.
    pub reason: String,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.kind.as_str(), self.reason)
    }
}

/// A projected grasp and the heights it was made from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProjectedGrasp {
    /// The tool frame's pose and the opening.
    pub pose: Pose7,
    /// The rectangle's width where the fingers act, m (the opening less the margin).
    pub width_m: f64,
    /// Height of the object's nearest surface between the jaws, m (world Z when approaching
    /// straight down).
    pub surface_m: f64,
    /// Height of the support around the grasp, m.
    pub support_m: f64,
    /// Height of the fingertips' target, m.
    pub fingertip_m: f64,
    /// `surface_m - fingertip_m`, m.
    pub insertion_m: f64,
    /// True when the landing check raised the fingertips above the default insertion.
    pub raised: bool,
}

/// What became of a rectangle.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    /// A pose to try.
    Grasp(ProjectedGrasp),
    /// Refused, with the reason.
    Rejected(Rejection),
}

impl Projection {
    /// The pose, when there is one.
    pub fn pose(&self) -> Option<Pose7> {
        match self {
            Projection::Grasp(g) => Some(g.pose),
            Projection::Rejected(_) => None,
        }
    }
}

fn reject(kind: RejectionKind, reason: String) -> Result<Projection> {
    Ok(Projection::Rejected(Rejection { kind, reason }))
}

/// The value at quantile `q` in [0, 1] of `values` (nearest rank); `None` when empty.
fn quantile(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let rank = ((values.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    Some(*values.select_nth_unstable_by(rank, f64::total_cmp).1)
}

/// Where the ray through pixel (u, v) meets the plane `height(P) = h`, if in front of the camera.
fn on_plane(
    camera: &Camera,
    approach: &Vector3<f64>,
    u: f64,
    v: f64,
    h: f64,
) -> Option<Point3<f64>> {
    let origin = Point3::from(camera.world_from_camera.translation.vector);
    let ray = camera.back_project_world(u, v, 1.0) - origin;
    let along = approach.dot(&ray);
    if along.abs() < 1e-12 {
        return None;
    }
    let t = (-h - approach.dot(&origin.coords)) / along;
    (t > 0.0).then(|| origin + ray * t)
}

/// A depth point in the grasp frame.
#[derive(Debug, Clone, Copy)]
struct Local {
    /// Along the closing direction from the centre, m.
    u: f64,
    /// Across it (tool Y), m.
    v: f64,
    /// Height, m.
    h: f64,
    /// The world point.
    world: Point3<f64>,
}

/// Projects `rect` to a gripper pose (see the module docs), or says why it cannot be executed.
/// Errors only for an image that cannot be projected at all (no camera, or depth that is not
/// camera-frame Z).
pub fn project(
    rect: &Grasp5,
    rgbd: &Rgbd,
    gripper: &GripperGeometry,
    config: &ProjectionConfig,
) -> Result<Projection> {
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
    let approach = match config.approach {
        Approach::OpticalAxis => camera.optical_axis_world(),
        Approach::SupportNormal => -Vector3::z(),
    };
    let height = |p: &Point3<f64>| -approach.dot(&p.coords);
    let depth = &rgbd.depth;
    let (w, h) = (i64::from(depth.width()), i64::from(depth.height()));
    let point_at = |x: i64, y: i64| -> Option<Point3<f64>> {
        let d = f64::from(depth.get(x as u32, y as u32));
        (d.is_finite() && d > 0.0).then(|| camera.back_project_world(x as f64, y as f64, d))
    };
    // 2. The first top height from the pixels inside the image rectangle.
    let (sin, cos) = rect.angle_rad.sin_cos();
    let (dx, dy) = (cos, -sin);
    let half_open_px = (rect.opening_px / 2.0).max(1.0);
    let half_plate_px = (rect.plate_px / 2.0).max(1.0);
    let reach = half_open_px.hypot(half_plate_px).ceil() as i64;
    let (cx, cy) = (rect.x_px.round() as i64, rect.y_px.round() as i64);
    let mut inside = Vec::new();
    for y in (cy - reach).max(0)..=(cy + reach).min(h - 1) {
        for x in (cx - reach).max(0)..=(cx + reach).min(w - 1) {
            let (ox, oy) = (x as f64 - rect.x_px, y as f64 - rect.y_px);
            let along = ox * dx + oy * dy;
            let across = -ox * dy + oy * dx;
            if along.abs() <= half_open_px
                && across.abs() <= half_plate_px
                && let Some(p) = point_at(x, y)
            {
                inside.push(height(&p));
            }
        }
    }
    let Some(first_top) = quantile(&mut inside, SURFACE_QUANTILE) else {
        return reject(
            RejectionKind::NoDepth,
            format!(
                "no depth reading inside the rectangle at ({:.1}, {:.1}) px",
                rect.x_px, rect.y_px
            ),
        );
    };
    let ends = [-1.0, 0.0, 1.0].map(|s| {
        on_plane(
            &camera,
            &approach,
            rect.x_px + s * half_open_px * dx,
            rect.y_px + s * half_open_px * dy,
            first_top,
        )
    });
    let [Some(e0), Some(centre), Some(e1)] = ends else {
        return reject(
            RejectionKind::NoDepth,
            "the rectangle's rays do not meet the grasp plane in front of the camera".into(),
        );
    };
    let span = e1 - e0;
    let span = span - approach * span.dot(&approach);
    let Some(x_axis) = span.try_normalize(1e-9) else {
        return reject(
            RejectionKind::NoDepth,
            "the closing direction is parallel to the approach".into(),
        );
    };
    let y_axis = approach.cross(&x_axis);
    // 3. Opening.
    let width_m = span.norm() * rect.opening_px.max(0.0) / (2.0 * half_open_px);
    let needed_m = width_m + config.opening_margin_m;
    if needed_m > gripper.max_opening_m + 1e-9 {
        return reject(
            RejectionKind::Unreachable,
            format!(
                "the rectangle is {width_m:.3} m wide; with the {:.3} m margin the grasp needs {needed_m:.3} m, more than the gripper's widest opening ({:.3} m)",
                config.opening_margin_m, gripper.max_opening_m
            ),
        );
    }
    let opening_m = needed_m.max(gripper.min_opening_m);
    // 4. The depth profile in the gripper's footprint.
    let boxes = gripper.boxes_at(opening_m);
    let reach_u = boxes
        .iter()
        .map(|(_, b)| b.min_m[0].abs().max(b.max_m[0].abs()))
        .fold(0.0, f64::max)
        + config.surround_m;
    let reach_v = boxes
        .iter()
        .map(|(_, b)| b.min_m[1].abs().max(b.max_m[1].abs()))
        .fold(0.0, f64::max)
        + config.surround_m;
    // The footprint's corners from 0.5 m below to 0.3 m above the grasp plane.
    let mut corners = Vec::new();
    for su in [-1.0, 1.0] {
        for sv in [-1.0, 1.0] {
            for dh in [-0.5, 0.3] {
                corners
                    .push(centre + x_axis * su * reach_u + y_axis * sv * reach_v - approach * dh);
            }
        }
    }
    let points = footprint_points(&camera, (w, h), &point_at, &corners, |p| {
        let r = p - centre;
        let local = Local {
            u: r.dot(&x_axis),
            v: r.dot(&y_axis),
            h: height(&p),
            world: p,
        };
        (local.u.abs() <= reach_u && local.v.abs() <= reach_v).then_some(local)
    });
    let pad_v = (
        gripper.fingers[0].y_m.0.max(gripper.fingers[1].y_m.0),
        gripper.fingers[0].y_m.1.min(gripper.fingers[1].y_m.1),
    );
    let mut between: Vec<f64> = points
        .iter()
        .filter(|p| p.u.abs() <= opening_m / 2.0 && p.v >= pad_v.0 && p.v <= pad_v.1)
        .map(|p| p.h)
        .collect();
    let Some(surface_m) = quantile(&mut between, SURFACE_QUANTILE) else {
        return reject(
            RejectionKind::NoDepth,
            "no depth reading between the jaws".into(),
        );
    };
    let mut all: Vec<f64> = points.iter().map(|p| p.h).collect();
    let support_m = quantile(&mut all, SUPPORT_QUANTILE).unwrap_or(surface_m);
    // 5. Grasp height.
    let length_m = gripper.finger_length_m();
    let default_tip =
        (surface_m - config.insertion_fraction * length_m).max(support_m + config.clearance_m);
    // 6. Landing check: the lowest fingertip height at which every box is clear.
    let tip_z = gripper.tip_z_m();
    let mut needed: Option<(f64, &str, Point3<f64>)> = None;
    let grow = config.footprint_margin_m;
    for (name, b) in &boxes {
        // The box's lowest point (largest tool Z) is this far above the fingertips.
        let above_tips = tip_z - b.max_m[2];
        for p in &points {
            if p.u >= b.min_m[0] - grow
                && p.u <= b.max_m[0] + grow
                && p.v >= b.min_m[1] - grow
                && p.v <= b.max_m[1] + grow
            {
                let gap = if p.h <= support_m + config.clearance_m {
                    config.clearance_m
                } else {
                    config.object_clearance_m
                };
                let tip = p.h + gap - above_tips;
                if needed.is_none_or(|(t, _, _)| tip > t) {
                    needed = Some((tip, name.as_str(), p.world));
                }
            }
        }
    }
    let (fingertip_m, raised) = match needed {
        // A tenth of a millimetre of slack: depth is f32, so a flat table's points scatter by
        // micrometres about its height.
        Some((tip, _, _)) if tip <= default_tip + 1e-4 => (default_tip, false),
        None => (default_tip, false),
        Some((tip, name, at)) => {
            let least = config.min_insertion_fraction * length_m;
            if surface_m - tip + 1e-12 >= least {
                (tip, true)
            } else {
                let part = if name == "palm" {
                    "the palm".to_string()
                } else {
                    format!("finger `{name}`")
                };
                return reject(
                    RejectionKind::JawsBlocked,
                    format!(
                        "{part} would land on a surface at ({:.3}, {:.3}, {:.3}) m: clearing it puts the fingertips at {tip:.3} m, {:.3} m below the nearest surface between the jaws ({surface_m:.3} m), less than the least insertion ({least:.3} m)",
                        at.x,
                        at.y,
                        at.z,
                        surface_m - tip
                    ),
                );
            }
        }
    };
    let tips = centre + approach * (first_top - fingertip_m);
    let orientation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[x_axis, y_axis, approach]),
    ));
    Ok(Projection::Grasp(ProjectedGrasp {
        pose: Pose7::new(tips.coords - approach * tip_z, orientation, opening_m),
        width_m,
        surface_m,
        support_m,
        fingertip_m,
        insertion_m: surface_m - fingertip_m,
        raised,
    }))
}

/// The depth points `keep` accepts, read from the part of the image where the footprint
/// (`corners`, world points) can appear: the bounding box of the corners' pixels (the whole image
/// when one is behind the camera).
fn footprint_points(
    camera: &Camera,
    (w, h): (i64, i64),
    point_at: &dyn Fn(i64, i64) -> Option<Point3<f64>>,
    corners: &[Point3<f64>],
    keep: impl Fn(Point3<f64>) -> Option<Local>,
) -> Vec<Local> {
    let mut bounds = Some((
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ));
    for c in corners {
        match (bounds, camera.project_world(c)) {
            (Some((x0, y0, x1, y1)), Some((u, v))) if u.is_finite() && v.is_finite() => {
                bounds = Some((x0.min(u), y0.min(v), x1.max(u), y1.max(v)));
            }
            _ => bounds = None,
        }
    }
    let (x0, y0, x1, y1) = match bounds {
        Some((x0, y0, x1, y1)) => (
            (x0.floor() as i64).clamp(0, w - 1),
            (y0.floor() as i64).clamp(0, h - 1),
            (x1.ceil() as i64).clamp(0, w - 1),
            (y1.ceil() as i64).clamp(0, h - 1),
        ),
        None => (0, 0, w - 1, h - 1),
    };
    let mut out = Vec::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            if let Some(p) = point_at(x, y)
                && let Some(l) = keep(p)
            {
                out.push(l);
            }
        }
    }
    out
}
