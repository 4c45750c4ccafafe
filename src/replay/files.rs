//! One trial's replay files, as `trial` writes them ([`ReplayFiles`], a `clap::Args` group): the
//! animated GIF (`--video`) and, in builds with the `rerun` feature, the Rerun recording
//! (`--rerun`).

use crate::grasp::{Grasp5, Pose7};
use crate::gripper::GripperModel;
use crate::perception::rgbd::Rgbd;
use crate::scene::LoadedScene;
use crate::sim::{TrialMeshes, TrialSample};
use crate::util::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The replay files of one trial.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ReplayFiles {
    /// Write the trial's replay here as an animated GIF: the scene's camera and a side view, every
    /// 1/30 s of simulated time, the gripper drawn (without a given grasp: the first attempt that
    /// ran a trial).
    #[arg(long, value_name = "FILE")]
    pub video: Option<PathBuf>,
    /// Record the trial for the Rerun viewer (meshes and poses over time, the camera with its RGB-D
    /// image and the rectangle, the grasp pose, grip force, object height and finger opening; see
    /// docs/replays.md). Needs the `rerun` cargo feature (a build without it refuses the flag,
    /// saying so).
    #[arg(long, value_name = "FILE.rrd", value_parser = rerun_path)]
    pub rerun: Option<PathBuf>,
}

/// `--rerun`'s value: the path, in a build with the `rerun` feature; otherwise refused at parse
/// time (exit 2), naming the feature and how to build it, rather than clap's "unexpected argument".
pub fn rerun_path(value: &str) -> std::result::Result<PathBuf, String> {
    if cfg!(feature = "rerun") {
        Ok(PathBuf::from(value))
    } else {
        Err(
            "this simgrasp was built without the `rerun` cargo feature, which writes Rerun \
             recordings: build it with `cargo build --release --features rerun`"
                .to_string(),
        )
    }
}

/// One trial to write the replay files of.
#[derive(Clone, Copy)]
pub struct ReplayedTrial<'a> {
    /// The scene it ran in (perturbed, when it was).
    pub scene: &'a LoadedScene,
    /// Its gripper.
    pub gripper: &'a GripperModel,
    /// The grasp tried.
    pub grasp: &'a Pose7,
    /// Its samples, 1/60 s apart.
    pub samples: &'a [TrialSample],
    /// What the predictor saw and the rectangle it tried (the closed loop).
    pub input: Option<(&'a Rgbd, &'a Grasp5)>,
    /// Its replay GIF when it was already drawn (copied, not drawn again).
    pub drawn: Option<&'a Path>,
}

impl ReplayFiles {
    /// The Rerun recording's path, when given (only a build with the feature accepts one).
    pub fn rerun_path(&self) -> Option<&Path> {
        self.rerun.as_deref()
    }

    /// Whether any file is asked for.
    pub fn is_empty(&self) -> bool {
        self.video.is_none() && self.rerun_path().is_none()
    }

    /// The files asked for, each with its flag.
    pub fn paths(&self) -> Vec<(&'static str, &Path)> {
        let video = self.video.as_deref().map(|p| ("--video", p));
        video
            .into_iter()
            .chain(self.rerun_path().map(|p| ("--rerun", p)))
            .collect()
    }

    /// Writes the files asked for of `trial`; what was written, one line each.
    pub fn write(&self, trial: &ReplayedTrial) -> Result<Vec<String>> {
        let mut written = Vec::new();
        if self.is_empty() {
            return Ok(written);
        }
        if trial.samples.is_empty() && trial.drawn.is_none() {
            // An unreachable grasp ends before the gripper moves: nothing to replay.
            let asked: Vec<&str> = self.paths().iter().map(|(flag, _)| *flag).collect();
            written.push(format!(
                "no {} written: the trial ended before the gripper moved (no frame to show)",
                asked.join(" or ")
            ));
            return Ok(written);
        }
        let meshes = TrialMeshes::new(trial.scene, trial.gripper)?;
        if let Some(path) = &self.video {
            let gif = match trial.drawn {
                Some(drawn) => std::fs::read(drawn).map_err(|e| Error::io(drawn, e))?,
                None => super::render_replay(&meshes, trial.scene, trial.samples, trial.grasp, 0)?
                    .gif()?,
            };
            crate::util::fsutil::write_atomic(path, &gif)?;
            written.push(format!("replay written to {}", path.display()));
        }
        #[cfg(feature = "rerun")]
        if let Some(path) = &self.rerun {
            super::record_rerun(
                path,
                &super::RerunTrial {
                    name: &trial.scene.scene.name,
                    meshes: &meshes,
                    scene: trial.scene,
                    input: trial.input,
                    grasp: trial.grasp,
                    samples: trial.samples,
                    focus: 0,
                },
            )?;
            written.push(format!("Rerun recording written to {}", path.display()));
        }
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A build with the feature takes the path; one without names the feature and the build.
    #[test]
    fn the_rerun_flag_says_which_feature_it_needs() {
        let got = rerun_path("t.rrd");
        if cfg!(feature = "rerun") {
            assert_eq!(got, Ok(PathBuf::from("t.rrd")));
        } else {
            let err = got.unwrap_err();
            assert!(
                err.contains("`cargo build --release --features rerun`"),
                "{err}"
            );
        }
    }
}
