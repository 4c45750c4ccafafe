//! `Pose7`, the 7-D gripper pose of Jiang et al. and Lenz et al.: a 3-D position, a 3-D orientation
//! and the opening width.
//!
//! The pose is that of the gripper's tool frame in the world (Z up, metres): origin midway between
//! the fingertips, +Z the approach direction (from the palm towards the fingertips), +X the direction
//! the fingers close along, Y = Z x X along the plates.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The farthest a pose may lie from the world origin along any axis, metres, for scenes' positions
/// and given grasps alike: the world is a table top, so farther is a typo, and far enough (1e30)
/// overflows rapier's single-precision world.
pub const MAX_POSITION_M: f64 = 100.0;

/// A gripper pose: where the tool frame is, how it is turned, and how wide the fingers open.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "Pose7Repr", into = "Pose7Repr")]
pub struct Pose7 {
    /// Tool-frame origin in the world frame, metres.
    pub position_m: Vector3<f64>,
    /// World-from-tool rotation.
    pub orientation: UnitQuaternion<f64>,
    /// Distance between the fingertips, metres.
    pub opening_m: f64,
}

/// How a `Pose7` is written in files: plain arrays, quaternion as [x, y, z, w].
#[derive(Serialize, Deserialize)]
struct Pose7Repr {
    position_m: [f64; 3],
    orientation_xyzw: [f64; 4],
    opening_m: f64,
}

/// How far from 1 a written quaternion's norm may be and still be read as it is: a pose written
/// by simgrasp reads back to the same bits (JSON keeps every f64), where normalising it again would
/// move its last digits and a resumed run's report would differ from an unbroken one's.
const UNIT_NORM_TOLERANCE: f64 = 1e-12;

impl From<Pose7Repr> for Pose7 {
    fn from(r: Pose7Repr) -> Self {
        let [x, y, z, w] = r.orientation_xyzw;
        let q = nalgebra::Quaternion::new(w, x, y, z);
        let orientation = if (q.norm() - 1.0).abs() <= UNIT_NORM_TOLERANCE {
            UnitQuaternion::new_unchecked(q)
        } else {
            UnitQuaternion::from_quaternion(q)
        };
        Self {
            position_m: Vector3::from(r.position_m),
            orientation,
            opening_m: r.opening_m,
        }
    }
}

impl From<Pose7> for Pose7Repr {
    fn from(p: Pose7) -> Self {
        let q = p.orientation.quaternion();
        Self {
            position_m: p.position_m.into(),
            orientation_xyzw: [q.i, q.j, q.k, q.w],
            opening_m: p.opening_m,
        }
    }
}

impl Pose7 {
    /// A pose from its parts.
    pub fn new(position_m: Vector3<f64>, orientation: UnitQuaternion<f64>, opening_m: f64) -> Self {
        Self {
            position_m,
            orientation,
            opening_m,
        }
    }

    /// The rigid transform world_from_tool (the opening left out).
    pub fn world_from_tool(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.position_m), self.orientation)
    }

    /// The approach direction (tool +Z) in the world frame, unit length.
    pub fn approach_world(&self) -> Vector3<f64> {
        self.orientation * Vector3::z()
    }

    /// The closing direction (tool +X) in the world frame, unit length.
    pub fn closing_world(&self) -> Vector3<f64> {
        self.orientation * Vector3::x()
    }

    /// The pose moved back along its approach axis by `distance_m` (a pre-grasp pose).
    pub fn backed_off(&self, distance_m: f64) -> Self {
        Self {
            position_m: self.position_m - self.approach_world() * distance_m,
            ..*self
        }
    }
}

fn numbers<const N: usize>(text: &str, flag: &str, layout: &str) -> crate::Result<[f64; N]> {
    let values: Vec<f64> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            crate::Error::invalid(
                flag,
                format!("`{text}` is not {N} comma-separated numbers ({layout})"),
            )
        })?;
    let array: [f64; N] = values.try_into().map_err(|v: Vec<f64>| {
        crate::Error::invalid(
            flag,
            format!("expected {N} numbers ({layout}), found {}", v.len()),
        )
    })?;
    if array.iter().any(|v| !v.is_finite()) {
        return Err(crate::Error::invalid(
            flag,
            format!("every number must be finite ({layout})"),
        ));
    }
    Ok(array)
}

impl Pose7 {
    /// Parses `x,y,z,roll,pitch,yaw,opening_m` (metres, radians; rpy as in URDF: fixed axes X, Y,
    /// Z, so roll = pi points the approach straight down). `flag` names errors.
    pub fn parse_rpy(text: &str, flag: &str) -> crate::Result<Self> {
        let [x, y, z, roll, pitch, yaw, opening] =
            numbers::<7>(text, flag, "x,y,z,roll,pitch,yaw,opening_m")?;
        Self::checked(
            x,
            y,
            z,
            crate::util::frames::rotation_from_rpy(roll, pitch, yaw),
            opening,
            flag,
        )
    }

