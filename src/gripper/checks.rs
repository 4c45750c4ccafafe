//! What a URDF must be before a model is built from it: every number finite and in range, names
//! unique, exactly two prismatic finger joints on one palm, each finger with geometry and limits.

use super::*;

/// Every number the model uses is finite (origins within 100 m, angles within 100 rad), names are
/// unique, each link is the child of at most one joint, and a `<mimic>` multiplier is not zero;
/// checked before anything is built, so a NaN is named where it is rather than showing up later as
/// a joint with no range.
pub(super) fn check_values(robot: &urdf_rs::Robot, path: &Path) -> Result<()> {
    check_links(robot, path)?;
    check_joints(robot, path)
}

/// `what`'s origin: finite, within 100 m and 100 rad.
fn check_pose(path: &Path, what: String, p: &urdf_rs::Pose) -> Result<()> {
    let ok = p.xyz.0.iter().all(|v| v.is_finite() && v.abs() <= 100.0)
        && p.rpy.0.iter().all(|v| v.is_finite() && v.abs() <= 100.0);
    if ok {
        return Ok(());
    }
    Err(urdf_error(
        path,
        format!(
            "{what}: origin xyz {:?} rpy {:?} must be finite (within 100 m and 100 rad)",
            p.xyz.0, p.rpy.0
        ),
    ))
}

/// The links: unique names, finite origins, mesh scales and inertials.
fn check_links(robot: &urdf_rs::Robot, path: &Path) -> Result<()> {
    let mut link_names = HashSet::new();
    for link in &robot.links {
        if !link_names.insert(link.name.as_str()) {
            return Err(urdf_error(
                path,
                format!("link `{}` is defined twice", link.name),
            ));
        }
        for (k, c) in link.collision.iter().enumerate() {
            check_pose(
                path,
                format!("link `{}` collision {k}", link.name),
                &c.origin,
            )?;
            if let urdf_rs::Geometry::Mesh {
                scale: Some(scale), ..
            } = &c.geometry
                && !scale.0.iter().all(|v| v.is_finite() && *v > 0.0)
            {
                return Err(urdf_error(
                    path,
                    format!(
                        "link `{}` collision {k}: mesh scale {:?} must be finite and > 0",
                        link.name, scale.0
                    ),
                ));
            }
        }
        let i = &link.inertial;
        check_pose(path, format!("link `{}` inertial", link.name), &i.origin)?;
        let inertia = [i.inertia.ixx, i.inertia.iyy, i.inertia.izz];
        if !(i.mass.value.is_finite()
            && i.mass.value >= 0.0
            && inertia.iter().all(|v| v.is_finite()))
        {
            return Err(urdf_error(
                path,
                format!(
                    "link `{}`: inertial mass {} and inertia {inertia:?} must be finite (mass >= 0)",
                    link.name, i.mass.value
                ),
            ));
        }
    }
    Ok(())
}

/// The joints: unique names, one parent joint per link, finite origins, axes and limits, and a
/// `<mimic>` that moves.
fn check_joints(robot: &urdf_rs::Robot, path: &Path) -> Result<()> {
    let mut joint_names = HashSet::new();
    let mut children: HashMap<&str, &str> = HashMap::new();
    for joint in &robot.joints {
        if !joint_names.insert(joint.name.as_str()) {
            return Err(urdf_error(
                path,
                format!("joint `{}` is defined twice", joint.name),
            ));
        }
        if let Some(first) = children.insert(joint.child.link.as_str(), joint.name.as_str()) {
            return Err(urdf_error(
                path,
                format!(
                    "link `{}` is the child of two joints (`{first}` and `{}`): a URDF is a tree",
                    joint.child.link, joint.name
                ),
            ));
        }
        check_pose(path, format!("joint `{}`", joint.name), &joint.origin)?;
        let l = &joint.limit;
        let numbers = [
            joint.axis.xyz.0.to_vec(),
            vec![l.lower, l.upper, l.effort, l.velocity],
        ]
        .concat();
        if !numbers.iter().all(|v| v.is_finite()) {
            return Err(urdf_error(
                path,
                format!(
                    "joint `{}`: axis {:?} and limit (lower {}, upper {}, effort {}, velocity {}) must be finite",
                    joint.name, joint.axis.xyz.0, l.lower, l.upper, l.effort, l.velocity
                ),
            ));
        }
        if let Some(m) = &joint.mimic {
            let multiplier = m.multiplier.unwrap_or(1.0);
            let offset = m.offset.unwrap_or(0.0);
            if !(multiplier.is_finite() && multiplier.abs() >= 1e-6 && offset.is_finite()) {
                return Err(urdf_error(
                    path,
                    format!(
                        "joint `{}`: <mimic> multiplier {multiplier} and offset {offset} must be finite and the multiplier not 0 (a finger that never moves cannot grasp)",
                        joint.name
                    ),
                ));
            }
        }
    }
    check_tree(robot, &children, path)
}

