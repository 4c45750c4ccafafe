//! The tool frame when no `tool`-like link names it, derived from the fingers' geometry, and
//! which finger is which along the closing axis.

use super::*;

fn centroid(points: &[Point3<f64>]) -> Point3<f64> {
    let n = points.len().max(1) as f64;
    Point3::from(
        points
            .iter()
            .fold(Vector3::zeros(), |acc, p| acc + p.coords)
            / n,
    )
}

/// The tool frame of a URDF without a tool link (see the module docs): X from finger 0's centre
/// towards finger 1's, Z from the palm's centre towards the fingers, origin midway between the
/// fingers at their tips.
pub(super) fn derived_tool_frame(
    path: &Path,
    palm: &LinkModel,
    finger_points: &[Vec<Point3<f64>>],
) -> Result<Isometry3<f64>> {
    let (c0, c1) = (centroid(&finger_points[0]), centroid(&finger_points[1]));
    let palm_points = palm.points_in(&Isometry3::identity());
    let palm_centre = if palm_points.is_empty() {
        Point3::origin()
    } else {
        centroid(&palm_points)
    };
    let x = Unit::try_new(c1 - c0, 1e-9).ok_or_else(|| {
        urdf_error(
            path,
            "the two fingers are at the same place at zero joint positions: cannot tell the closing axis",
        )
    })?;
    let mid = Point3::from((c0.coords + c1.coords) / 2.0);
    let towards = mid - palm_centre;
    let z = Unit::try_new(towards - x.into_inner() * towards.dot(&x), 1e-9).ok_or_else(|| {
        urdf_error(
            path,
            "the fingers do not stand out from the palm: cannot tell the approach axis (add a fixed `tool` link)",
        )
    })?;
    let tip = finger_points
        .iter()
        .flatten()
        .map(|p| (p - mid).dot(&z))
        .fold(f64::NEG_INFINITY, f64::max);
    let origin = mid + z.into_inner() * tip;
    let y = z.cross(&x);
    let rotation =
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
            nalgebra::Matrix3::from_columns(&[x.into_inner(), y, z.into_inner()]),
        ));
    Ok(Isometry3::from_parts(
        Translation3::from(origin.coords),
        rotation,
    ))
}

/// Which finger is on the tool frame's -X side and which on +X (as indices into the joints), and
/// the opening between their inner faces with the joints at zero.
pub(super) fn finger_order(
    finger_points: &[Vec<Point3<f64>>],
    palm_from_tool: &Isometry3<f64>,
) -> ((usize, usize), f64) {
    let tool_x = palm_from_tool.rotation * Vector3::x();
    let along = |pts: &[Point3<f64>]| {
        pts.iter()
            .map(|p| p.coords.dot(&tool_x))
            .collect::<Vec<f64>>()
    };
    let (a0, a1) = (along(&finger_points[0]), along(&finger_points[1]));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let order = if mean(&a0) <= mean(&a1) {
        (0, 1)
    } else {
        (1, 0)
    };
    let (lo_side, hi_side) = if order.0 == 0 { (&a0, &a1) } else { (&a1, &a0) };
    let inner_lo = lo_side.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let inner_hi = hi_side.iter().copied().fold(f64::INFINITY, f64::min);
    (order, inner_hi - inner_lo)
}
