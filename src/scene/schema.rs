//! The serde types of a scene file (`scenes/*.ron`). World frame: Z up, metres, kilograms, seconds;
//! orientations as URDF `rpy` (fixed axes: roll about X, then pitch about Y, then yaw about Z).
//!
//! Paths in a scene (meshes, the gripper URDF) are relative to the scene file's folder.

use crate::grasp::outcome::OutcomeKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A named camera view of a scene.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Default,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum View {
    /// Straight down at the table from about 0.6 m above it: the viewpoint of the field's
    /// simulated benchmarks, and the default.
    #[default]
    Top,
    /// From the front and above, 45 degrees or so down (the library's original view).
    Tilted,
}

impl View {
    /// The name in scene files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            View::Top => "top",
            View::Tilted => "tilted",
        }
    }
}

impl std::fmt::Display for View {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A whole scene: a table, objects on it, a camera, a gripper, trial settings and reference grasps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A short name (used in reports).
    pub name: String,
    /// What the scene is for (free text).
    #[serde(default)]
    pub description: String,
    /// The support everything stands on.
    pub table: Table,
    /// The objects, at least one; the first is the one a trial tries to lift.
    pub objects: Vec<Object>,
    /// A scene with a single camera: it is the scene's `top` view. Write either this or `cameras`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraSpec>,
    /// The named views: `top` (required; the default view, straight down) and `tilted` (optional).
    /// `--view` picks one.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub cameras: BTreeMap<View, CameraSpec>,
    /// What surrounds the table in renders (default: a floor and four walls, and the table's legs).
    #[serde(default)]
    pub room: Room,
    /// How renders are lit (default `simgrasp::perception::render::Lighting::default()`).
    #[serde(default)]
    pub lighting: crate::perception::render::Lighting,
    /// The gripper used for trials.
    pub gripper: GripperSpec,
    /// Trial parameters; every field has a documented default.
    #[serde(default)]
    pub trial: TrialConfig,
    /// Hand-written 7-D grasps with their expected outcomes: the physics regression suite
    /// (optional: default none).
    #[serde(default)]
    pub reference_grasps: Vec<ReferenceGrasp>,
}

/// A fixed box whose top face is the support plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Size of the top face along world X and Y, metres.
    pub size_m: (f64, f64),
    /// Height of the top face above the world origin, metres.
    pub height_m: f64,
    /// Thickness of the table top, metres (default 0.04).
    #[serde(default = "default_table_thickness")]
    pub thickness_m: f64,
    /// Coulomb friction coefficient of the top.
    pub friction: f64,
    /// Linear RGB colour in [0, 1] (default light grey).
    #[serde(default = "default_table_colour")]
    pub colour: (f64, f64, f64),
    /// Its texture (default plain; see `simgrasp::perception::texture`).
    #[serde(default)]
    pub texture: crate::perception::texture::Texture,
}

/// What surrounds the table: drawn, not simulated (nothing collides with it). A floor whose top
/// is the world origin's height (z = 0), four walls standing on it around the table, and four legs
/// under the table's corners, so a view past the table's edge sees a room rather than a black
/// void (and, in depth, the floor at its distance rather than no reading).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Room {
    /// Whether it is drawn (default true; false: black and no depth beyond the table, as renders
    /// were before 2026-12-18).
    pub shown: bool,
    /// The floor's extent along world X and Y, centred on the origin; the walls stand at its
    /// edges, m (default 4 x 4; must hold the table).
    pub size_m: (f64, f64),
    /// The walls' height, m (default 2.6).
    pub wall_height_m: f64,
    /// The floor's linear RGB colour (default a mid grey-brown).
    pub floor_colour: (f64, f64, f64),
    /// The floor's texture (default `Noise` at 10 cm).
    pub floor_texture: crate::perception::texture::Texture,
    /// The walls' linear RGB colour (default off-white).
    pub wall_colour: (f64, f64, f64),
    /// The walls' texture (default `Noise` at 30 cm, faint).
    pub wall_texture: crate::perception::texture::Texture,
}

impl Default for Room {
    fn default() -> Self {
        use crate::perception::texture::{Pattern, Texture};
        Self {
            shown: true,
            size_m: (4.0, 4.0),
            wall_height_m: 2.6,
            floor_colour: (0.30, 0.27, 0.24),
            floor_texture: Texture {
                pattern: Pattern::Noise,
                scale_m: 0.1,
                contrast: 0.25,
                seed: 0,
            },
            wall_colour: (0.72, 0.71, 0.67),
            wall_texture: Texture {
                pattern: Pattern::Noise,
                scale_m: 0.3,
                contrast: 0.1,
                seed: 1,
            },
        }
    }
}