/// No link is its own ancestor: from every joint's child, following parent joints must end at a
/// root (a joint whose parent is its child, or a loop of joints, would make the tree a circle).
fn check_tree(robot: &urdf_rs::Robot, joint_of: &HashMap<&str, &str>, path: &Path) -> Result<()> {
    let parent_of: HashMap<&str, &str> = (robot.joints.iter())
        .map(|j| (j.child.link.as_str(), j.parent.link.as_str()))
        .collect();
    for joint in &robot.joints {
        let start = joint.child.link.as_str();
        let (mut link, mut chain) = (start, vec![]);
        while let Some(&parent) = parent_of.get(link) {
            chain.push(format!("`{}`", joint_of[link]));
            if parent == start || chain.len() > robot.joints.len() {
                return Err(urdf_error(
                    path,
                    format!(
                        "link `{start}` is its own ancestor (through joint {}): a URDF is a tree",
                        chain.join(", ")
                    ),
                ));
            }
            link = parent;
        }
    }
    Ok(())
}

/// The two prismatic finger joints: exactly two, sharing a parent (the palm); any other joint
/// fixed.
pub(super) fn finger_joints<'r>(
    robot: &'r urdf_rs::Robot,
    path: &Path,
) -> Result<Vec<&'r urdf_rs::Joint>> {
    let prismatic: Vec<&urdf_rs::Joint> = robot
        .joints
        .iter()
        .filter(|j| matches!(j.joint_type, urdf_rs::JointType::Prismatic))
        .collect();
    if prismatic.len() != 2 {
        let names: Vec<&str> = prismatic.iter().map(|j| j.name.as_str()).collect();
        return Err(urdf_error(
            path,
            format!(
                "a parallel-plate gripper needs exactly two prismatic finger joints, found {}{}",
                prismatic.len(),
                if names.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", names.join(", "))
                }
            ),
        ));
    }
    if let Some(other) = robot.joints.iter().find(|j| {
        !matches!(
            j.joint_type,
            urdf_rs::JointType::Prismatic | urdf_rs::JointType::Fixed
        )
    }) {
        return Err(urdf_error(
            path,
            format!(
                "joint `{}` is {:?}: only the two prismatic finger joints and fixed joints are supported",
                other.name, other.joint_type
            ),
        ));
    }
    if prismatic[1].parent.link != prismatic[0].parent.link {
        return Err(urdf_error(
            path,
            format!(
                "the finger joints `{}` and `{}` must share a parent link (the palm)",
                prismatic[0].name, prismatic[1].name
            ),
        ));
    }
    Ok(prismatic)
}

/// Each finger has collision geometry, and its joint a limit range, an effort and a velocity.
pub(super) fn check_fingers(
    path: &Path,
    prismatic: &[&urdf_rs::Joint],
    links: &[LinkModel; 2],
) -> Result<()> {
    for (joint, link) in prismatic.iter().zip(links) {
        if link.shapes.is_empty() {
            return Err(urdf_error(
                path,
                format!("finger link `{}` has no collision geometry", link.name),
            ));
        }
        let l = &joint.limit;
        if !(l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower) {
            return Err(urdf_error(
                path,
                format!("joint `{}` needs a <limit> with lower < upper", joint.name),
            ));
        }
        if !(l.effort > 0.0 && l.velocity > 0.0) {
            return Err(urdf_error(
                path,
                format!(
                    "joint `{}` needs a <limit> with effort > 0 and velocity > 0",
                    joint.name
                ),
            ));
        }
    }
    Ok(())
}
