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
//! 3. **Opening.** The width plus `opening_margin_m` (1 cm each side), clamped to the gripper's
//!    range ([`OpeningRule::Clamp`], the default): a rectangle wider than the gripper opens is
//!    commanded at the widest opening, as a robot's controller clamps a command to its stroke, and
//!    the landing check at that opening decides whether the fingers come down clear. With
//!    [`OpeningRule::Exact`] (the rule before 2026-12-23, for users who want width accuracy
//!    itself to count) such a rectangle is rejected as `unreachable` before anything else; a
//!    narrower one than the narrowest opening opens to the narrowest under both.
//! 4. **The depth profile.** Every valid depth pixel within the gripper's footprint (its boxes at
//!    that opening, grown by `surround_m`) is back-projected into the grasp frame (along the
//!    closing direction, across it, height). The object's nearest surface is the 99th percentile
//!    height between the jaws (inner faces apart by the opening, across the pads' width): for a
//!    mug, its rim. The support under the jaws is the 2nd percentile height of the whole
//!    footprint (the table around the object), raised by 2.05 sigma, where sigma is the depth
//!    readings' noise estimated from the footprint's pixels themselves (the spread of each
//!    row's second differences, which a plane's own slope does not reach): the 2nd percentile
//!    of a surface read with noise sigma lies 2.05 sigma below it. A rendered, exact image has
//!    sigma ~0, and nothing changes.
//! 5. **Grasp height.** The fingertips go `insertion_fraction` x the finger length below the
//!    nearest surface, but no lower than `clearance_m` above the support (so a 2 mm card can be
//!    pinched at its edges). Hollow objects are grasped around their wall: the height comes from
//!    the rim, never from the cavity.
//! 6. **Landing check.** Each finger's box, and each palm box, at that height must be free: every
//!    depth point in its footprint (grown sideways by `footprint_margin_m`), lowered by
//!    sqrt(2 ln n) sigma for the box's n points (how far the highest of n noisy readings of one
//!    surface lies above it), stays below the box's
//!    lowest point by `clearance_m` where it is the support (within `clearance_m` of it) and by
//!    `object_clearance_m` elsewhere. When one is not free, the fingertips go up until all are, as
//!    long as at least `min_insertion_fraction` x the finger length of insertion remains below the
//!    nearest surface; otherwise the rectangle is rejected (`jaws_blocked`), naming the part and
//!    the surface it would land on.
//! 7. **What no opening can do** ([`OpeningRule::Clamp`]): a rectangle the landing check refuses
//!    is `unreachable` instead when the object between the jaws is wider than the widest opening
//!    less `footprint_margin_m` each side (the least gap the landing check accepts between a
//!    finger and a surface beside it), measured across the closing line at the highest grasp
//!    height the landing check allows (the least insertion below the nearest surface), and stays
//!    wider with the closing line turned about the grasp centre in 15 degree steps: then no
//!    opening, no height and no turn could have taken it, whatever the rectangle's width. A
//!    rectangle along a long object's length (a banana closed end to end) is `jaws_blocked`: a
//!    quarter turn takes it. The reason names the measured widths.
//!
//! **The object's width between the jaws** ([`OpeningFigures::object_width_m`]), measured for every
//! rectangle: the depth points within the pads' band across the closing line (out to the widest
//! opening each side of the centre) whose surface stands above the fingertips' height by more than
//! `clearance_m` (and three noise sigmas) are the object there, taken in 2 mm bins along the
//! closing line. The width runs from the outermost such bin between the jaws on one side to the
//! outermost on the other (so a mug's cavity between its walls is inside it), each extended
//! outward while the bins beyond stay occupied (gaps of up to three bins with no reading bridged;
//! a bin whose readings all lie lower ends it): what the fingers must close around at that
//! height. Nothing between the jaws stands that high: no width. Batch and bench reports set the predicted width against it, so width
//! quality stays visible when the clamped opening no longer decides the outcome.
//!
//! The tool frame's origin goes where the fingertips' target is (less the fingertips' own offset
//! from the tool origin, for a URDF whose tool link is not at the tips); +Z along the approach, +X
//! along the closing direction.

use super::footprint::{GraspPlane, Local, Profile, View, local_points, pad_band};
use super::geometry::{GripperGeometry, ToolBox};
use super::object_width::{ObjectWidth, narrowest_turned, object_width};
use super::pose::Pose7;
use super::projection::*;
use super::rect::Grasp5;
use crate::perception::camera::Camera;
use crate::perception::rgbd::{DepthKind, Rgbd};
use crate::util::error::{Error, Result};
use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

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

