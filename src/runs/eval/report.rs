//! The cornell-eval report: pooled accuracy, per-fold accuracy with mean and standard deviation,
//! speed, and every image's score; as a table for people and JSON for machines.

use super::score::ImageScore;
use crate::cornell::{LabelCounts, ObjectGrouping, SplitKind};
use serde::Serialize;
use std::fmt::Write as _;

/// One test fold's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoldReport {
    /// Fold index (0-based).
    pub fold: usize,
    /// Images in the fold.
    pub images: usize,
    /// Images that hit.
    pub hits: usize,
    /// hits / images; `null` for an empty fold.
    pub accuracy: Option<f64>,
}

/// A whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// What made the predictions (`center`, `analytic`, `predictions:DIR`, ...).
    pub predictor: String,
    /// The dataset folder.
    pub dataset: String,
    /// How folds were formed.
    pub split: SplitKind,
    /// Where object groups came from (object-wise splits).
    pub object_grouping: ObjectGrouping,
    /// Number of folds.
    pub fold_count: usize,
    /// Seed of the split.
    pub seed: u64,
    /// Predictions per image that count.
    pub top_k: usize,
    /// The dataset's label counts.
    pub labels: LabelCounts,
    /// Pooled accuracy: hits / images scored; `null` when no image was scored.
    pub accuracy: Option<f64>,
    /// Images scored (images without predictions count, as misses).
    pub images_scored: usize,
    /// Images that hit.
    pub hits: usize,
    /// Images with no prediction at all.
    pub images_without_prediction: usize,
    /// Images whose depth holds no finite value: scored as misses without a prediction (and
    /// warned about), not predicted; also counted in `images_without_prediction`.
    pub images_without_depth: Vec<String>,
    /// Per fold.
    pub folds: Vec<FoldReport>,
    /// Mean of the non-empty folds' accuracies.
    pub fold_accuracy_mean: Option<f64>,
    /// Population standard deviation of the non-empty folds' accuracies.
    pub fold_accuracy_std: Option<f64>,
    /// Predictor images per second, single stream (images / summed predictor time; loading
    /// excluded); `null` for predictions read from files.
    pub fps: Option<f64>,
    /// Wall time of the evaluation, seconds.
    pub wall_s: f64,
    /// Every image's score, in id order.
    pub images: Vec<ImageScore>,
}

/// Mean and population standard deviation, `None` for no values.
pub fn mean_std(values: &[f64]) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    Some((mean, var.sqrt()))
}

/// Per-fold figures from image scores.
pub fn fold_reports(images: &[ImageScore], fold_count: usize) -> Vec<FoldReport> {
    (0..fold_count)
        .map(|fold| {
            let members = images.iter().filter(|s| s.fold == fold);
            let (n, hits) = members.fold((0, 0), |(n, h), s| (n + 1, h + usize::from(s.hit)));
            FoldReport {
                fold,
                images: n,
                hits,
                accuracy: (n > 0).then(|| hits as f64 / n as f64),
            }
        })
        .collect()
}

fn percent(value: Option<f64>) -> String {
    value.map_or_else(|| "-".to_string(), |v| format!("{:.2}%", 100.0 * v))
}

impl Report {
    /// The CI checks that fail: the pooled accuracy below `min_accuracy` (`--min-accuracy`), a
    /// hit count other than `expect_hits` (`--expect-hits`); one line each.
    pub fn failed_checks(
        &self,
        min_accuracy: Option<f64>,
        expect_hits: Option<usize>,
    ) -> Vec<String> {
        let mut failed = Vec::new();
        if let Some(floor) = min_accuracy {
            let accuracy = self.accuracy.unwrap_or(0.0);
            if accuracy < floor {
                failed.push(format!(
                    "accuracy {:.1}% ({} of {}) is below the floor of {:.1}% (--min-accuracy)",
                    100.0 * accuracy,
                    self.hits,
                    self.images_scored,
                    100.0 * floor
                ));
            }
        }
        if let Some(expected) = expect_hits
            && self.hits != expected
        {
            failed.push(format!(
                "{} of {} images hit, expected exactly {expected} (--expect-hits): the predictor's results changed",
                self.hits, self.images_scored
            ));
        }
        failed
    }

