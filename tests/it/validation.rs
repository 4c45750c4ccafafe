//! Training that validates on a dataset of its own (`train --val-dataset`): the same figures as
//! holding the same images out as a fold, a record that names the validation set, and resuming
//! refused when the validation set changes.

use crate::common::linked_subset;
use crate::model::{quick_config, rng_turn};
use simgrasp::cornell::{Dataset, SplitKind};
use simgrasp::predict::learned::{
    TrainConfig, ValidationRecord, dataset_hash, train, train_validated,
};
use std::path::Path;

/// The model tests' quick run: 2 + 1 epochs of the tiny multi-modal network.
fn quick(out: &Path) -> TrainConfig {
    quick_config(out, 2, 1)
}

#[test]
fn a_validation_dataset_gives_what_the_same_images_held_out_as_a_fold_give() {
    simgrasp::util::torch::init();
    let _turn = rng_turn();
    let dir = tempfile::tempdir().unwrap();
    let (all, train_dir, val_dir, other_val) = (
        dir.path().join("all"),
        dir.path().join("train"),
        dir.path().join("val"),
        dir.path().join("other_val"),
    );
    linked_subset(&all, &[100, 132, 154, 165], None);
    // Four image-wise folds of one image each: find the fold that holds pcd0165.
    let whole = Dataset::open(&all).unwrap();
    let folds = whole.folds(SplitKind::Image, 4, 7).unwrap();
    let k = folds.fold_of[3];
    let mut by_fold = quick(&dir.path().join("fold"));
    by_fold.folds = 4;
    by_fold.fold = k;
    let held_out = train(&whole, &by_fold, &mut |_| {}).unwrap();

    linked_subset(&train_dir, &[100, 132, 154], None);
    linked_subset(&val_dir, &[165], None);
    linked_subset(&other_val, &[100], None);
    let (training, val) = (
        Dataset::open(&train_dir).unwrap(),
        Dataset::open(&val_dir).unwrap(),
    );
    let out = dir.path().join("validated");
    let validated = train_validated(&training, &val, &quick(&out), &mut |_| {}).unwrap();
    assert_eq!(validated.state.history.len(), 3);
    for (a, b) in held_out.state.history.iter().zip(&validated.state.history) {
        assert_eq!(a.train_loss.to_bits(), b.train_loss.to_bits());
        assert_eq!(a.val_loss.map(f64::to_bits), b.val_loss.map(f64::to_bits));
        assert_eq!(a.val_accuracy, b.val_accuracy);
    }
    assert_eq!(validated.training.dataset_images, 3);
    assert_eq!(
        validated.training.validation,
        Some(ValidationRecord {
            dataset: val_dir.display().to_string(),
            images: 1,
            hash: dataset_hash(&["pcd0165".to_string()]),
        })
    );

    // Another validation set, or none, may not resume the run; the first settings still do.
    // (Plain runs with the folds a validated run records, so only the validation set differs.)
    let as_recorded = |out: &Path| TrainConfig {
        folds: 2,
        fold: 1,
        ..quick(out)
    };
    let other = Dataset::open(&other_val).unwrap();
    let err = train_validated(&training, &other, &quick(&out), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("another run (validation is"), "{err}");
    let err = train(&training, &as_recorded(&out), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("validation is") && err.contains("absent now"),
        "{err}"
    );
    let plain = dir.path().join("plain");
    train(&training, &as_recorded(&plain), &mut |_| {}).unwrap();
    let err = train_validated(&training, &val, &quick(&plain), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("validation is absent there"), "{err}");
    let again = train_validated(&training, &val, &quick(&out), &mut |_| {}).unwrap();
    assert_eq!(again.state.history, validated.state.history);
}
