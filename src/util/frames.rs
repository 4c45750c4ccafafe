//! Frame conventions shared by scenes, URDF and the command line: URDF `rpy` angles and camera
//! look-at poses.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The rotation of URDF `rpy`: fixed axes, roll about X, then pitch about Y, then yaw about Z
/// (R = Rz(yaw) Ry(pitch) Rx(roll)).
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(roll, pitch, yaw)
}

/// world_from_camera for a camera at `eye` looking at `target`, OpenCV axes (x right, y down,
/// z forward), `up` pointing up in the image. `None` when eye = target or up is along the view.
pub fn look_at(
    eye: Vector3<f64>,
    target: Vector3<f64>,
    up: Vector3<f64>,
) -> Option<Isometry3<f64>> {
    let forward = (target - eye).try_normalize(1e-12)?;
    let right = forward.cross(&up).try_normalize(1e-9)?;
    let down = forward.cross(&right);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, forward]));
    Some(Isometry3::from_parts(
        Translation3::from(eye),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn roll_pi_points_z_down() {
        let q = rotation_from_rpy(PI, 0.0, 0.0);
        assert!((q * Vector3::z() + Vector3::z()).norm() < 1e-12);
        let yaw = rotation_from_rpy(0.0, 0.0, PI / 2.0);
        assert!((yaw * Vector3::x() - Vector3::y()).norm() < 1e-12);
        // Fixed axes: roll first, then yaw. X stays X under roll, then turns to Y.
        let both = rotation_from_rpy(PI / 2.0, 0.0, PI / 2.0);
        assert!((both * Vector3::x() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn look_at_from_above_and_from_the_side() {
        let pose = look_at(Vector3::new(1.0, 0.0, 0.0), Vector3::zeros(), Vector3::z()).unwrap();
        // Looking along -X with Z up: right is +Y, down is -Z.
        assert!((pose.rotation * Vector3::x() - Vector3::y()).norm() < 1e-12);
        assert!((pose.rotation * Vector3::y() + Vector3::z()).norm() < 1e-12);
        assert!((pose.rotation * Vector3::z() + Vector3::x()).norm() < 1e-12);
        assert!(look_at(Vector3::z(), Vector3::zeros(), Vector3::z()).is_none());
        let down = look_at(Vector3::z(), Vector3::zeros(), Vector3::y()).unwrap();
        assert!((down.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
    }
}
