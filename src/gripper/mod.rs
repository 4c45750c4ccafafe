//! A parallel-plate gripper read from URDF (urdf-rs), independent of any physics engine: a palm and
//! two fingers on prismatic joints (limits, effort, velocity, optional `<mimic>`), their inertial
//! and collision geometry, and the tool frame.
//!
//! Accepted structure: exactly two prismatic joints sharing a parent link (the palm); other links
//! may hang off the palm or a finger by fixed joints (their collision geometry joins that link).
//! Meshes (OBJ or STL) are resolved against the URDF's folder: `package://PKG/rest` as `rest` in the
//! URDF's folder, then in its parent, then `PKG/rest` in the parent; `file://` and plain paths
//! relative to the URDF's folder.
//!
//! The tool frame (the `Pose7` frame): a fixed link named `tool`, `tcp`, `tool0` or
//! `tool_frame` defines it when present. Otherwise it is derived from the geometry with the
//! fingers at their zero positions: X from finger 0's centre towards finger 1's (the closing axis,
//! up to sign); Z from the palm's collision centre towards the fingers, made perpendicular to X;
//! origin midway between the fingers' inner faces, at the fingertips (the furthest collision point
//! of the fingers along Z).

use crate::objects::mesh::{TriangleMesh, load_mesh};
use crate::util::error::{Error, Result};
use crate::util::frames::rotation_from_rpy;
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// One collision shape in its link's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum CollisionShape {
    /// Half extents along the shape frame's axes, metres.
    Box {
        /// Half extents.
        half_m: Vector3<f64>,
    },
    /// Along the shape frame's Z (URDF's convention).
    Cylinder {
        /// Radius.
        radius_m: f64,
        /// Full length.
        length_m: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius_m: f64,
    },
    /// Along the shape frame's Z: `length_m` between the hemisphere centres.
    Capsule {
        /// Radius.
        radius_m: f64,
        /// Cylinder length.
        length_m: f64,
    },
    /// A triangle mesh (used as its convex hull by the simulator).
    Mesh(TriangleMesh),
}

/// A rigid link: mass, inertia and collision shapes, in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkModel {
    /// URDF link name.
    pub name: String,
    /// Mass, kg (URDF inertial; a small default when absent, 0.01 kg; a fixed child merged into
    /// its parent adds only the mass its URDF declares).
    pub mass_kg: f64,
    /// Centre of mass in the link frame.
    pub centre_of_mass: Point3<f64>,
    /// Principal inertia diagonal (the URDF diagonal; off-diagonal terms ignored), kg m^2.
    pub inertia_diag: Vector3<f64>,
    /// Collision shapes with their poses in the link frame.
    pub shapes: Vec<(Isometry3<f64>, CollisionShape)>,
    /// The colour of its first visual's material (inline `<color rgba>`, or the robot-level
    /// `<material>` of that name), RGB in [0, 1]; `None` when the URDF gives none.
    pub colour_rgb: Option<[f32; 3]>,
}

/// A finger on a prismatic joint.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerModel {
    /// The finger link.
    pub link: LinkModel,
    /// The joint's name.
    pub joint_name: String,
    /// The joint frame in the palm frame (URDF joint origin).
    pub palm_from_joint: Isometry3<f64>,
    /// The joint axis in the joint frame, unit.
    pub axis: Unit<Vector3<f64>>,
    /// Joint limits, m.
    pub lower_m: f64,
    /// Upper limit, m.
    pub upper_m: f64,
    /// Force limit, N.
    pub effort_n: f64,
    /// Speed limit, m/s.
    pub velocity_m_s: f64,
    /// How much the opening grows per metre of joint motion (+1 or -1 times the axis' share along
    /// the tool X axis).
    pub opening_per_m: f64,
    /// `<mimic>` of the other finger: (multiplier, offset).
    pub mimic: Option<(f64, f64)>,
}

/// A parallel-plate gripper.
#[derive(Debug, Clone, PartialEq)]
pub struct GripperModel {
    /// The URDF file.
    pub path: PathBuf,
    /// URDF robot name.
    pub name: String,
    /// The palm (root) link.
    pub palm: LinkModel,
    /// The two fingers; finger 0 is on the tool frame's -X side.
    pub fingers: [FingerModel; 2],
    /// The tool frame in the palm frame.
    pub palm_from_tool: Isometry3<f64>,
    /// Opening between the inner faces with both joints at 0, m.
    pub opening_at_zero_m: f64,
}