    /// Parses `x,y,z,qx,qy,qz,qw,opening_m`; the quaternion is normalised (it must not be zero).
    pub fn parse_quat(text: &str, flag: &str) -> crate::Result<Self> {
        let [x, y, z, qx, qy, qz, qw, opening] =
            numbers::<8>(text, flag, "x,y,z,qx,qy,qz,qw,opening_m")?;
        let q = nalgebra::Quaternion::new(qw, qx, qy, qz);
        if q.norm() < 1e-9 {
            return Err(crate::Error::invalid(flag, "the quaternion is zero"));
        }
        Self::checked(x, y, z, UnitQuaternion::from_quaternion(q), opening, flag)
    }

    fn checked(
        x: f64,
        y: f64,
        z: f64,
        q: UnitQuaternion<f64>,
        opening_m: f64,
        flag: &str,
    ) -> crate::Result<Self> {
        let limit = MAX_POSITION_M;
        if [x, y, z].iter().any(|v| v.abs() > limit) {
            return Err(crate::Error::invalid(
                flag,
                format!(
                    "the position ({x}, {y}, {z}) m must be within {limit} m of the world origin on each axis (as a scene's positions are)"
                ),
            ));
        }
        if opening_m < 0.0 {
            return Err(crate::Error::invalid(
                flag,
                format!("opening_m must be >= 0, found {opening_m}"),
            ));
        }
        Ok(Self::new(Vector3::new(x, y, z), q, opening_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// A pose read back from its JSON is the same bits, even where normalising its quaternion
    /// again would move the last digit; one written with a norm off 1 is normalised.
    #[test]
    fn a_written_pose_reads_back_to_the_same_bits() {
        // From a bench baseline: renormalised, w and x each moved by one ulp.
        let q = nalgebra::Quaternion::new(0.0, 0.7600058096194748, -0.6499162787195336, 0.0);
        let renormalised = UnitQuaternion::from_quaternion(q);
        assert_ne!(renormalised.quaternion().i, 0.7600058096194748);
        let pose = Pose7::new(
            Vector3::new(0.1, -0.2, 0.78),
            UnitQuaternion::new_unchecked(q),
            0.09,
        );
        let text = serde_json::to_string(&pose).unwrap();
        let back: Pose7 = serde_json::from_str(&text).unwrap();
        assert_eq!(back.orientation.quaternion().coords, q.coords);
        let doubled: Pose7 = serde_json::from_str(
            r#"{"position_m": [0, 0, 0], "orientation_xyzw": [0, 0, 0, 2], "opening_m": 0.05}"#,
        )
        .unwrap();
        assert_eq!(doubled.orientation.quaternion().w, 1.0);
    }

    #[test]
    fn parses_command_line_grasps() {
        let down =
            Pose7::parse_rpy("0.1, 0.2, 0.3, 3.141592653589793, 0, 0, 0.08", "--grasp").unwrap();
        assert!((down.approach_world() + Vector3::z()).norm() < 1e-12);
        assert_eq!(down.opening_m, 0.08);
        let q = Pose7::parse_quat("0,0,1, 1,0,0,0, 0.05", "--grasp-quat").unwrap();
        assert!((q.approach_world() + Vector3::z()).norm() < 1e-12);
        let err = Pose7::parse_rpy("1,2,3", "--grasp")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("--grasp") && err.contains("expected 7 numbers"),
            "{err}"
        );
        let err = Pose7::parse_rpy("1,2,x,4,5,6,7", "--grasp")
            .unwrap_err()
            .to_string();
        assert!(err.contains("not 7 comma-separated numbers"), "{err}");
        assert!(Pose7::parse_quat("0,0,0,0,0,0,0,0.1", "--grasp-quat").is_err());
        assert!(Pose7::parse_rpy("0,0,0,0,0,0,-1", "--grasp").is_err());
    }

    #[test]
    fn axes_follow_the_orientation() {
        // Approaching straight down (tool Z = world -Z), closing along world Y.
        let down = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, FRAC_PI_2);
        let pose = Pose7::new(Vector3::new(0.1, 0.2, 0.3), down, 0.05);
        assert!((pose.approach_world() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!(pose.closing_world().x.abs() < 1e-12);
        assert!((pose.closing_world().y.abs() - 1.0).abs() < 1e-12);
        let pre = pose.backed_off(0.1);
        assert!((pre.position_m - Vector3::new(0.1, 0.2, 0.4)).norm() < 1e-12);
    }

    #[test]
    fn serde_round_trip() {
        let pose = Pose7::new(
            Vector3::new(0.5, -0.25, 0.125),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
            0.08,
        );
        let text = serde_json::to_string(&pose).unwrap();
        assert!(text.contains("orientation_xyzw"), "{text}");
        let back: Pose7 = serde_json::from_str(&text).unwrap();
        assert!((back.position_m - pose.position_m).norm() < 1e-15);
        assert!(back.orientation.angle_to(&pose.orientation) < 1e-12);
        assert_eq!(back.opening_m, pose.opening_m);
    }
}
