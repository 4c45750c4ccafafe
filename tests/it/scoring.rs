//! Scoring end to end: ground truth scored as predictions gives 100%, a shifted copy gives the
//! hand-counted rate, and the folds, top-K and missing predictions behave as documented.

use crate::common::{bundled_samples, write_sample};
use simgrasp::Grasp5;
use simgrasp::cornell::{Dataset, SplitKind, write_rectangles};
use simgrasp::predict::PredictionFiles;
use simgrasp::runs::eval::{CornellEvalConfig, PredictionSource, cornell_eval};
use std::path::Path;

fn score_files(
    dataset: &Dataset,
    pred_dir: &Path,
    config: &CornellEvalConfig,
) -> simgrasp::runs::eval::Report {
    let files = PredictionFiles::read(pred_dir).unwrap();
    let source = PredictionSource::Files {
        files,
        label: "files".into(),
    };
    cornell_eval(dataset, &source, config, &|| {}).unwrap()
}

#[test]
fn ground_truth_as_predictions_scores_100_percent_on_real_samples() {
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    let pred = tempfile::tempdir().unwrap();
    for entry in dataset.entries() {
        write_rectangles(
            &pred.path().join(format!("{}pred.txt", entry.name)),
            &entry.positives,
        )
        .unwrap();
    }
    let report = score_files(&dataset, pred.path(), &CornellEvalConfig::default());
    assert_eq!(report.images_scored, 4);
    assert_eq!(report.hits, 4);
    assert_eq!(report.accuracy, Some(1.0));
    for image in &report.images {
        assert!(image.iou.unwrap() > 0.999, "{image:?}");
        assert!(image.angle_diff_deg.unwrap() < 0.01, "{image:?}");
    }
    assert!(report.fps.is_none());
}

/// Four images, one positive 40 x 20 rectangle each; the predictions are the same rectangle moved
/// along its closing direction by 10, 20, 25 and 30 px. Jaccard = (40 - s) / (40 + s): 0.6, 0.33
/// (hits), 0.23, 0.14 (misses), so by hand 2 of 4 hit. Angle is unchanged; a fifth image turned by
/// 35 degrees in place overlaps a lot but misses on angle: 2 of 5.
#[test]
fn shifted_copy_scores_the_hand_counted_rate() {
    let dir = tempfile::tempdir().unwrap();
    let pred = tempfile::tempdir().unwrap();
    let angle = 20f64.to_radians();
    let (dx, dy) = (angle.cos(), -angle.sin());
    let truth = Grasp5::new(100.0, 80.0, angle, 40.0, 20.0);
    for (i, shift) in [10.0, 20.0, 25.0, 30.0].into_iter().enumerate() {
        let id = 100 + i as u32;
        write_sample(dir.path(), id, 200, 160, &[truth]);
        let moved = Grasp5::new(
            truth.x_px + shift * dx,
            truth.y_px + shift * dy,
            angle,
            40.0,
            20.0,
        );
        write_rectangles(&pred.path().join(format!("pcd{id:04}pred.txt")), &[moved]).unwrap();
    }
    write_sample(dir.path(), 104, 200, 160, &[truth]);
    let turned = Grasp5::new(100.0, 80.0, angle + 35f64.to_radians(), 40.0, 20.0);
    write_rectangles(&pred.path().join("pcd0104pred.txt"), &[turned]).unwrap();
    // An image with no prediction file at all: a miss.
    write_sample(dir.path(), 105, 200, 160, &[truth]);

    let dataset = Dataset::open(dir.path()).unwrap();
    let report = score_files(&dataset, pred.path(), &CornellEvalConfig::default());
    let hits: Vec<bool> = report.images.iter().map(|s| s.hit).collect();
    assert_eq!(hits, [true, true, false, false, false, false]);
    assert_eq!(report.hits, 2);
    assert_eq!(report.images_scored, 6);
    assert_eq!(report.images_without_prediction, 1);
    assert!((report.accuracy.unwrap() - 2.0 / 6.0).abs() < 1e-12);
    let iou = report.images[1].iou.unwrap();
    assert!((iou - 20.0 / 60.0).abs() < 1e-3, "{iou}");
    assert!(report.images[5].iou.is_none());
    // Vertices are written with 3 decimals: angles survive to about 0.005 degrees.
    let angle_diff = report.images[4].angle_diff_deg.unwrap();
    assert!((angle_diff - 35.0).abs() < 0.01, "{angle_diff}");
}

#[test]
fn top_k_lets_a_later_prediction_hit() {
    let dir = tempfile::tempdir().unwrap();
    let pred = tempfile::tempdir().unwrap();
    let truth = Grasp5::new(100.0, 80.0, 0.0, 40.0, 20.0);
    write_sample(dir.path(), 100, 200, 160, &[truth]);
    let far = Grasp5::new(20.0, 20.0, 0.0, 40.0, 20.0);
    write_rectangles(&pred.path().join("pcd0100pred.txt"), &[far, truth]).unwrap();
    let dataset = Dataset::open(dir.path()).unwrap();
    let top1 = score_files(&dataset, pred.path(), &CornellEvalConfig::default());
    assert_eq!(top1.hits, 0);
    let top2 = score_files(
        &dataset,
        pred.path(),
        &CornellEvalConfig {
            top_k: 2,
            ..Default::default()
        },
    );
    assert_eq!(top2.hits, 1);
}

#[test]
fn folds_group_every_image_once_and_empty_folds_are_null() {
    let dir = tempfile::tempdir().unwrap();
    let pred = tempfile::tempdir().unwrap();
    let truth = Grasp5::new(50.0, 40.0, 0.0, 20.0, 10.0);
    for id in 100..107 {
        write_sample(dir.path(), id, 100, 80, &[truth]);
    }
    std::fs::write(
        dir.path().join("z.txt"),
        "100 a\n101 a\n102 b\n103 b\n104 b\n105 c\n106 d\n",
    )
    .unwrap();
    let dataset = Dataset::open(dir.path()).unwrap();
    for split in [SplitKind::Image, SplitKind::Object] {
        let config = CornellEvalConfig {
            split,
            folds: 9,
            seed: 3,
            ..Default::default()
        };
        let report = score_files(&dataset, pred.path(), &config);
        assert_eq!(report.folds.len(), 9);
        assert_eq!(report.folds.iter().map(|f| f.images).sum::<usize>(), 7);
        assert!(report.folds.iter().any(|f| f.accuracy.is_none()));
        assert_eq!(report.fold_accuracy_mean, Some(0.0));
        let json = serde_json::to_value(&report).unwrap();
        assert!(
            json["folds"]
                .as_array()
                .unwrap()
                .iter()
                .any(|f| f["accuracy"].is_null())
        );
        if split == SplitKind::Object {
            let fold_of = |id: &str| report.images.iter().find(|s| s.id == id).unwrap().fold;
            assert_eq!(fold_of("pcd0100"), fold_of("pcd0101"));
            assert_eq!(fold_of("pcd0102"), fold_of("pcd0104"));
        }
    }
}
