//! Perturbation policies: seeded variations of a scene, so a batch tests a predictor on more than
//! one exact arrangement. Each trial draws from its own seed; `simgrasp trial --scene S --perturb
//! POLICY --seed SEED` rebuilds the same scene bit for bit.
//!
//! - `none`: the scene as written.
//! - `standard`: every object moved by up to +-1 cm in X and Y and turned by up to +-15 degrees
//!   about the vertical; its friction and its mass each scaled by a factor in [0.8, 1.2]; the
//!   camera's eye (look-at cameras) or position (transform cameras) moved by up to +-1 cm on each
//!   axis. All uniform.

use crate::error::{Error, Result};
use crate::frames::rotation_from_rpy;
use crate::rng::SplitMix64;
use crate::scene::{CameraPose, LoadedScene, check_scene_in_view};
use nalgebra::{UnitQuaternion, Vector3};

/// A perturbation policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerturbPolicy {
    /// No change.
    None,
    /// The documented standard jitter.
    Standard,
}

impl std::str::FromStr for PerturbPolicy {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "none" => Ok(PerturbPolicy::None),
            "standard" => Ok(PerturbPolicy::Standard),
            other => Err(Error::invalid(
                "perturb",
                format!("`{other}` is not a policy: expected `none` or `standard`"),
            )),
        }
    }
}

impl PerturbPolicy {
    /// The policy's name.
    pub fn as_str(self) -> &'static str {
        match self {
            PerturbPolicy::None => "none",
            PerturbPolicy::Standard => "standard",
        }
    }
}

/// The scene varied by `policy` with `seed` (checked again, so a variation that breaks the scene's
/// rules is an error naming the field).
pub fn perturb(scene: &LoadedScene, policy: PerturbPolicy, seed: u64) -> Result<LoadedScene> {
    if policy == PerturbPolicy::None {
        return Ok(scene.clone());
    }
    let mut rng = SplitMix64::new(seed);
    let mut u = move |lo: f64, hi: f64| lo + (hi - lo) * rng.unit_f64();
    let mut s = scene.scene.clone();
    for object in &mut s.objects {
        let (x, y, z) = object.pose.position_m;
        object.pose.position_m = (x + u(-0.01, 0.01), y + u(-0.01, 0.01), z);
        let (r, p, w) = object.pose.rpy_rad;
        let turned =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), u(-15f64, 15f64).to_radians())
                * rotation_from_rpy(r, p, w);
        object.pose.rpy_rad = turned.euler_angles();
        object.friction *= u(0.8, 1.2);
        object.mass_kg *= u(0.8, 1.2);
    }
    match &mut s
        .view_spec_mut(scene.view)
        .expect("a loaded scene has its selected view")
        .pose
    {
        CameraPose::LookAt { eye_m, .. } => {
            *eye_m = (
                eye_m.0 + u(-0.01, 0.01),
                eye_m.1 + u(-0.01, 0.01),
                eye_m.2 + u(-0.01, 0.01),
            );
        }
        CameraPose::Transform { world_from_camera } => {
            for row in world_from_camera.iter_mut().take(3) {
                row[3] += u(-0.01, 0.01);
            }
        }
    }
    check_scene_in_view(&scene.path, s, scene.view)
}

/// A trial's seed from the batch seed, the scene's name and the trial's index (FNV-1a of the name,
/// mixed by SplitMix64): stable across runs, machines and shard layouts.
pub fn trial_seed(batch_seed: u64, scene_name: &str, index: usize) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in scene_name.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    SplitMix64::new(batch_seed ^ h ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)).next_u64()
}
