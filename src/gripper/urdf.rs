//! Reading a gripper's URDF: the robot parsed and checked, its links and finger joints found, and
//! the model built (`GripperModel::load`, `GripperModel::parse`).

use super::*;

pub(super) fn urdf_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Urdf {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

pub(super) fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz.0[0], p.xyz.0[1], p.xyz.0[2]),
        rotation_from_rpy(p.rpy.0[0], p.rpy.0[1], p.rpy.0[2]),
    )
}

pub(super) const TOOL_LINK_NAMES: [&str; 4] = ["tool", "tcp", "tool0", "tool_frame"];

impl GripperModel {
    /// Reads and checks a URDF file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Parses URDF text; `path` names errors and anchors mesh paths.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let robot = crate::objects::urdf_text::read_urdf(text).map_err(|e| urdf_error(path, e))?;
        check_values(&robot, path)?;
        let prismatic = finger_joints(&robot, path)?;
        let (palm, finger_links, palm_from_tool_link) = link_models(&robot, path, &prismatic)?;
        check_fingers(path, &prismatic, &finger_links)?;
        let axes: Vec<Unit<Vector3<f64>>> = prismatic
            .iter()
            .map(|j| {
                Unit::try_new(Vector3::from(j.axis.xyz.0), 1e-9)
                    .ok_or_else(|| urdf_error(path, format!("joint `{}` has a zero axis", j.name)))
            })
            .collect::<Result<_>>()?;
        let origins: Vec<Isometry3<f64>> = prismatic.iter().map(|j| pose(&j.origin)).collect();
        // Geometry with the joints at zero, in the palm frame.
        let finger_points: Vec<Vec<Point3<f64>>> = (0..2)
            .map(|i| finger_links[i].points_in(&origins[i]))
            .collect();
        let palm_from_tool = match palm_from_tool_link {
            Some(t) => t,
            None => derived_tool_frame(path, &palm, &finger_points)?,
        };
        let (order, opening_at_zero_m) = finger_order(&finger_points, &palm_from_tool);
        let tool_x = palm_from_tool.rotation * Vector3::x();
        let names: Vec<&str> = prismatic.iter().map(|j| j.name.as_str()).collect();
        let make = |i: usize, outward_sign: f64| -> Result<FingerModel> {
            let j = prismatic[i];
            let axis_palm = origins[i].rotation * axes[i].into_inner();
            let mimic = mimic_of(j, names[1 - i], path)?;
            Ok(FingerModel {
                link: finger_links[i].clone(),
                joint_name: j.name.clone(),
                palm_from_joint: origins[i],
                axis: axes[i],
                lower_m: j.limit.lower,
                upper_m: j.limit.upper,
                effort_n: j.limit.effort,
                velocity_m_s: j.limit.velocity,
                opening_per_m: outward_sign * axis_palm.dot(&tool_x),
                mimic,
            })
        };
        let fingers = [make(order.0, -1.0)?, make(order.1, 1.0)?];
        check_finger_pair(&fingers, path)?;
        let model = GripperModel {
            path: path.to_path_buf(),
            name: robot.name.clone(),
            palm,
            fingers,
            palm_from_tool,
            opening_at_zero_m,
        };
        if model.max_opening_m() <= model.min_opening_m() {
            return Err(urdf_error(
                path,
                "the joint limits leave no range of openings",
            ));
        }
        Ok(model)
    }
}

/// A finger joint's `<mimic>` as (multiplier, offset): it may only follow `other`, the other
/// finger joint.
fn mimic_of(j: &urdf_rs::Joint, other: &str, path: &Path) -> Result<Option<(f64, f64)>> {
    match &j.mimic {
        Some(m) if m.joint == other => {
            Ok(Some((m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0))))
        }
        Some(m) => Err(urdf_error(
            path,
            format!(
                "joint `{}` mimics `{}`, which is not the other finger joint",
                j.name, m.joint
            ),
        )),
        None => Ok(None),
    }
}

/// The two fingers open and close along the closing axis, and at most one follows the other.
fn check_finger_pair(fingers: &[FingerModel; 2], path: &Path) -> Result<()> {
    if fingers.iter().any(|f| f.opening_per_m.abs() < 1e-6) {
        return Err(urdf_error(
            path,
            "a finger joint moves perpendicular to the closing axis: the fingers cannot open and close",
        ));
    }
    if fingers[0].mimic.is_some() && fingers[1].mimic.is_some() {
        return Err(urdf_error(
            path,
            "both finger joints mimic each other: one must be the driven joint",
        ));
    }
    Ok(())
}