/// How far below the table top an object's origin counts as off the table, m.
pub const OFF_TABLE_DROP_M: f64 = 0.02;

impl Table {
    /// Whether a position (an object's origin, world, m) is off the table: more than
    /// [`OFF_TABLE_DROP_M`] below its top, or beyond its edge.
    pub fn is_off(&self, position_m: &nalgebra::Vector3<f64>) -> bool {
        let p = position_m;
        p.z < self.height_m - OFF_TABLE_DROP_M
            || p.x.abs() > self.size_m.0 / 2.0
            || p.y.abs() > self.size_m.1 / 2.0
    }
}

fn default_table_thickness() -> f64 {
    0.04
}

fn default_table_colour() -> (f64, f64, f64) {
    (0.85, 0.85, 0.82)
}

/// The geometry of an object, in its own frame (origin at its centre of volume for primitives).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A box of full side lengths along the object's X, Y, Z.
    Box {
        /// Side lengths, metres.
        size_m: (f64, f64, f64),
    },
    /// A cylinder along the object's Z.
    Cylinder {
        /// Radius, metres.
        radius_m: f64,
        /// Full height, metres.
        height_m: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, metres.
        radius_m: f64,
    },
    /// A capsule along the object's Z: a cylinder of `length_m` between two hemispheres.
    Capsule {
        /// Radius, metres.
        radius_m: f64,
        /// Distance between the hemisphere centres, metres.
        length_m: f64,
    },
    /// A triangle mesh from an OBJ file, made dynamic by convex decomposition (cached).
    Mesh {
        /// The OBJ file, relative to the scene file's folder.
        path: String,
        /// Uniform scale from file units to metres (default 1).
        #[serde(default = "one")]
        scale: f64,
    },
    /// A single-link object URDF (PyBullet's object sets): its collision mesh, and its mass,
    /// friction and colour where the scene does not give them (see `scene::urdf_object`).
    Urdf {
        /// The URDF file, relative to the scene file's folder.
        path: String,
    },
}

fn one() -> f64 {
    1.0
}

/// A position and an orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position, metres.
    pub position_m: (f64, f64, f64),
    /// Orientation as URDF rpy, radians (default none).
    #[serde(default)]
    pub rpy_rad: (f64, f64, f64),
}

/// One dynamic object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    /// Unique name.
    pub name: String,
    /// Geometry.
    pub shape: Shape,
    /// Initial pose of the object's frame in the world.
    pub pose: PoseSpec,
    /// Mass, kilograms (> 0). Required, except for a `Urdf` object, which takes its `<inertial>`
    /// mass when this is left out (left out reads as [`UNSET`] until the loader fills it in).
    #[serde(default = "unset")]
    pub mass_kg: f64,
    /// Coulomb friction coefficient (>= 0). Required, except for a `Urdf` object, which takes its
    /// `<contact><lateral_friction>` when this is left out.
    #[serde(default = "unset")]
    pub friction: f64,
    /// Restitution in [0, 1] (default 0).
    #[serde(default)]
    pub restitution: f64,
    /// Linear RGB colour in [0, 1] (default: a `Urdf` object's material colour, else a light
    /// brown).
    #[serde(default = "unset_colour")]
    pub colour: (f64, f64, f64),
    /// Its texture (default plain; see `simgrasp::perception::texture`).
    #[serde(default)]
    pub texture: crate::perception::texture::Texture,
}

/// What a left-out `mass_kg`, `friction` or `colour` reads as until the loader fills it in: a NaN
/// with a payload of its own, so a `NaN` written in the file (which parses as the standard NaN)
/// is still refused as not finite instead of taken for "left out".
pub const UNSET: f64 = f64::from_bits(0x7ff8_0000_5e75_e700);

/// Whether `value` is [`UNSET`] (bit for bit: not any NaN).
pub fn is_unset(value: f64) -> bool {
    value.to_bits() == UNSET.to_bits()
}

fn unset() -> f64 {
    UNSET
}

fn unset_colour() -> (f64, f64, f64) {
    (UNSET, UNSET, UNSET)
}

/// Where the camera is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum CameraPose {
    /// Looking from `eye_m` at `target_m`, with `up` roughly up in the image.
    LookAt {
        /// Camera centre, metres.
        eye_m: (f64, f64, f64),
        /// A point on the optical axis, metres.
        target_m: (f64, f64, f64),
        /// The world direction that points up in the image (default +Z).
        #[serde(default = "default_up")]
        up: (f64, f64, f64),
    },
    /// world_from_camera as a 4x4 row-major matrix (camera axes as in OpenCV).
    Transform {
        /// The rigid transform, rows.
        world_from_camera: [[f64; 4]; 4],
    },
}