/// Projects `rect` to a gripper pose (see the module docs), or says why it cannot be executed.
/// Errors only for an image that cannot be projected at all (no camera, or depth that is not
/// camera-frame Z).
pub fn project(
    rect: &Grasp5,
    rgbd: &Rgbd,
    gripper: &GripperGeometry,
    config: &ProjectionConfig,
) -> Result<Projection> {
    let camera = projectable_camera(rgbd)?;
    let view = View {
        camera,
        depth: &rgbd.depth,
        approach: match config.approach {
            Approach::OpticalAxis => camera.optical_axis_world(),
            Approach::SupportNormal => -Vector3::z(),
        },
    };
    Ok(match project_steps(rect, &view, gripper, config) {
        Ok(grasp) => Projection::Grasp(grasp),
        Err(rejection) => Projection::Rejected(rejection),
    })
}

/// The image's camera, when the image can be projected from (it has one, and camera-frame Z
/// depth).
fn projectable_camera(rgbd: &Rgbd) -> Result<Camera> {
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
    Ok(camera)
}

/// Steps 2 to 7 of the module docs, then the pose.
fn project_steps(
    rect: &Grasp5,
    view: &View<'_>,
    gripper: &GripperGeometry,
    config: &ProjectionConfig,
) -> Step<ProjectedGrasp> {
    let plane = grasp_plane(rect, view)?;
    let opening = Opening::of(plane.width_m, gripper, config);
    let profile = depth_profile(view, &plane, gripper, opening.commanded_m, config);
    let width_at = |profile: &Profile, tip_m: f64| {
        object_width(
            view,
            &plane,
            gripper,
            profile,
            opening.commanded_m,
            tip_m,
            config.clearance_m,
        )
    };
    if opening.clamped && config.opening == OpeningRule::Exact {
        // Refused whatever the profile says, as the rule always did; the object's width (at the
        // default fingertip height) for the record only.
        let width = profile
            .as_ref()
            .ok()
            .and_then(|p| width_at(p, default_tip_m(p, gripper, config)));
        return Err(with_figures(
            opening.exact_unreachable(&plane, gripper, config),
            opening.figures(&plane, width),
        ));
    }
    let profile = profile?;
    let default_tip_m = default_tip_m(&profile, gripper, config);
    let boxes = gripper.boxes_at(opening.commanded_m);
    let (fingertip_m, raised) = match landing(&profile, gripper, &boxes, default_tip_m, config) {
        Ok(landed) => landed,
        Err(blocked) => {
            // The highest the landing check may raise the fingertips to: what the object's width
            // there says about every opening.
            let highest_m =
                profile.surface_m - config.min_insertion_fraction * gripper.finger_length_m();
            let width = width_at(&profile, highest_m);
            let limit_m = gripper.max_opening_m - 2.0 * config.footprint_margin_m;
            let narrowest_m = match width {
                Some(w) if config.opening == OpeningRule::Clamp && w.width_m > limit_m => {
                    narrowest_turned(
                        view,
                        &plane,
                        gripper,
                        &profile,
                        opening.commanded_m,
                        highest_m,
                        config.clearance_m,
                    )
                }
                _ => None,
            };
            let rejection = match (width, narrowest_m) {
                (Some(w), Some(n)) if n > limit_m => too_wide(&w, n, highest_m, gripper, config),
                _ => blocked,
            };
            return Err(with_figures(rejection, opening.figures(&plane, width)));
        }
    };
    let width = width_at(&profile, fingertip_m);
    let open_m = opening.commanded_m;
    Ok(ProjectedGrasp {
        pose: tool_pose(&plane, view.approach, gripper, fingertip_m, open_m),
        opening: opening.figures(&plane, width),
        surface_m: profile.surface_m,
        support_m: profile.support_m,
        fingertip_m,
        insertion_m: profile.surface_m - fingertip_m,
        raised,
    })
}

/// The tool frame's pose: its X the closing axis and Z the approach, placed so the fingertips
/// reach `fingertip_m` along the approach, the fingers `opening_m` apart.
fn tool_pose(
    plane: &GraspPlane,
    approach: Vector3<f64>,
    gripper: &GripperGeometry,
    fingertip_m: f64,
    opening_m: f64,
) -> Pose7 {
    let tips = plane.centre + approach * (plane.first_top_m - fingertip_m);
    let orientation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[plane.x_axis, plane.y_axis, approach]),
    ));
    Pose7::new(
        tips.coords - approach * gripper.tip_z_m(),
        orientation,
        opening_m,
    )
}

