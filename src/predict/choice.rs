//! Which predictor a run uses, as the command line names it: `--predictor KIND`, or (in builds
//! with libtorch) a `--model` file read as its flags say. [`PredictorFlags`] is the `clap::Args`
//! group `trial`, `batch`, `bench` and `cornell-eval` flatten; [`PredictorFlags::load`] builds
//! the predictor, so the binary never needs to know which kinds exist.

use super::{AnalyticPredictor, CenterPredictor, Predictor};
use crate::util::error::Result;

/// A predictor by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PredictorKind {
    /// A fixed rectangle at the image centre: the chance row.
    Center,
    /// A depth-geometry baseline: the blob above the support surface, grasped across its minor axis.
    Analytic,
    /// The committed learned predictor: the RGB-D GG-CNN of models/ggcnn-rgbd-synth, its quality
    /// peaks at least 5 px apart, each rectangle followed by itself opened to the gripper's widest
    /// (models/README.md). The default of `trial` and `batch`.
    #[cfg(feature = "torch")]
    Learned,
}

impl PredictorKind {
    /// The default of the commands that run the closed loop (`trial`, `batch`): the learned
    /// predictor in builds with libtorch, the analytic one without.
    #[cfg(feature = "torch")]
    pub const LOOP_DEFAULT: Self = Self::Learned;
    /// The default of the commands that run the closed loop (`trial`, `batch`): the learned
    /// predictor in builds with libtorch, the analytic one without.
    #[cfg(not(feature = "torch"))]
    pub const LOOP_DEFAULT: Self = Self::Analytic;
}

/// The predictor flags: a kind, or a model file and how to read it.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct PredictorFlags {
    /// The predictor (default: learned for `trial` and `batch` in builds with libtorch, else
    /// analytic).
    #[arg(long, value_enum)]
    pub predictor: Option<PredictorKind>,
    /// A learned predictor instead of --predictor: a checkpoint folder made by `simgrasp train`,
    /// or a TorchScript file (input [1, 4, H, W]: RGB in [0, 1] and depth in metres; output
    /// [N, 5] rectangles or grasp maps; the contract is in docs/file-formats.md).
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "CKPT_DIR|FILE", conflicts_with = "predictor")]
    pub model: Option<std::path::PathBuf>,
    /// How the model's input is made and its maps are read.
    #[cfg(feature = "torch")]
    #[command(flatten)]
    pub model_flags: super::learned::ModelFlags,
}

impl PredictorFlags {
    /// Adds the model file or folder read (`--model`), when one is given, to `plan`.
    pub fn plan_reads(&self, plan: &mut crate::util::distinct::PathPlan) {
        #[cfg(feature = "torch")]
        plan.reads("--model", self.model.as_deref());
        #[cfg(not(feature = "torch"))]
        let _ = plan;
    }

    /// The kind named, else `default`.
    pub fn kind(&self, default: PredictorKind) -> PredictorKind {
        self.predictor.unwrap_or(default)
    }

    /// The first predictor flag given (`--predictor` or `--model`), for a run that must refuse
    /// them (clap cannot put a flattened group with a nested one into a conflict).
    pub fn given(&self) -> Option<&'static str> {
        if self.predictor.is_some() {
            Some("--predictor")
        } else if self.model_path().is_some() {
            Some("--model")
        } else {
            None
        }
    }

    /// Refuses the predictor flags when `other` (a flag that replaces the predictor) is given.
    pub fn refuse_with(&self, other: &str, other_given: bool) -> Result<()> {
        match self.given() {
            Some(flag) if other_given => Err(crate::util::error::Error::invalid(
                flag,
                format!("cannot be used with {other}, which replaces the predictor"),
            )),
            _ => Ok(()),
        }
    }

    /// The model file given, if any (always `None` in builds without libtorch).
    pub fn model_path(&self) -> Option<&std::path::Path> {
        #[cfg(feature = "torch")]
        return self.model.as_deref();
        #[cfg(not(feature = "torch"))]
        None
    }

    /// The predictor the flags name (`default` when they name none), loaded; a model file runs
    /// where libtorch finds a device. Flags that only a model file or a map network reads are
    /// refused when neither is loaded.
    pub fn load(&self, default: PredictorKind) -> Result<Box<dyn Predictor>> {
        #[cfg(feature = "torch")]
        {
            use super::learned::{LoadedModel, learned_default};
            use crate::util::error::Error;
            let flags = &self.model_flags;
            if let Some(path) = &self.model {
                let spec = flags.spec(path, crate::util::torch::DeviceRequest::Auto, false);
                let network = LoadedModel::load(&spec)?.into_predictor();
                return Ok(if flags.widest_too {
                    Box::new(super::WidestToo::new(network))
                } else {
                    network
                });
            }
            let kind = self.kind(default);
            if kind == PredictorKind::Learned && !flags.widest_too {
                return learned_default(flags.script_input(), flags.reading());
            }
            if let Some((flag, applies)) = flags.model_only_flag() {
                return Err(Error::invalid(
                    flag,
                    format!("applies to {applies}; none was given"),
                ));
            }
            if let Some(flag) = flags.map_flag() {
                return Err(Error::invalid(
                    flag,
                    "applies to a map network (a --model, or --predictor learned); none was given",
                ));
            }
        }
        Ok(match self.kind(default) {
            PredictorKind::Center => Box::new(CenterPredictor::default()),
            PredictorKind::Analytic => Box::new(AnalyticPredictor::default()),
            #[cfg(feature = "torch")]
            PredictorKind::Learned => unreachable!("loaded above"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_named_kind_is_built_and_the_default_fills_in() {
        let none = PredictorFlags::default();
        assert_eq!(none.load(PredictorKind::Center).unwrap().name(), "center");
        // The model fields exist only in builds with libtorch.
        #[allow(clippy::needless_update)]
        let analytic = PredictorFlags {
            predictor: Some(PredictorKind::Analytic),
            ..Default::default()
        };
        assert_eq!(
            analytic.load(PredictorKind::Center).unwrap().name(),
            AnalyticPredictor::default().name()
        );
    }

    #[cfg(feature = "torch")]
    #[test]
    fn map_flags_without_a_map_network_are_refused() {
        let distance = crate::predict::learned::ModelFlags {
            peak_distance: Some(3),
            ..Default::default()
        };
        let threshold = crate::predict::learned::ModelFlags {
            peak_threshold: Some(0.05),
            ..Default::default()
        };
        for (model_flags, name) in [
            (distance, "--peak-distance"),
            (threshold, "--peak-threshold"),
        ] {
            let flags = PredictorFlags {
                predictor: Some(PredictorKind::Analytic),
                model_flags,
                ..Default::default()
            };
            let error = flags
                .load(PredictorKind::Analytic)
                .err()
                .unwrap()
                .to_string();
            assert!(error.contains(name), "{error}");
        }
    }
}