fn default_up() -> (f64, f64, f64) {
    (0.0, 0.0, 1.0)
}

/// The camera: pose and pinhole intrinsics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Where it is and where it looks.
    pub pose: CameraPose,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point column, pixels.
    pub cx: f64,
    /// Principal point row, pixels.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Near clipping distance, metres.
    pub near_m: f64,
    /// Far clipping distance, metres.
    pub far_m: f64,
}

impl CameraSpec {
    /// The pinhole intrinsics these fields describe (the file format spells them out; the rest of
    /// simgrasp uses [`crate::perception::camera::Intrinsics`]).
    pub fn intrinsics(&self) -> crate::perception::camera::Intrinsics {
        crate::perception::camera::Intrinsics {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            width: self.width,
            height: self.height,
        }
    }
}

/// The gripper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperSpec {
    /// The URDF file, relative to the scene file's folder.
    pub urdf: String,
}

/// Trial parameters. Every field is optional in a scene file; the defaults are on each field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrialConfig {
    /// Simulated time for the objects to settle before the gripper appears, s (default 0.5).
    pub settle_s: f64,
    /// How far back along the approach axis the pre-grasp pose is, m (default 0.06).
    pub approach_distance_m: f64,
    /// Palm speed during the approach, m/s (default 0.15).
    pub approach_speed_m_s: f64,
    /// Finger speed while closing, m/s per finger (default 0.08).
    pub close_speed_m_s: f64,
    /// Longest closing phase, s (default 0.5); it ends earlier once the fingers stop.
    pub close_time_s: f64,
    /// Force limit of each finger while closing, N; `None` takes the URDF joint's effort (default).
    pub closing_effort_n: Option<f64>,
    /// How high the palm lifts, m (default 0.20).
    pub lift_height_m: f64,
    /// Palm speed during the lift, m/s (default 0.25).
    pub lift_speed_m_s: f64,
    /// Time held at the top, s (default 1.0).
    pub hold_s: f64,
    /// Physics step, s (default 1/240).
    pub dt_s: f64,
    /// Solver iterations per step (default 4).
    pub solver_iterations: usize,
    /// How far apart two shapes may be for rapier to make a (speculative) contact between
    /// them, m (default 0.002: the step's largest travel, the lift's 1 mm at its peak speed,
    /// twice over; 1 and 0.5 mm measured in docs/results.md, "Contacts, solver settings and the
    /// early stop").
    #[serde(skip_serializing_if = "TrialConfig::is_default_prediction_distance")]
    pub prediction_distance_m: f64,
    /// The natural frequency of rapier's soft contacts, Hz (default 960; 120 before 2026-12-25).
    /// rapier scales a contact's stiffness by the effective mass at its point, so a light or
    /// far-off feature touched at few points (a screwdriver's shaft) yields under a finger's
    /// squeeze: measured in docs/results.md, "Soft contacts on thin parts". Always written, so a
    /// results file of the softer physics (which has no such field) is not taken for this one.
    pub contact_frequency_hz: f64,
    /// The damping ratio of rapier's soft contacts (default 5).
    #[serde(skip_serializing_if = "TrialConfig::is_default_contact_damping")]
    pub contact_damping_ratio: f64,
    /// Fraction of the lift height the object must rise for success (default 0.75).
    pub success_lift_fraction: f64,
    /// In-hand movement above which a held object counts as slipped, m (default 0.02).
    pub slip_threshold_m: f64,
    /// A speed above which the simulation counts as unstable, m/s (default 20).
    pub runaway_speed_m_s: f64,
    /// What counts as a success at the end of the hold (default `held_after_lift`; benchmark
    /// presets set the others: `simgrasp bench --protocol`).
    #[serde(skip_serializing_if = "SuccessRule::is_default")]
    pub success_rule: SuccessRule,
    /// What a contact of the gripper with anything while approaching does (default `fails`).
    #[serde(skip_serializing_if = "ApproachContact::is_default")]
    pub approach_contact: ApproachContact,
}