/// Step 5's fingertip height before the landing check: `insertion_fraction` finger lengths below
/// the nearest surface, no lower than `clearance_m` above the support.
fn default_tip_m(profile: &Profile, gripper: &GripperGeometry, config: &ProjectionConfig) -> f64 {
    (profile.surface_m - config.insertion_fraction * gripper.finger_length_m())
        .max(profile.support_m + config.clearance_m)
}

/// The `unreachable` rejection of [`OpeningRule::Clamp`]: the object is wider than any opening,
/// `narrowest_m` wide at its narrowest turn.
fn too_wide(
    width: &ObjectWidth,
    narrowest_m: f64,
    height_m: f64,
    gripper: &GripperGeometry,
    config: &ProjectionConfig,
) -> Rejection {
    rejected(
        RejectionKind::Unreachable,
        format!(
            "the object between the jaws is {}{:.3} m wide across the closing line at {height_m:.3} m (the highest the landing check allows), and no narrower than {narrowest_m:.3} m turned any way about the grasp centre: more than the gripper's widest opening ({:.3} m) less {:.3} m each side, so no opening can take it",
            if width.at_least { "at least " } else { "" },
            width.width_m,
            gripper.max_opening_m,
            config.footprint_margin_m,
        ),
    )
}

/// Step 2: the first top height from the pixels inside the image rectangle, and the rays through
/// the centre and the closing edges on the plane at that height.
fn grasp_plane(rect: &Grasp5, view: &View<'_>) -> Step<GraspPlane> {
    let (w, h) = view.size();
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
                && let Some(p) = view.point_at(x, y)
            {
                inside.push(view.height(&p));
            }
        }
    }
    let first_top_m = quantile(&mut inside, SURFACE_QUANTILE).ok_or_else(|| {
        rejected(
            RejectionKind::NoDepth,
            format!(
                "no depth reading inside the rectangle at ({:.1}, {:.1}) px",
                rect.x_px, rect.y_px
            ),
        )
    })?;
    let ends = [-1.0, 0.0, 1.0].map(|s| {
        on_plane(
            &view.camera,
            &view.approach,
            rect.x_px + s * half_open_px * dx,
            rect.y_px + s * half_open_px * dy,
            first_top_m,
        )
    });
    let [Some(e0), Some(centre), Some(e1)] = ends else {
        return Err(rejected(
            RejectionKind::NoDepth,
            "the rectangle's rays do not meet the grasp plane in front of the camera".into(),
        ));
    };
    let span = e1 - e0;
    let span = span - view.approach * span.dot(&view.approach);
    let x_axis = span.try_normalize(1e-9).ok_or_else(|| {
        rejected(
            RejectionKind::NoDepth,
            "the closing direction is parallel to the approach".into(),
        )
    })?;
    Ok(GraspPlane {
        centre,
        x_axis,
        y_axis: view.approach.cross(&x_axis),
        first_top_m,
        width_m: span.norm() * rect.opening_px.max(0.0) / (2.0 * half_open_px),
    })
}

/// Step 3: the opening a rectangle `width_m` wide asks for, and what is commanded.
#[derive(Debug, Clone, Copy)]
struct Opening {
    /// Its width plus the margin, m.
    needed_m: f64,
    /// That within the gripper's range, m.
    commanded_m: f64,
    /// Whether `needed_m` is past the widest opening.
    clamped: bool,
}

impl Opening {
    fn of(width_m: f64, gripper: &GripperGeometry, config: &ProjectionConfig) -> Self {
        let needed_m = width_m + config.opening_margin_m;
        let clamped = needed_m > gripper.max_opening_m + 1e-9;
        Self {
            needed_m,
            commanded_m: if clamped {
                gripper.max_opening_m
            } else {
                needed_m.max(gripper.min_opening_m)
            },
            clamped,
        }
    }

    fn figures(&self, plane: &GraspPlane, width: Option<ObjectWidth>) -> OpeningFigures {
        OpeningFigures {
            predicted_width_m: plane.width_m,
            commanded_opening_m: self.commanded_m,
            opening_clamped: self.clamped,
            object_width_m: width.map(|w| w.width_m),
            object_width_at_least: width.is_some_and(|w| w.at_least),
        }
    }

    /// [`OpeningRule::Exact`]'s rejection of a rectangle wider than the gripper opens.
    fn exact_unreachable(
        &self,
        plane: &GraspPlane,
        gripper: &GripperGeometry,
        config: &ProjectionConfig,
    ) -> Rejection {
        rejected(
            RejectionKind::Unreachable,
            format!(
                "the rectangle is {:.3} m wide; with the {:.3} m margin the grasp needs {:.3} m, more than the gripper's widest opening ({:.3} m)",
                plane.width_m, config.opening_margin_m, self.needed_m, gripper.max_opening_m
            ),
        )
    }
}

