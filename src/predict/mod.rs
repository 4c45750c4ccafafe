//! Grasp predictors: the [`Predictor`] trait every stage downstream takes, and the non-learned
//! baselines (`center`, the chance row; `analytic`, a depth-geometry baseline). Scored predictions
//! made elsewhere are read by [`PredictionFiles`]. The learned models (feature `torch`, in
//! `crate::predict::learned`: the tch networks and TorchScript files) implement the same trait.

mod analytic;
mod center;
mod choice;
mod files;
#[cfg(feature = "torch")]
pub mod learned;
mod widest;

pub use analytic::{AnalyticConfig, AnalyticPredictor};
pub use center::CenterPredictor;
pub use choice::{PredictorFlags, PredictorKind};
pub use files::PredictionFiles;
pub use widest::WidestToo;

use crate::grasp::{Grasp5, GraspLimits};
use crate::perception::rgbd::Rgbd;
use crate::util::error::Result;

/// Something that proposes grasp rectangles for an RGB-D image.
pub trait Predictor: Send + Sync {
    /// A short name for reports (`center`, `analytic`, ...).
    fn name(&self) -> &str;

    /// What identifies its proposals in results files: the name, and for a network the content
    /// hash of its weights, its device and its precision (the default: the name). Two predictors
    /// with one fingerprint propose the same rectangles.
    fn fingerprint(&self) -> String {
        self.name().to_string()
    }

    /// Grasp rectangles in the image's pixel frame, best first. An empty list means the predictor
    /// found nothing to grasp. It must not look at ground truth.
    fn predict(&self, rgbd: &Rgbd) -> Result<Vec<Grasp5>>;

    /// Grasp rectangles for an image, for a gripper with these limits (the closed loop calls
    /// this). A predictor that knows the gripper may use them: the analytic baseline sizes its
    /// rectangles to the opening and proposes rim pinches for objects wider than the gripper opens.
    /// The default ignores them and calls [`Predictor::predict`].
    fn predict_for(&self, rgbd: &Rgbd, limits: &GraspLimits) -> Result<Vec<Grasp5>> {
        let _ = limits;
        self.predict(rgbd)
    }

    /// How many images it likes per call of [`Predictor::predict_batch`]: 1 (the default) means
    /// it is cheap per image and may be called from many threads at once; a network says its
    /// batch size and is then fed batches from one thread.
    fn batch_size(&self) -> usize {
        1
    }

    /// Predictions for several images, in order. The default calls `predict` on each.
    fn predict_batch(&self, images: &[Rgbd]) -> Result<Vec<Vec<Grasp5>>> {
        images.iter().map(|r| self.predict(r)).collect()
    }
}

/// `fingerprint` with each weights' content hash in it (`@` and the 16 hex digits of
/// [`crate::util::fsutil::file_hash`], as the learned predictors write it) replaced by `@weights`:
/// what two runs share when they differ only in the weights committed with the code (an exact
/// rerun compares those trial by trial, `crate::runs::exact`).
pub fn without_weights(fingerprint: &str) -> String {
    let mut out = String::with_capacity(fingerprint.len());
    let mut rest = fingerprint;
    while let Some(at) = rest.find('@') {
        out.push_str(&rest[..=at]);
        let after = &rest[at + 1..];
        let digits = after.bytes().take_while(u8::is_ascii_hexdigit).count();
        if digits == 16 {
            out.push_str("weights");
            rest = &after[16..];
        } else {
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

/// For tests: proposes the same rectangles for any image.
#[cfg(test)]
pub(crate) struct Fixed(pub Vec<Grasp5>);

#[cfg(test)]
impl Predictor for Fixed {
    fn name(&self) -> &str {
        "fixed"
    }
    fn predict(&self, _: &Rgbd) -> Result<Vec<Grasp5>> {
        Ok(self.0.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::without_weights;

    #[test]
    fn only_a_weights_hash_is_masked() {
        let fp =
            "ggcnn-rgbd:ggcnn-rgbd-synth@50bfcb71380f0a79:Cpu:width-conditional:fp32:widest-too";
        assert_eq!(
            without_weights(fp),
            "ggcnn-rgbd:ggcnn-rgbd-synth@weights:Cpu:width-conditional:fp32:widest-too"
        );
        // Not 16 hex digits after `@` (15; 17; a name): left as it is.
        for kept in [
            "m@50bfcb71380f0a7:Cpu",
            "m@50bfcb71380f0a79a:Cpu",
            "m@home:Cpu",
            "analytic",
            "a@",
        ] {
            assert_eq!(without_weights(kept), kept);
        }
        assert_eq!(
            without_weights("a@0123456789abcdef+b@fedcba9876543210"),
            "a@weights+b@weights"
        );
    }
}
