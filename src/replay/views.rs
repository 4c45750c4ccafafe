//! The two cameras of a replay: the scene's own camera scaled to the replay's view size, and a
//! side view that looks horizontally at the grasp along the axis perpendicular to the closing
//! direction, from 30 degrees above, far enough back to frame the gripper and the object over the
//! whole trial.

use crate::grasp::Pose7;
use crate::perception::camera::{Camera, Intrinsics};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The side view's elevation above the horizontal, degrees.
pub const SIDE_ELEVATION_DEG: f64 = 30.0;
/// The side view's horizontal field of view, degrees.
pub const SIDE_FOV_DEG: f64 = 55.0;

/// `camera` with its intrinsics scaled to fit inside `size` (aspect kept, centred; any margin
/// shows more of the scene, not a border).
pub fn scaled_camera(camera: &Camera, size: (u32, u32)) -> Camera {
    let k = &camera.intrinsics;
    let s = (f64::from(size.0) / f64::from(k.width)).min(f64::from(size.1) / f64::from(k.height));
    let margin_x = (f64::from(size.0) - f64::from(k.width) * s) / 2.0;
    let margin_y = (f64::from(size.1) - f64::from(k.height) * s) / 2.0;
    Camera {
        intrinsics: Intrinsics {
            fx: k.fx * s,
            fy: k.fy * s,
            cx: (k.cx + 0.5) * s - 0.5 + margin_x,
            cy: (k.cy + 0.5) * s - 0.5 + margin_y,
            width: size.0,
            height: size.1,
        },
        world_from_camera: camera.world_from_camera,
    }
}

/// The side camera of `size` for `grasp` that frames every point of `framed` (world): it looks
/// along the horizontal perpendicular to the grasp's closing axis (world X when the closing axis
/// is vertical), tilted down by [`SIDE_ELEVATION_DEG`], at the centre of the points' bounding box,
/// from where their bounding sphere fills the smaller field of view.
pub fn side_camera(grasp: &Pose7, framed: &[Point3<f64>], size: (u32, u32)) -> Camera {
    let closing = grasp.orientation * Vector3::x();
    let horizontal = Vector3::new(closing.x, closing.y, 0.0)
        .try_normalize(1e-6)
        .unwrap_or_else(Vector3::y);
    let look_horizontal = Vector3::z().cross(&horizontal);
    let e = SIDE_ELEVATION_DEG.to_radians();
    let forward = (look_horizontal * e.cos() - Vector3::z() * e.sin()).normalize();
    let right = forward.cross(&Vector3::z()).normalize();
    let down = forward.cross(&right);
    let (lo, hi) = framed.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
    );
    let (centre, radius) = if lo.x.is_finite() && hi.x.is_finite() {
        ((lo + hi) / 2.0, ((hi - lo).norm() / 2.0).max(0.02))
    } else {
        (grasp.position_m, 0.15)
    };
    let fx = f64::from(size.0) / 2.0 / (SIDE_FOV_DEG.to_radians() / 2.0).tan();
    let half_fov = (f64::from(size.0.min(size.1)) / 2.0 / fx).atan();
    let distance = radius / half_fov.sin() * 1.05;
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, forward]));
    Camera {
        intrinsics: Intrinsics {
            fx,
            fy: fx,
            cx: f64::from(size.0) / 2.0 - 0.5,
            cy: f64::from(size.1) / 2.0 - 0.5,
            width: size.0,
            height: size.1,
        },
        world_from_camera: Isometry3::from_parts(
            Translation3::from(centre - forward * distance),
            UnitQuaternion::from_rotation_matrix(&rotation),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_side_view_looks_across_the_jaws_from_above_and_frames_every_point() {
        // Closing along world X: the view looks along world +-Y, 30 degrees down.
        let grasp = Pose7::new(
            Vector3::new(0.1, 0.2, 0.8),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
            0.05,
        );
        let points = [
            Point3::new(0.0, 0.1, 0.75),
            Point3::new(0.2, 0.3, 0.75),
            Point3::new(0.1, 0.2, 1.0),
        ];
        let cam = side_camera(&grasp, &points, (320, 240));
        let forward = cam.world_from_camera.rotation * Vector3::z();
        assert!(forward.x.abs() < 1e-9, "{forward}");
        assert!((forward.z - (-0.5)).abs() < 1e-9, "{forward}");
        let down = cam.world_from_camera.rotation * Vector3::y();
        assert!(down.z < 0.0);
        for p in &points {
            let (u, v) = cam.project_world(p).unwrap();
            assert!(
                (0.0..320.0).contains(&u) && (0.0..240.0).contains(&v),
                "{p}: {u} {v}"
            );
        }
        // The box centre lands at the image centre.
        let (u, v) = cam.project_world(&Point3::new(0.1, 0.2, 0.875)).unwrap();
        assert!(
            (u - 159.5).abs() < 1e-6 && (v - 119.5).abs() < 1e-6,
            "{u} {v}"
        );
    }

    #[test]
    fn a_scaled_camera_sees_the_same_point_at_the_scaled_pixel() {
        let cam = Camera {
            intrinsics: Intrinsics {
                fx: 525.0,
                fy: 525.0,
                cx: 319.5,
                cy: 239.5,
                width: 640,
                height: 480,
            },
            world_from_camera: Isometry3::identity(),
        };
        let small = scaled_camera(&cam, (320, 240));
        let p = Point3::new(0.05, -0.02, 0.7);
        let (u, v) = cam.project_world(&p).unwrap();
        let (us, vs) = small.project_world(&p).unwrap();
        // Pixel centres at integers: u' + 0.5 = (u + 0.5) / 2.
        assert!((us + 0.5 - (u + 0.5) / 2.0).abs() < 1e-9);
        assert!((vs + 0.5 - (v + 0.5) / 2.0).abs() < 1e-9);
    }
}
