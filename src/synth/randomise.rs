//! The randomised scenes behind a synthetic image: a scene of the library, varied within these
//! ranges (all uniform, all from the image's seed):
//!
//! - which scene: any of the library's, equally likely;
//! - every object: moved by up to ±3 cm in X and Y, turned by any angle about the vertical,
//!   friction scaled by [0.7, 1.3], mass by [0.8, 1.2], colour each channel in [0.05, 0.95];
//! - the camera: its eye (look-at cameras) or position (transform cameras) moved by up to ±3 cm
//!   on each axis.

use crate::error::Result;
use crate::frames::rotation_from_rpy;
use crate::rng::SplitMix64;
use crate::scene::{CameraPose, LoadedScene, check_scene_in_view};
use nalgebra::{UnitQuaternion, Vector3};

/// The scene of the library an image seed picks, and that scene randomised.
pub fn randomised_scene(library: &[LoadedScene], seed: u64) -> Result<(usize, LoadedScene)> {
    let mut rng = SplitMix64::new(seed);
    let which = rng.below(library.len() as u64) as usize;
    let base = &library[which];
    let mut u = move |lo: f64, hi: f64| lo + (hi - lo) * rng.unit_f64();
    let mut s = base.scene.clone();
    for object in &mut s.objects {
        let (x, y, z) = object.pose.position_m;
        object.pose.position_m = (x + u(-0.03, 0.03), y + u(-0.03, 0.03), z);
        let (r, p, w) = object.pose.rpy_rad;
        let turned = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            u(-std::f64::consts::PI, std::f64::consts::PI),
        ) * rotation_from_rpy(r, p, w);
        object.pose.rpy_rad = turned.euler_angles();
        object.friction *= u(0.7, 1.3);
        object.mass_kg *= u(0.8, 1.2);
        object.colour = (u(0.05, 0.95), u(0.05, 0.95), u(0.05, 0.95));
    }
    match &mut s
        .view_spec_mut(base.view)
        .expect("a loaded scene has its selected view")
        .pose
    {
        CameraPose::LookAt { eye_m, .. } => {
            *eye_m = (
                eye_m.0 + u(-0.03, 0.03),
                eye_m.1 + u(-0.03, 0.03),
                eye_m.2 + u(-0.03, 0.03),
            );
        }
        CameraPose::Transform { world_from_camera } => {
            for row in world_from_camera.iter_mut().take(3) {
                row[3] += u(-0.03, 0.03);
            }
        }
    }
    Ok((which, check_scene_in_view(&base.path, s, base.view)?))
}
