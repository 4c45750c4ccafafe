//! Seeded variations of a scene, the one mechanism behind `batch`'s perturbations and `synth`'s
//! randomised scenes: every object moved in X and Y and turned about the vertical, its friction and
//! mass scaled, optionally recoloured, and the selected view's camera moved; all uniform, drawn in
//! that order (per object: x, y, yaw, friction, mass, colour r, g, b; then the camera's x, y, z), so a
//! seed fixes the scene bit for bit. The varied scene is checked again, so a variation that breaks
//! a scene's rules is an error naming the field.

use super::load::{LoadedScene, check_scene_in_view};
use super::schema::CameraPose;
use crate::util::error::Result;
use crate::util::frames::rotation_from_rpy;
use crate::util::rng::SplitMix64;
use nalgebra::{UnitQuaternion, Vector3};

/// The ranges of a variation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variation {
    /// Largest move of each object along X and along Y, m.
    pub position_m: f64,
    /// Largest turn of each object about the vertical, radians.
    pub yaw_rad: f64,
    /// The range friction is scaled by.
    pub friction_scale: (f64, f64),
    /// The range mass is scaled by.
    pub mass_scale: (f64, f64),
    /// The range of each colour channel, when objects are recoloured.
    pub colour: Option<(f64, f64)>,
    /// Largest move of the camera's eye (look-at) or position (transform) on each axis, m.
    pub camera_m: f64,
}

impl Variation {
    /// `batch --perturb standard`: +-1 cm, +-15 degrees, friction and mass x[0.8, 1.2], camera
    /// +-1 cm, colours kept.
    pub const STANDARD: Variation = Variation {
        position_m: 0.01,
        yaw_rad: 15.0 * std::f64::consts::PI / 180.0,
        friction_scale: (0.8, 1.2),
        mass_scale: (0.8, 1.2),
        colour: None,
        camera_m: 0.01,
    };

    /// `synth`'s randomised scenes: +-3 cm, any turn, friction x[0.7, 1.3], mass x[0.8, 1.2],
    /// colours in [0.05, 0.95], camera +-3 cm.
    pub const SYNTH: Variation = Variation {
        position_m: 0.03,
        yaw_rad: std::f64::consts::PI,
        friction_scale: (0.7, 1.3),
        mass_scale: (0.8, 1.2),
        colour: Some((0.05, 0.95)),
        camera_m: 0.03,
    };
}

/// `scene` varied by `variation`, drawing from `rng` (see the module docs).
pub fn vary(
    scene: &LoadedScene,
    variation: &Variation,
    rng: &mut SplitMix64,
) -> Result<LoadedScene> {
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.unit_f64();
    let v = variation;
    let mut s = scene.scene.clone();
    for object in &mut s.objects {
        let (x, y, z) = object.pose.position_m;
        object.pose.position_m = (
            x + u(-v.position_m, v.position_m),
            y + u(-v.position_m, v.position_m),
            z,
        );
        let (r, p, w) = object.pose.rpy_rad;
        let turned = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), u(-v.yaw_rad, v.yaw_rad))
            * rotation_from_rpy(r, p, w);
        object.pose.rpy_rad = turned.euler_angles();
        object.friction *= u(v.friction_scale.0, v.friction_scale.1);
        object.mass_kg *= u(v.mass_scale.0, v.mass_scale.1);
        if let Some((lo, hi)) = v.colour {
            object.colour = (u(lo, hi), u(lo, hi), u(lo, hi));
        }
    }
    let c = v.camera_m;
    match &mut s
        .view_spec_mut(scene.view)
        .expect("a loaded scene has its selected view")
        .pose
    {
        CameraPose::LookAt { eye_m, .. } => {
            *eye_m = (eye_m.0 + u(-c, c), eye_m.1 + u(-c, c), eye_m.2 + u(-c, c));
        }
        CameraPose::Transform { world_from_camera } => {
            for row in world_from_camera.iter_mut().take(3) {
                row[3] += u(-c, c);
            }
        }
    }
    let mut varied = check_scene_in_view(&scene.path, s, scene.view)?;
    // A gripper given on the command line stays (`LoadedScene::with_gripper`).
    varied.gripper_urdf = scene.gripper_urdf.clone();
    Ok(varied)
}