fn urdf_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Urdf {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz.0[0], p.xyz.0[1], p.xyz.0[2]),
        rotation_from_rpy(p.rpy.0[0], p.rpy.0[1], p.rpy.0[2]),
    )
}

pub use crate::objects::mesh::resolve_mesh_path;

fn shape_of(path: &Path, link: &str, geometry: &urdf_rs::Geometry) -> Result<CollisionShape> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let positive = |v: f64, what: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(urdf_error(
                path,
                format!("link `{link}`: collision {what} must be > 0, found {v}"),
            ))
        }
    };
    Ok(match geometry {
        urdf_rs::Geometry::Box { size } => CollisionShape::Box {
            half_m: Vector3::new(
                positive(size.0[0], "box size")? / 2.0,
                positive(size.0[1], "box size")? / 2.0,
                positive(size.0[2], "box size")? / 2.0,
            ),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => CollisionShape::Cylinder {
            radius_m: positive(*radius, "cylinder radius")?,
            length_m: positive(*length, "cylinder length")?,
        },
        urdf_rs::Geometry::Sphere { radius } => CollisionShape::Sphere {
            radius_m: positive(*radius, "sphere radius")?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => CollisionShape::Capsule {
            radius_m: positive(*radius, "capsule radius")?,
            length_m: positive(*length, "capsule length")?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let resolved = resolve_mesh_path(dir, filename).ok_or_else(|| {
                urdf_error(
                    path,
                    format!(
                        "link `{link}`: mesh `{filename}` not found (resolved against {})",
                        dir.display()
                    ),
                )
            })?;
            let scale = scale.as_ref().map_or([1.0; 3], |s| s.0);
            CollisionShape::Mesh(load_mesh(&resolved, scale)?)
        }
    })
}

/// The robot-level materials' colours by name.
fn material_colours(robot: &urdf_rs::Robot) -> HashMap<&str, [f32; 3]> {
    robot
        .materials
        .iter()
        .filter_map(|m| Some((m.name.as_str(), rgb_of(m.color.as_ref()?))))
        .collect()
}

fn rgb_of(c: &urdf_rs::Color) -> [f32; 3] {
    let [r, g, b, _] = c.rgba.0;
    [r, g, b].map(|v| v.clamp(0.0, 1.0) as f32)
}

/// The colour of the link's first visual with a material that has one.
fn link_colour(link: &urdf_rs::Link, materials: &HashMap<&str, [f32; 3]>) -> Option<[f32; 3]> {
    link.visual.iter().find_map(|v| {
        let m = v.material.as_ref()?;
        m.color
            .as_ref()
            .map(rgb_of)
            .or_else(|| materials.get(m.name.as_str()).copied())
    })
}

fn link_model(
    path: &Path,
    link: &urdf_rs::Link,
    materials: &HashMap<&str, [f32; 3]>,
) -> Result<LinkModel> {
    let shapes = link
        .collision
        .iter()
        .map(|c| Ok((pose(&c.origin), shape_of(path, &link.name, &c.geometry)?)))
        .collect::<Result<Vec<_>>>()?;
    let i = &link.inertial;
    let mass_kg = if i.mass.value > 0.0 {
        i.mass.value
    } else {
        0.01
    };
    let diag = Vector3::new(i.inertia.ixx, i.inertia.iyy, i.inertia.izz);
    let inertia_diag = if diag.iter().all(|v| *v > 0.0) {
        diag
    } else {
        Vector3::repeat(1e-6)
    };
    Ok(LinkModel {
        name: link.name.clone(),
        mass_kg,
        centre_of_mass: Point3::from(pose(&i.origin).translation.vector),
        inertia_diag,
        shapes,
        colour_rgb: link_colour(link, materials),
    })
}

impl CollisionShape {
    /// Points whose hull bounds the shape (box corners, or the corners of a bounding box).
    fn hull_points(&self) -> Vec<Point3<f64>> {
        let corners = |h: Vector3<f64>| {
            let mut v = Vec::with_capacity(8);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        v.push(Point3::new(sx * h.x, sy * h.y, sz * h.z));
                    }
                }
            }
            v
        };
        match self {
            CollisionShape::Box { half_m } => corners(*half_m),
            CollisionShape::Cylinder { radius_m, length_m } => {
                corners(Vector3::new(*radius_m, *radius_m, length_m / 2.0))
            }
            CollisionShape::Sphere { radius_m } => corners(Vector3::repeat(*radius_m)),
            CollisionShape::Capsule { radius_m, length_m } => corners(Vector3::new(
                *radius_m,
                *radius_m,
                length_m / 2.0 + radius_m,
            )),
            CollisionShape::Mesh(mesh) => mesh
                .vertices
                .iter()
                .map(|v| Point3::new(v[0], v[1], v[2]))
                .collect(),
        }
    }
}

