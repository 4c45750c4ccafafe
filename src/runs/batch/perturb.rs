//! Perturbation policies: seeded variations of a scene, so a batch tests a predictor on more than
//! one exact arrangement. Each trial draws from its own seed; `simgrasp trial --scene S --perturb
//! POLICY --seed SEED` rebuilds the same scene bit for bit.
//!
//! - `none`: the scene as written.
//! - `standard`: every object moved by up to +-1 cm in X and Y and turned by up to +-15 degrees
//!   about the vertical; its friction and its mass each scaled by a factor in [0.8, 1.2]; the
//!   camera's eye (look-at cameras) or position (transform cameras) moved by up to +-1 cm on each
//!   axis. All uniform ([`Variation::STANDARD`], applied by `scene::vary`).

use crate::scene::{LoadedScene, Variation, vary};
use crate::util::error::{Error, Result};
use crate::util::rng::SplitMix64;

/// A perturbation policy.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum PerturbPolicy {
    /// The scene as written.
    None,
    /// Objects +-1 cm and +-15 degrees, friction and mass x[0.8, 1.2], the camera +-1 cm.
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
    match policy {
        PerturbPolicy::None => Ok(scene.clone()),
        PerturbPolicy::Standard => vary(scene, &Variation::STANDARD, &mut SplitMix64::new(seed)),
    }
}

/// A trial's seed from the batch seed, the scene's name and the trial's index (FNV-1a of the name,
/// mixed by SplitMix64): stable across runs, machines and shard layouts.
pub fn trial_seed(batch_seed: u64, scene_name: &str, index: usize) -> u64 {
    crate::util::rng::derive_seed(
        batch_seed ^ crate::util::rng::fnv1a(scene_name.bytes()),
        &[index as u64],
    )
}