/// What counts as a success at the end of a trial's hold (the failures are named as the default
/// rule names them: see `simgrasp::sim::classify`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SuccessRule {
    /// The object rose at least `success_lift_fraction` x `lift_height_m` and both fingers still
    /// touch it (simgrasp's rule).
    #[default]
    #[serde(alias = "HeldAfterLift")]
    HeldAfterLift,
    /// Exactly one object touches a finger (either) at the end, and it rose at least the success
    /// fraction of the lift (the PyBullet UR5 benchmark's "one object in finger contact after the
    /// lift").
    #[serde(alias = "OneInFingerContact")]
    OneInFingerContact,
    /// Some finger still touches the object after the lift (the retreat) and the opening is above
    /// `min_opening_fraction` of the widest (VGN's `check_success`: contact and a width above 10%
    /// of the stroke, so a hand closed on nothing is no success).
    #[serde(alias = "ContactAndOpening")]
    ContactAndOpening {
        /// The least opening at the end, as a fraction of the gripper's widest.
        min_opening_fraction: f64,
    },
}

impl SuccessRule {
    fn is_default(&self) -> bool {
        *self == SuccessRule::default()
    }
}

/// What a contact of the gripper with an object or the table while approaching does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ApproachContact {
    /// The trial ends there, `collision_on_approach` (simgrasp's and VGN's rule: a planner that
    /// checks its approach, or a controller that aborts on contact).
    #[default]
    #[serde(alias = "Fails")]
    Fails,
    /// The approach stops where the contact happened (a guarded move stopping on a force
    /// threshold) and the fingers close from there (the PyBullet UR5 benchmark has no approach
    /// check: its arm is driven down, pushing what it meets).
    #[serde(alias = "StopsApproach")]
    StopsApproach,
}

impl ApproachContact {
    fn is_default(&self) -> bool {
        *self == ApproachContact::default()
    }
}

impl TrialConfig {
    /// The default [`TrialConfig::prediction_distance_m`], m.
    pub const DEFAULT_PREDICTION_DISTANCE_M: f64 = 0.002;

    fn is_default_prediction_distance(value: &f64) -> bool {
        *value == Self::DEFAULT_PREDICTION_DISTANCE_M
    }

    /// The default [`TrialConfig::contact_frequency_hz`], Hz.
    pub const DEFAULT_CONTACT_FREQUENCY_HZ: f64 = 960.0;
    /// The default [`TrialConfig::contact_damping_ratio`].
    pub const DEFAULT_CONTACT_DAMPING_RATIO: f64 = 5.0;

    fn is_default_contact_damping(value: &f64) -> bool {
        *value == Self::DEFAULT_CONTACT_DAMPING_RATIO
    }
}

impl Default for TrialConfig {
    fn default() -> Self {
        Self {
            settle_s: 0.5,
            approach_distance_m: 0.06,
            approach_speed_m_s: 0.15,
            close_speed_m_s: 0.08,
            close_time_s: 0.5,
            closing_effort_n: None,
            lift_height_m: 0.20,
            lift_speed_m_s: 0.25,
            hold_s: 1.0,
            dt_s: 1.0 / 240.0,
            solver_iterations: 4,
            prediction_distance_m: TrialConfig::DEFAULT_PREDICTION_DISTANCE_M,
            contact_frequency_hz: TrialConfig::DEFAULT_CONTACT_FREQUENCY_HZ,
            contact_damping_ratio: TrialConfig::DEFAULT_CONTACT_DAMPING_RATIO,
            success_lift_fraction: 0.75,
            slip_threshold_m: 0.02,
            runaway_speed_m_s: 20.0,
            success_rule: SuccessRule::HeldAfterLift,
            approach_contact: ApproachContact::Fails,
        }
    }
}

/// A 7-D grasp as written in scene files and on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspSpec {
    /// Tool-frame origin (midway between the fingertips), world, metres.
    pub position_m: (f64, f64, f64),
    /// Tool-frame orientation as URDF rpy, radians; roll = pi points the approach straight down.
    pub rpy_rad: (f64, f64, f64),
    /// Distance between the fingertips at the start, metres.
    pub opening_m: f64,
}

impl GraspSpec {
    /// The grasp as a `Pose7`.
    pub fn pose7(&self) -> crate::grasp::Pose7 {
        let (x, y, z) = self.position_m;
        let (r, p, w) = self.rpy_rad;
        crate::grasp::Pose7::new(
            nalgebra::Vector3::new(x, y, z),
            crate::util::frames::rotation_from_rpy(r, p, w),
            self.opening_m,
        )
    }
}

/// A reference grasp and what it must do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceGrasp {
    /// Unique snake_case name.
    pub name: String,
    /// The outcome it must produce.
    pub expected: OutcomeKind,
    /// The grasp.
    pub pose: GraspSpec,
}