/// Step 4: the depth points in the gripper's footprint (its boxes grown by `surround_m`), the
/// nearest surface between the jaws and the support.
fn depth_profile(
    view: &View<'_>,
    plane: &GraspPlane,
    gripper: &GripperGeometry,
    opening_m: f64,
    config: &ProjectionConfig,
) -> Step<Profile> {
    let boxes = gripper.boxes_at(opening_m);
    let reach = |axis: usize| {
        boxes
            .iter()
            .map(|(_, b)| b.min_m[axis].abs().max(b.max_m[axis].abs()))
            .fold(0.0, f64::max)
            + config.surround_m
    };
    let (reach_u, reach_v) = (reach(0), reach(1));
    let (pixels, points) = local_points(view, plane, reach_u, (-reach_v, reach_v));
    let pad_v = pad_band(gripper);
    let mut between: Vec<f64> = points
        .iter()
        .filter(|p| p.u.abs() <= opening_m / 2.0 && p.v >= pad_v.0 && p.v <= pad_v.1)
        .map(|p| p.h)
        .collect();
    let surface_m = quantile(&mut between, SURFACE_QUANTILE).ok_or_else(|| {
        rejected(
            RejectionKind::NoDepth,
            "no depth reading between the jaws".into(),
        )
    })?;
    let noise_m = crate::perception::depth_noise::reading_noise_m(view.depth, pixels);
    let mut all: Vec<f64> = points.iter().map(|p| p.h).collect();
    let support_m = quantile(&mut all, SUPPORT_QUANTILE)
        .map_or(surface_m, |q| q + SUPPORT_QUANTILE_SIGMAS * noise_m);
    Ok(Profile {
        points,
        surface_m,
        support_m,
        noise_m,
    })
}

/// Step 6: the fingertip height (the default, or raised until every box is clear) and whether it
/// was raised; `jaws_blocked` when clearing needs less than the least insertion.
fn landing(
    profile: &Profile,
    gripper: &GripperGeometry,
    boxes: &[(String, ToolBox)],
    default_tip_m: f64,
    config: &ProjectionConfig,
) -> Step<(f64, bool)> {
    let tip_z = gripper.tip_z_m();
    let grow = config.footprint_margin_m;
    // The lowest fingertip height at which every box is clear, the box that sets it and the
    // point it would land on.
    let mut needed: Option<(f64, &str, Point3<f64>)> = None;
    for (name, b) in boxes {
        // The box's lowest point (largest tool Z) is this far above the fingertips.
        let above_tips = tip_z - b.max_m[2];
        let under: Vec<&Local> = profile
            .points
            .iter()
            .filter(|p| {
                p.u >= b.min_m[0] - grow
                    && p.u <= b.max_m[0] + grow
                    && p.v >= b.min_m[1] - grow
                    && p.v <= b.max_m[1] + grow
            })
            .collect();
        // The highest of n readings of one surface lies about sqrt(2 ln n) sigma above it.
        let n = under.len().max(2) as f64;
        let lowered_m = profile.noise_m * (2.0 * n.ln()).sqrt();
        for p in under {
            let h = p.h - lowered_m;
            let gap = if h <= profile.support_m + config.clearance_m {
                config.clearance_m
            } else {
                config.object_clearance_m
            };
            let tip = h + gap - above_tips;
            if needed.is_none_or(|(t, _, _)| tip > t) {
                needed = Some((tip, name.as_str(), p.world));
            }
        }
    }
    match needed {
        // A tenth of a millimetre of slack: depth is f32, so a flat table's points scatter by
        // micrometres about its height.
        Some((tip, _, _)) if tip <= default_tip_m + 1e-4 => Ok((default_tip_m, false)),
        None => Ok((default_tip_m, false)),
        Some((tip, name, at)) => {
            let surface_m = profile.surface_m;
            let least = config.min_insertion_fraction * gripper.finger_length_m();
            if surface_m - tip + 1e-12 >= least {
                return Ok((tip, true));
            }
            let part = if name == "palm" {
                "the palm".to_string()
            } else {
                format!("finger `{name}`")
            };
            Err(rejected(
                RejectionKind::JawsBlocked,
                format!(
                    "{part} would land on a surface at ({:.3}, {:.3}, {:.3}) m: clearing it puts the fingertips at {tip:.3} m, {:.3} m below the nearest surface between the jaws ({surface_m:.3} m), less than the least insertion ({least:.3} m)",
                    at.x,
                    at.y,
                    at.z,
                    surface_m - tip
                ),
            ))
        }
    }
}
