//! Scoring one image with the rectangle metric.

use crate::grasp::{Grasp5, best_match};
use serde::Serialize;

/// The rectangle-metric result for one image.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImageScore {
    /// The image's file stem, e.g. `pcd0100`.
    pub id: String,
    /// The test fold it belongs to (0-based).
    pub fold: usize,
    /// True when any of the top-K predictions hits some positive rectangle.
    pub hit: bool,
    /// Jaccard index of the top prediction with its best-matching positive rectangle (the hit of
    /// highest Jaccard if it hits, else the positive of highest Jaccard); `null` with no prediction
    /// or no positive rectangle.
    pub iou: Option<f64>,
    /// Angle difference of that pair, degrees, in [0, 90]; `null` likewise.
    pub angle_diff_deg: Option<f64>,
    /// How many predictions the image had (before the top-K cut).
    pub predictions: usize,
    /// The top prediction, if any.
    pub top: Option<Grasp5>,
}

/// Scores `predictions` (best first) against `positives`, counting the first `top_k`.
pub fn score_image(
    id: &str,
    fold: usize,
    predictions: &[Grasp5],
    positives: &[Grasp5],
    top_k: usize,
) -> ImageScore {
    let top = predictions.first().and_then(|p| best_match(p, positives));
    let hit = predictions
        .iter()
        .take(top_k)
        .any(|p| best_match(p, positives).is_some_and(|m| m.is_hit()));
    ImageScore {
        id: id.to_string(),
        fold,
        hit,
        iou: top.map(|m| m.jaccard),
        angle_diff_deg: top.map(|m| m.angle_diff_deg),
        predictions: predictions.len(),
        top: predictions.first().copied(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_k_counts_later_predictions_but_reports_the_first() {
        let truth = [Grasp5::new(100.0, 100.0, 0.0, 40.0, 20.0)];
        let miss = Grasp5::new(300.0, 100.0, 0.0, 40.0, 20.0);
        let preds = [miss, truth[0]];
        let top1 = score_image("pcd0100", 0, &preds, &truth, 1);
        assert!(!top1.hit);
        assert_eq!(top1.iou, Some(0.0));
        let top2 = score_image("pcd0100", 0, &preds, &truth, 2);
        assert!(top2.hit);
        assert_eq!(top2.iou, Some(0.0));
        let none = score_image("pcd0100", 0, &[], &truth, 1);
        assert!(!none.hit && none.iou.is_none() && none.predictions == 0);
    }
}
