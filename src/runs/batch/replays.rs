//! `batch --videos`, `--rerun` and the pictures `--html` shows: the chosen trials (the failed
//! ones, or all) each run again from its seed, drawn and recorded, in parallel.

use super::media::{TrialMedia, rerun_trial, trial_media};
use super::run::{BatchConfig, TrialRecord};
use crate::gripper::GripperModel;
use crate::predict::Predictor;
use crate::scene::LoadedScene;
use crate::util::error::Result;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// Which trials' media to make and where they go.
#[derive(Debug, Clone, Copy, Default)]
pub struct MediaRequest<'a> {
    /// Write each trial's `STEM_input.png` and `STEM.gif` here.
    pub videos: Option<&'a Path>,
    /// Write each trial's Rerun recording (`STEM.rrd`) here (a build with the `rerun` feature).
    pub rerun: Option<&'a Path>,
    /// Every trial, not only the failed ones.
    pub all: bool,
    /// Return the media (for the HTML page), not only write them.
    pub keep: bool,
}

impl MediaRequest<'_> {
    /// Whether it asks for anything.
    pub fn is_empty(&self) -> bool {
        self.videos.is_none() && self.rerun.is_none() && !self.keep
    }

    /// The records whose media it asks for.
    pub fn chosen<'r>(&self, records: &'r [TrialRecord]) -> Vec<&'r TrialRecord> {
        if self.is_empty() {
            return Vec::new();
        }
        records.iter().filter(|r| self.all || !r.success).collect()
    }
}

/// Makes the media `request` asks for of `records`' trials, reran in `scenes` (in the batch's
/// view) with `predictor` and `config`; returns them by stem when `request.keep`. A rerun that
/// does not come to its record's outcome is warned of, never hidden. `on_done` per trial.
pub fn batch_media(
    scenes: &[LoadedScene],
    grippers: &[GripperModel],
    predictor: &dyn Predictor,
    config: &BatchConfig,
    records: &[TrialRecord],
    request: &MediaRequest,
    on_done: &(dyn Fn() + Sync),
) -> Result<HashMap<String, TrialMedia>> {
    if request.is_empty() {
        return Ok(HashMap::new());
    }
    for dir in request.videos.iter().chain(request.rerun.iter()) {
        crate::util::fsutil::create_dir_all(dir)?;
    }
    let made = request
        .chosen(records)
        .par_iter()
        .map(|record| -> Result<Option<(String, TrialMedia)>> {
            let Some(s) = scenes.iter().position(|s| s.scene.name == record.scene) else {
                return Ok(None);
            };
            let (varied, result) =
                rerun_trial(&scenes[s], &grippers[s], predictor, record, &config.loop_config)?;
            let meshes = crate::sim::TrialMeshes::new(&varied, &grippers[s])?;
            let media = trial_media(&varied, &meshes, record, &result)?;
            if media.reproduced == Some(false) {
                tracing::warn!(
                    "{} #{} did not come to its recorded outcome ({}) when run again for its pictures",
                    record.scene,
                    record.index,
                    record.outcome
                );
            }
            if let Some(dir) = request.videos {
                media.write(dir)?;
            }
            #[cfg(feature = "rerun")]
            if let (Some(dir), Some(a)) = (request.rerun, result.attempts.first())
                && let (Some(p), Some(_)) = (&a.projection, &a.trial)
            {
                crate::replay::record_rerun(
                    &dir.join(format!("{}.rrd", media.stem)),
                    &crate::replay::RerunTrial {
                        name: &media.stem,
                        meshes: &meshes,
                        scene: &varied,
                        input: Some((&result.rgbd, &a.rectangle)),
                        grasp: &p.pose,
                        samples: &a.samples,
                        focus: 0,
                    },
                )?;
            }
            on_done();
            Ok(request.keep.then(|| (media.stem.clone(), media)))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(made.into_iter().flatten().collect())
}

/// The media of `records`' failed trials that `batch --videos` wrote into any of `dirs` (for
/// `merge --html`), by stem; a trial without files is left out.
pub fn find_failed_media(
    dirs: &[std::path::PathBuf],
    records: &[TrialRecord],
) -> Result<HashMap<String, TrialMedia>> {
    let mut media = HashMap::new();
    for r in records.iter().filter(|r| !r.success) {
        let stem = super::media::media_stem(r);
        if let Some(m) = TrialMedia::find(dirs, &stem)? {
            media.insert(stem, m);
        }
    }
    Ok(media)
}
