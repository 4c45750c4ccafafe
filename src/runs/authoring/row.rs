//! Where `scene new` puts its objects: each at rest, then side by side along X with [`GAP_M`]
//! between them, centred on the table; poses as a written scene reads them back.

use crate::util::frames::rotation_from_rpy;
use nalgebra::{Isometry3, Point3, Translation3, Vector3};

/// The space between neighbouring objects, m.
pub const GAP_M: f64 = 0.04;

/// The bounds of `points` moved by `pose`: (min, max).
pub(super) fn bounds(
    points: &[Point3<f64>],
    pose: &Isometry3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        let q = pose * p;
        lo = lo.inf(&q.coords);
        hi = hi.sup(&q.coords);
    }
    (lo, hi)
}

/// The pose a written scene reads back as (positions and angles rounded as written).
pub(super) fn as_written(pose: &Isometry3<f64>) -> Isometry3<f64> {
    let round = super::text::rounded;
    let (r, p, y) = pose.rotation.euler_angles();
    let t = pose.translation.vector;
    Isometry3::from_parts(
        Translation3::new(round(t.x), round(t.y), round(t.z)),
        rotation_from_rpy(round(r), round(p), round(y)),
    )
}

/// The objects (their points) at their rest poses (the first of each `rests` entry) moved along
/// X into a row centred on the origin, [`GAP_M`] apart, as written.
pub(super) fn side_by_side<'a, T>(
    points: impl Iterator<Item = &'a [Point3<f64>]>,
    rests: &[(Isometry3<f64>, T, f64)],
) -> Vec<Isometry3<f64>> {
    let widths: Vec<f64> = points
        .zip(rests)
        .map(|(p, (pose, ..))| {
            let (lo, hi) = bounds(p, pose);
            hi.x - lo.x
        })
        .collect();
    let total = widths.iter().sum::<f64>() + GAP_M * (widths.len() - 1) as f64;
    let mut x = -total / 2.0;
    let mut poses = Vec::new();
    for ((pose, ..), w) in rests.iter().zip(&widths) {
        let shifted = Isometry3::from_parts(
            Translation3::new(
                pose.translation.x + x + w / 2.0,
                pose.translation.y,
                pose.translation.z,
            ),
            pose.rotation,
        );
        poses.push(as_written(&shifted));
        x += w + GAP_M;
    }
    poses
}
