//! What determines a batch trial's result besides its scene name, index and seed. Every record
//! carries these settings and a hash of them, so one results file holds one batch: resuming with
//! other settings, or merging files made with other settings, is refused naming the first setting
//! that differs (a scene or gripper edited since, another `--seed`, `--perturb`, predictor, model,
//! view or projection setting).
//!
//! Two kinds of setting: the batch's (seed, perturbation, predictor fingerprint, view, projection),
//! the same for every record of a file; and a scene's (its content hash and its gripper's), the same
//! for every record of that scene. Records of scenes a resumed run does not include are left alone.

use super::perturb::PerturbPolicy;
use crate::grasp::ProjectionConfig;
use crate::scene::View;
use serde::{Deserialize, Serialize};

/// The settings a trial record was made with (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSettings {
    /// The batch seed the trial seeds derive from.
    pub batch_seed: u64,
    /// How each trial varies its scene.
    pub policy: PerturbPolicy,
    /// The predictor's fingerprint ([`crate::predict::Predictor::fingerprint`]).
    pub predictor: String,
    /// The view the scenes are rendered from.
    pub view: View,
    /// The 5-D -> 7-D projection's settings, the approach among them.
    pub projection: ProjectionConfig,
    /// How many rectangles the projection screens per trial (`--screen`; absent, 1, in records
    /// without screening, so their hashes are what they were).
    #[serde(default = "no_screening", skip_serializing_if = "is_no_screening")]
    pub screen: usize,
    /// The scene's content hash ([`crate::scene::LoadedScene::content_hash`]).
    pub scene_hash: String,
    /// Its gripper's ([`crate::gripper::content_hash`]).
    pub gripper_hash: String,
}

fn no_screening() -> usize {
    1
}

fn is_no_screening(screen: &usize) -> bool {
    *screen == 1
}

impl TrialSettings {
    /// FNV-1a of the settings' JSON, as hex.
    pub fn hash(&self) -> String {
        crate::util::jsonl::settings_hash(self)
    }

    /// [`TrialSettings::hash`] of these settings with the predictor's weights hash masked
    /// ([`crate::predict::without_weights`]): equal for two trials that differ only in the weights.
    pub fn hash_but_weights(&self) -> String {
        let mut masked = self.clone();
        masked.predictor = crate::predict::without_weights(&self.predictor);
        masked.hash()
    }

    /// The first batch setting that differs from `other`'s, and, when `same_scene`, the first scene
    /// setting: `(name, this value, the other's)`.
    pub fn first_difference(
        &self,
        other: &TrialSettings,
        same_scene: bool,
    ) -> Option<(String, String, String)> {
        let skip: &[&str] = if same_scene {
            &[]
        } else {
            &["scene_hash", "gripper_hash"]
        };
        crate::util::jsonl::first_difference(self, other, skip)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> TrialSettings {
        TrialSettings {
            batch_seed: 0,
            policy: PerturbPolicy::Standard,
            predictor: "analytic".into(),
            view: View::Top,
            projection: ProjectionConfig::default(),
            screen: 1,
            scene_hash: "00000000000000aa".into(),
            gripper_hash: "00000000000000bb".into(),
        }
    }

    #[test]
    fn the_first_difference_is_named_with_its_path() {
        let a = settings();
        assert_eq!(a.first_difference(&a.clone(), true), None);
        let mut b = a.clone();
        b.projection.approach = crate::grasp::Approach::OpticalAxis;
        assert_eq!(
            a.first_difference(&b, true),
            Some((
                "projection.approach".into(),
                "\"support-normal\"".into(),
                "\"optical-axis\"".into()
            ))
        );
        let mut c = a.clone();
        c.scene_hash = "00000000000000cc".into();
        assert_eq!(a.first_difference(&c, false), None);
        assert_eq!(
            a.first_difference(&c, true).map(|d| d.0),
            Some("scene_hash".to_string())
        );
        assert_ne!(a.hash(), c.hash());
        assert_eq!(a.hash(), settings().hash());
    }
}

/// The batch a record belongs to: its trials per scene and scene count (not its shard, so a
/// sharded run's records are the unsharded run's, trial for trial).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BatchPlan {
    /// Trials per scene.
    pub trials_per_scene: usize,
    /// Scenes in the library.
    pub scenes: usize,
}