    /// The report as a text table for a terminal.
    pub fn table(&self) -> String {
        let mut t = String::new();
        let split = match (self.split, self.object_grouping) {
            (SplitKind::Image, _) => "image-wise".to_string(),
            (SplitKind::Object, ObjectGrouping::ContiguousIds) => {
                "object-wise (no z.txt: contiguous id blocks)".to_string()
            }
            (SplitKind::Object, _) => "object-wise (z.txt)".to_string(),
        };
        let _ = writeln!(
            t,
            "cornell-eval: {} on {} ({} images; {} positive, {} negative rectangles; {} NaN and {} zero-area rectangles dropped)",
            self.predictor,
            self.dataset,
            self.labels.images,
            self.labels.positive,
            self.labels.negative,
            self.labels.dropped_non_finite,
            self.labels.dropped_zero_area
        );
        let _ = writeln!(
            t,
            "split: {split}, {} folds, seed {}, top-{}",
            self.fold_count, self.seed, self.top_k
        );
        let _ = writeln!(
            t,
            "{:>6} {:>8} {:>6} {:>10}",
            "fold", "images", "hits", "accuracy"
        );
        for f in &self.folds {
            let _ = writeln!(
                t,
                "{:>6} {:>8} {:>6} {:>10}",
                f.fold,
                f.images,
                f.hits,
                percent(f.accuracy)
            );
        }
        let _ = writeln!(
            t,
            "{:>6} {:>8} {:>6} {:>10}",
            "all",
            self.images_scored,
            self.hits,
            percent(self.accuracy)
        );
        t + &self.table_footer()
    }

    /// The lines under the fold table: the fold spread, what was not predicted, the speed.
    fn table_footer(&self) -> String {
        let mut t = String::new();
        match (self.fold_accuracy_mean, self.fold_accuracy_std) {
            (Some(m), Some(s)) => {
                let _ = writeln!(t, "fold accuracy: {:.2}% +- {:.2}%", 100.0 * m, 100.0 * s);
            }
            _ => {
                let _ = writeln!(t, "fold accuracy: - (no fold has images)");
            }
        }
        if self.images_without_prediction > 0 {
            let _ = writeln!(
                t,
                "{} image(s) had no prediction and count as misses",
                self.images_without_prediction
            );
        }
        if !self.images_without_depth.is_empty() {
            let _ = writeln!(
                t,
                "{} image(s) hold no finite depth and were not predicted (misses): {}",
                self.images_without_depth.len(),
                self.images_without_depth.join(", ")
            );
        }
        match self.fps {
            Some(fps) => {
                let _ = writeln!(
                    t,
                    "speed: {fps:.1} images/s (predictor only, one stream); wall {:.2} s",
                    self.wall_s
                );
            }
            None => {
                let _ = writeln!(t, "wall {:.2} s", self.wall_s);
            }
        }
        t
    }
}

impl Report {
    /// `folds.png`: the accuracy of each fold as a box plot, labelled with the predictor.
    pub fn fold_chart(&self) -> crate::util::error::Result<image::RgbImage> {
        let folds: Vec<f64> = self.folds.iter().filter_map(|f| f.accuracy).collect();
        crate::util::draw::box_plot(
            &format!(
                "Accuracy per fold ({} folds, {}-wise)",
                self.fold_count,
                match self.split {
                    crate::cornell::SplitKind::Image => "image",
                    crate::cornell::SplitKind::Object => "object",
                }
            ),
            "rectangle-metric accuracy (%)",
            &[(self.predictor.chars().take(24).collect(), folds)],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_and_empty_folds() {
        assert_eq!(mean_std(&[]), None);
        let (m, s) = mean_std(&[0.5, 1.0]).unwrap();
        assert!((m - 0.75).abs() < 1e-12 && (s - 0.25).abs() < 1e-12);
        let scores = vec![ImageScore {
            id: "pcd0100".into(),
            fold: 1,
            hit: true,
            iou: Some(1.0),
            angle_diff_deg: Some(0.0),
            predictions: 1,
            top: None,
        }];
        let folds = fold_reports(&scores, 3);
        assert_eq!(folds[0].accuracy, None);
        assert_eq!(folds[1].accuracy, Some(1.0));
        assert_eq!(folds[2].images, 0);
    }
}
