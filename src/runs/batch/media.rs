//! What a batch shows of a trial besides its record: the input image with the tried rectangle
//! drawn on it and the replay GIF (`batch --videos DIR`, `batch --html`), made by running the
//! recorded trial again from its seed (the closed loop is deterministic, so the rerun is the same
//! trial; each rerun is checked against the record, and a mismatch is reported, never hidden).

use super::perturb::perturb;
use super::run::TrialRecord;
use crate::gripper::GripperModel;
use crate::predict::Predictor;
use crate::runs::closed_loop::{ClosedLoopConfig, ClosedLoopResult, run_closed_loop};
use crate::scene::LoadedScene;
use crate::sim::TrialMeshes;
use crate::util::error::{Error, Result};
use std::path::{Path, PathBuf};

/// One trial's pictures.
#[derive(Debug, Clone)]
pub struct TrialMedia {
    /// The file stem (`SCENE_INDEX`, e.g. `mug_007`).
    pub stem: String,
    /// The input image with the tried rectangle drawn on it, PNG bytes.
    pub input_png: Vec<u8>,
    /// The replay, GIF bytes (`None` when no trial ran: the projection refused the rectangle, or
    /// the predictor proposed none).
    pub replay_gif: Option<Vec<u8>>,
    /// Whether the rerun came to the record's outcome (`None` for media read back from files).
    pub reproduced: Option<bool>,
}

/// The file stem of a record's media: its scene (characters outside `[A-Za-z0-9_-]` as `_`) and
/// its index, three digits.
pub fn media_stem(record: &TrialRecord) -> String {
    format!(
        "{}_{:03}",
        crate::util::fsutil::safe_name(&record.scene),
        record.index
    )
}

/// Reruns `record`'s trial (`scene` in the batch's view) and returns it with the perturbed scene
/// it ran in.
pub fn rerun_trial(
    scene: &LoadedScene,
    gripper: &GripperModel,
    predictor: &dyn Predictor,
    record: &TrialRecord,
    loop_config: &ClosedLoopConfig,
) -> Result<(LoadedScene, ClosedLoopResult)> {
    let varied = perturb(scene, record.policy, record.seed)?;
    let config = ClosedLoopConfig {
        top_k: 1,
        ..*loop_config
    };
    let result = run_closed_loop(&varied, gripper, predictor, &config)?;
    Ok((varied, result))
}

/// The media of `record` from its rerun (see [`rerun_trial`]) in `varied`, whose bodies `meshes`
/// holds.
pub fn trial_media(
    varied: &LoadedScene,
    meshes: &TrialMeshes,
    record: &TrialRecord,
    result: &ClosedLoopResult,
) -> Result<TrialMedia> {
    let attempt = result.attempts.first();
    let tried: Vec<_> = attempt.map(|a| a.rectangle).into_iter().collect();
    let input_png = crate::util::fsutil::png_bytes(&crate::grasp::overlay::overlay(
        &result.rgbd.rgb,
        &[],
        &[],
        &tried,
        1,
    ))?;
    let replay_gif = match attempt.map(|a| a.replay(meshes, varied)).transpose()? {
        Some(Some(replay)) => Some(replay.gif()?),
        _ => None,
    };
    let outcome = attempt.map_or(crate::grasp::outcome::OutcomeKind::NoGrasp, |a| a.outcome());
    Ok(TrialMedia {
        stem: media_stem(record),
        input_png,
        replay_gif,
        reproduced: Some(outcome == record.outcome),
    })
}

impl TrialMedia {
    /// The files it is written as in `dir`: `STEM_input.png` and `STEM.gif`.
    pub fn paths(dir: &Path, stem: &str) -> (PathBuf, PathBuf) {
        (
            dir.join(format!("{stem}_input.png")),
            dir.join(format!("{stem}.gif")),
        )
    }

    /// Writes it into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        crate::util::fsutil::create_dir_all(dir)?;
        let (input, gif) = Self::paths(dir, &self.stem);
        crate::util::fsutil::write_atomic(&input, &self.input_png)?;
        if let Some(bytes) = &self.replay_gif {
            crate::util::fsutil::write_atomic(&gif, bytes)?;
        }
        Ok(())
    }

    /// Reads what `write` wrote for `stem` in any of `dirs` (the first that has its input
    /// image); `None` when none has.
    pub fn find(dirs: &[PathBuf], stem: &str) -> Result<Option<TrialMedia>> {
        for dir in dirs {
            let (input, gif) = Self::paths(dir, stem);
            if !input.exists() {
                continue;
            }
            let read = |p: &Path| {
                std::fs::read(p).map_err(|e| Error::Io {
                    path: p.to_path_buf(),
                    cause: e,
                })
            };
            return Ok(Some(TrialMedia {
                stem: stem.to_string(),
                input_png: read(&input)?,
                replay_gif: if gif.exists() {
                    Some(read(&gif)?)
                } else {
                    None
                },
                reproduced: None,
            }));
        }
        Ok(None)
    }
}