impl LinkModel {
    /// Bounding points of all collision shapes, transformed by `frame_from_link`.
    fn points_in(&self, frame_from_link: &Isometry3<f64>) -> Vec<Point3<f64>> {
        self.shapes
            .iter()
            .flat_map(|(link_from_shape, shape)| {
                let t = frame_from_link * link_from_shape;
                shape.hull_points().into_iter().map(move |p| t * p)
            })
            .collect()
    }

    fn merge_fixed(&mut self, link_from_child: Isometry3<f64>, child: LinkModel) {
        for (pose, shape) in child.shapes {
            self.shapes.push((link_from_child * pose, shape));
        }
        self.mass_kg += child.mass_kg;
    }
}

const TOOL_LINK_NAMES: [&str; 4] = ["tool", "tcp", "tool0", "tool_frame"];

/// The two prismatic finger joints: exactly two, sharing a parent (the palm); any other joint
/// fixed.
/// Every number the model uses is finite (origins within 100 m, angles within 100 rad), names are
/// unique, each link is the child of at most one joint, and a `<mimic>` multiplier is not zero;
/// checked before anything is built, so a NaN is named where it is rather than showing up later as
/// a joint with no range.
fn check_values(robot: &urdf_rs::Robot, path: &Path) -> Result<()> {
    let check_pose = |what: String, p: &urdf_rs::Pose| {
        let ok = p.xyz.0.iter().all(|v| v.is_finite() && v.abs() <= 100.0)
            && p.rpy.0.iter().all(|v| v.is_finite() && v.abs() <= 100.0);
        if ok {
            Ok(())
        } else {
            Err(urdf_error(
                path,
                format!(
                    "{what}: origin xyz {:?} rpy {:?} must be finite (within 100 m and 100 rad)",
                    p.xyz.0, p.rpy.0
                ),
            ))
        }
    };
    let mut link_names = HashSet::new();
    for link in &robot.links {
        if !link_names.insert(link.name.as_str()) {
            return Err(urdf_error(
                path,
                format!("link `{}` is defined twice", link.name),
            ));
        }
        for (k, c) in link.collision.iter().enumerate() {
            check_pose(format!("link `{}` collision {k}", link.name), &c.origin)?;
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
        check_pose(format!("link `{}` inertial", link.name), &i.origin)?;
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
        check_pose(format!("joint `{}`", joint.name), &joint.origin)?;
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
    Ok(())
}

fn finger_joints<'r>(robot: &'r urdf_rs::Robot, path: &Path) -> Result<Vec<&'r urdf_rs::Joint>> {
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

/// The palm's and the fingers' link models, each with the fixed links hanging off it merged in,
/// and the palm-from-tool transform of a `tool`-like fixed link when there is one.
#[allow(clippy::type_complexity)]
fn link_models(
    robot: &urdf_rs::Robot,
    path: &Path,
    prismatic: &[&urdf_rs::Joint],
) -> Result<(LinkModel, [LinkModel; 2], Option<Isometry3<f64>>)> {
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let find = |name: &str| {
        links.get(name).copied().ok_or_else(|| {
            urdf_error(
                path,
                format!("link `{name}` is named by a joint but not defined"),
            )
        })
    };
    let materials = material_colours(robot);
    let palm_name = &prismatic[0].parent.link;
    let mut palm = link_model(path, find(palm_name)?, &materials)?;
    let mut fingers = [
        link_model(path, find(&prismatic[0].child.link)?, &materials)?,
        link_model(path, find(&prismatic[1].child.link)?, &materials)?,
    ];
    let mut palm_from_tool_link = None;
    for joint in robot
        .joints
        .iter()
        .filter(|j| matches!(j.joint_type, urdf_rs::JointType::Fixed))
    {
        let urdf_child = find(&joint.child.link)?;
        let mut child = link_model(path, urdf_child, &materials)?;
        // A fixed child adds the mass its URDF declares: a frame-only link (the `tool` link) or
        // one without an `<inertial>` weighs nothing (the small default keeps a body of its own
        // dynamic, and a merged link is no body of its own).
        if urdf_child.inertial.mass.value <= 0.0 {
            child.mass_kg = 0.0;
        }
        let parent_from_child = pose(&joint.origin);
        if joint.parent.link == *palm_name {
            if TOOL_LINK_NAMES.contains(&child.name.as_str()) {
                palm_from_tool_link = Some(parent_from_child);
            }
            palm.merge_fixed(parent_from_child, child);
        } else if let Some(i) = (0..2).find(|&i| joint.parent.link == prismatic[i].child.link) {
            fingers[i].merge_fixed(parent_from_child, child);
        } else {
            return Err(urdf_error(
                path,
                format!(
                    "fixed joint `{}` hangs `{}` off `{}`, which is neither the palm nor a finger",
                    joint.name, joint.child.link, joint.parent.link
                ),
            ));
        }
    }
    Ok((palm, fingers, palm_from_tool_link))
}

/// Each finger has collision geometry, and its joint a limit range, an effort and a velocity.
fn check_fingers(path: &Path, prismatic: &[&urdf_rs::Joint], links: &[LinkModel; 2]) -> Result<()> {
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
fn derived_tool_frame(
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
fn finger_order(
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

/// A fingerprint of the gripper a URDF describes: FNV-1a over the URDF's bytes and those of every
/// collision mesh it names (in link order), as hex. Editing any of them changes it.
pub fn content_hash(path: &Path) -> Result<String> {
    let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let robot = urdf_rs::read_from_string(&String::from_utf8_lossy(&text))
        .map_err(|e| urdf_error(path, format!("not a readable URDF: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut bytes = text;
    for link in &robot.links {
        for collision in &link.collision {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &collision.geometry
                && let Some(mesh) = resolve_mesh_path(dir, filename)
            {
                bytes.extend(std::fs::read(&mesh).map_err(|e| Error::io(&mesh, e))?);
            }
        }
    }
    Ok(format!("{:016x}", crate::util::rng::fnv1a(bytes)))
}

impl GripperModel {
    /// Reads and checks a URDF file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Parses URDF text; `path` names errors and anchors mesh paths.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text)
            .map_err(|e| urdf_error(path, format!("not a readable URDF: {e}")))?;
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
            let mimic = match &j.mimic {
                Some(m) if m.joint == names[1 - i] => {
                    Some((m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0)))
                }
                Some(m) => {
                    return Err(urdf_error(
                        path,
                        format!(
                            "joint `{}` mimics `{}`, which is not the other finger joint",
                            j.name, m.joint
                        ),
                    ));
                }
                None => None,
            };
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

    /// Opening between the inner faces for joint positions `q`, m.
    pub fn opening_at(&self, q: [f64; 2]) -> f64 {
        self.opening_at_zero_m
            + self.fingers[0].opening_per_m * q[0]
            + self.fingers[1].opening_per_m * q[1]
    }

    /// Index of the driven finger (the one that does not mimic).
    pub fn driven(&self) -> usize {
        usize::from(self.fingers[0].mimic.is_some())
    }

    /// Joint positions for an opening (the mimic relation when there is one, else an equal share),
    /// clamped to the limits.
    pub fn joints_for_opening(&self, opening_m: f64) -> [f64; 2] {
        let d = self.driven();
        let other = 1 - d;
        // Without <mimic>, each finger takes an equal share: k_d q_d = k_o q_o.
        let (mult, offset) = self.fingers[other].mimic.unwrap_or((
            self.fingers[d].opening_per_m / self.fingers[other].opening_per_m,
            0.0,
        ));
        // opening = zero + k_d q + k_o (mult q + offset)
        let k = self.fingers[d].opening_per_m + self.fingers[other].opening_per_m * mult;
        let qd =
            (opening_m - self.opening_at_zero_m - self.fingers[other].opening_per_m * offset) / k;
        let qd = qd.clamp(self.fingers[d].lower_m, self.fingers[d].upper_m);
        let qo =
            (mult * qd + offset).clamp(self.fingers[other].lower_m, self.fingers[other].upper_m);
        let mut q = [0.0; 2];
        q[d] = qd;
        q[other] = qo;
        q
    }

    /// The gripper as the grasp projection sees it: each finger's thickness, pad width and length
    /// from its collision shapes' extent in the tool frame (with the joints at the narrowest
    /// opening), the palm's shapes as boxes, and the range of openings.
    pub fn geometry(&self) -> crate::grasp::GripperGeometry {
        use crate::grasp::{FingerGeometry, GripperGeometry, ToolBox};
        let tool_from_palm = self.palm_from_tool.inverse();
        let q = self.joints_for_opening(self.min_opening_m());
        let as_array = |p: Point3<f64>| [p.x, p.y, p.z];
        let fingers = [0, 1].map(|i| {
            let f = &self.fingers[i];
            let palm_from_link = f.palm_from_joint * Translation3::from(f.axis.into_inner() * q[i]);
            let points = f.link.points_in(&(tool_from_palm * palm_from_link));
            let b = ToolBox::bounding(points.into_iter().map(as_array))
                .expect("a finger has collision geometry (checked when parsed)");
            FingerGeometry {
                name: f.link.name.clone(),
                thickness_m: b.extent_m(0),
                y_m: (b.min_m[1], b.max_m[1]),
                z_m: (b.min_m[2], b.max_m[2]),
            }
        });
        let palm_boxes = self
            .palm
            .shapes
            .iter()
            .filter_map(|(link_from_shape, shape)| {
                let t = tool_from_palm * link_from_shape;
                ToolBox::bounding(shape.hull_points().into_iter().map(|p| as_array(t * p)))
            })
            .collect();
        GripperGeometry {
            fingers,
            palm_boxes,
            min_opening_m: self.min_opening_m(),
            max_opening_m: self.max_opening_m(),
        }
    }

    /// The widest opening the limits allow, m.
    pub fn max_opening_m(&self) -> f64 {
        self.extreme_opening(true)
    }

    /// The narrowest opening the limits allow, m.
    pub fn min_opening_m(&self) -> f64 {
        self.extreme_opening(false)
    }

    fn extreme_opening(&self, widest: bool) -> f64 {
        let d = self.driven();
        let candidates = [self.fingers[d].lower_m, self.fingers[d].upper_m].map(|qd| {
            let mut q = [0.0; 2];
            q[d] = qd;
            let o = 1 - d;
            q[o] = match self.fingers[o].mimic {
                Some((m, off)) => {
                    (m * qd + off).clamp(self.fingers[o].lower_m, self.fingers[o].upper_m)
                }
                None => {
                    let f = &self.fingers[o];
                    let open = f.opening_per_m > 0.0;
                    if open == widest { f.upper_m } else { f.lower_m }
                }
            };
            self.opening_at(q)
        });
        if widest {
            candidates[0].max(candidates[1])
        } else {
            candidates[0].min(candidates[1])
        }
    }
}

/// The folder of simgrasp's grippers, relative to the project root.
pub const ROBOTS_DIR: &str = "robots";

/// The URDF a `--gripper` value names: an existing file as given, or else the name of a gripper in
/// simgrasp's `robots/` (`robotiq_2f_140` for `robots/robotiq_2f_140.urdf`, looked for beside the
/// running binary's tree and the tree it was built from). An error lists the names there.
pub fn resolve(name_or_path: &str) -> Result<PathBuf> {
    let given = Path::new(name_or_path);
    if given.is_file() {
        return Ok(given.to_path_buf());
    }
    let dirs = crate::util::fsutil::shipped_candidates(ROBOTS_DIR);
    let plain = !name_or_path.contains('/') && !name_or_path.is_empty();
    if plain {
        let file = format!("{}.urdf", name_or_path.trim_end_matches(".urdf"));
        if let Some(found) = dirs.iter().map(|d| d.join(&file)).find(|p| p.is_file()) {
            return Ok(found);
        }
    }
    let mut names: Vec<String> = dirs
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .filter_map(|e| {
            let path = e.ok()?.path();
            let stem = path.file_stem()?.to_string_lossy().into_owned();
            (path.extension()? == "urdf").then_some(stem)
        })
        .collect();
    names.sort();
    names.dedup();
    Err(Error::invalid(
        "--gripper",
        format!(
            "`{name_or_path}` is neither a URDF file nor a gripper of {ROBOTS_DIR}/ (there: {})",
            if names.is_empty() {
                "none found".to_string()
            } else {
                names.join(", ")
            }
        ),
    ))
}

/// The gripper of each scene, loaded, in order (what a batch or a synth run over a library needs).
pub fn load_grippers(scenes: &[crate::scene::LoadedScene]) -> Result<Vec<GripperModel>> {
    scenes
        .iter()
        .map(|s| GripperModel::load(&s.gripper_urdf))
        .collect()
}
