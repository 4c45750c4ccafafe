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

mod checks;
mod links;
mod tool_frame;
mod urdf;

use checks::{check_fingers, check_values, finger_joints};
use links::link_models;
use tool_frame::{derived_tool_frame, finger_order};
use urdf::{TOOL_LINK_NAMES, pose, urdf_error};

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

pub use crate::objects::mesh::resolve_mesh_path;

/// A fingerprint of the gripper a URDF describes: FNV-1a over the URDF's bytes and those of every
/// collision mesh it names (in link order), as hex. Editing any of them changes it.
pub fn content_hash(path: &Path) -> Result<String> {
    let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let robot = crate::objects::urdf_text::read_urdf(&String::from_utf8_lossy(&text))
        .map_err(|e| urdf_error(path, e))?;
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

/// The gripper of commands that take no scene file naming one (`bench`, `synth --objects`,
/// `scene new`, `objects`): robots/parallel_gripper.urdf.
pub const DEFAULT_GRIPPER: &str = "parallel_gripper";

/// Parses `--gripper NAME|URDF` (clap's value parser): a URDF file, or a gripper of `robots/`
/// by name ([`resolve`]'s message when neither).
pub fn parse_flag(text: &str) -> std::result::Result<PathBuf, String> {
    resolve(text).map_err(|e| match e {
        Error::InvalidArgument { message, .. } => message,
        other => other.to_string(),
    })
}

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

/// The scenes of a folder and each one's gripper (the scene files', or `gripper` for all when
/// given), loaded and checked: what `batch`, `ceiling`, `synth` and `cornell-eval --physics` run on.
pub fn load_scene_library(
    dir: &std::path::Path,
    gripper: Option<&std::path::Path>,
) -> Result<(Vec<crate::scene::LoadedScene>, Vec<GripperModel>)> {
    let mut scenes = crate::scene::load_scene_dir(dir)?;
    if let Some(urdf) = gripper {
        scenes = scenes.iter().map(|s| s.with_gripper(urdf)).collect();
    }
    let grippers = load_grippers(&scenes)?;
    Ok((scenes, grippers))
}
