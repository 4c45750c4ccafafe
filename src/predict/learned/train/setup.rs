//! Before the first epoch: the settings checked, the run's record, the state to start or resume
//! from (refusing a different run's checkpoint), the train/validation split, and the
//! learning-rate plateau rule.

use super::*;

/// Refuses settings training cannot run with, naming the option.
pub(super) fn check_config(config: &TrainConfig) -> Result<()> {
    if let Some((field, want, found)) = config.model.out_of_range() {
        return Err(Error::invalid(
            field.replace('_', "-"),
            format!("must be {want}, found {found}"),
        ));
    }
    if config.model.arch.is_map() {
        if config.backbone_weights.is_some() {
            return Err(Error::invalid(
                "backbone-weights",
                "the map networks (ggcnn, grconvnet) have no ResNet backbone to load: leave it out",
            ));
        }
        if config.model.quality_loss == QualityLoss::Tried
            && config.model.width_loss == WidthLoss::Everywhere
        {
            return Err(Error::invalid(
                "width-loss",
                "`--quality-loss tried` counts the width where a grasp lifted: use `--width-loss grasps` or leave it out",
            ));
        }
        if config.positive == PositiveRule::Nearest {
            return Err(Error::invalid(
                "positive",
                "the map networks train on every positive at once (their maps); `nearest` applies to the rectangle regressors",
            ));
        }
    }
    if config.folds < 2 {
        return Err(Error::invalid(
            "folds",
            "training needs at least 2 folds (one is held out)",
        ));
    }
    if config.fold >= config.folds {
        return Err(Error::invalid(
            "fold",
            format!(
                "is {} but folds count from 0 to {}",
                config.fold,
                config.folds - 1
            ),
        ));
    }
    if config.batch < 2 {
        return Err(Error::invalid(
            "batch",
            "must be at least 2 (batch norm needs two images)",
        ));
    }
    for (name, lr) in [("lr", config.lr), ("finetune-lr", config.finetune_lr)] {
        if !(lr.is_finite() && lr > 0.0) {
            return Err(Error::invalid(
                name,
                format!("must be a positive number, not {lr}"),
            ));
        }
    }
    if let Some((flag, want, found)) = config.augment.out_of_range() {
        return Err(Error::invalid(flag, format!("must be {want}, not {found}")));
    }
    if let Some((field, want, found)) = config.model.out_of_range() {
        return Err(Error::invalid(
            field,
            format!("must be {want}, not {found}"),
        ));
    }
    Ok(())
}

/// What the checkpoint records about how it was trained.
pub(super) fn training_record(dataset: &Dataset, config: &TrainConfig) -> TrainingRecord {
    let entries = dataset.entries();
    let names: Vec<String> = entries.iter().map(|e| e.name.clone()).collect();
    TrainingRecord {
        dataset: dataset.describe(),
        dataset_images: entries.len(),
        dataset_hash: dataset_hash(&names),
        split: config.split,
        folds: config.folds,
        fold: config.fold,
        seed: config.seed,
        epochs: config.epochs,
        finetune_epochs: config.finetune_epochs,
        batch: config.batch,
        lr: config.lr,
        finetune_lr: config.finetune_lr,
        momentum: if config.optimizer == OptimizerKind::Sgd {
            0.9
        } else {
            0.0
        },
        weight_decay: if config.optimizer == OptimizerKind::Sgd {
            1e-6
        } else {
            0.0
        },
        optimizer: config.optimizer,
        augment: config.augment,
        positive: config.positive,
        backbone_weights: config
            .backbone_weights
            .as_ref()
            .map(|p| p.display().to_string()),
        frozen_stage1: config.backbone_weights.is_some(),
        init_from: None,
        validation: None,
    }
}

/// What the record says of a validation dataset ([`super::train_validated`]).
pub(super) fn validation_record(validation: &Dataset) -> ValidationRecord {
    let names: Vec<String> = validation
        .entries()
        .iter()
        .map(|e| e.name.clone())
        .collect();
    ValidationRecord {
        dataset: validation.describe(),
        images: names.len(),
        hash: dataset_hash(&names),
    }
}

/// The state training starts from: the checkpoint in the output folder when there is one (same
/// run only; its weights and optimiser state restored, and the record of its first weights
/// kept), else a fresh start on another checkpoint's weights (`init_from`, recorded), on the
/// backbone weights given, or from scratch with a warning.
pub(super) fn start_state(
    config: &TrainConfig,
    record: &mut TrainingRecord,
    vs: &VarStore,
    optimizer: &mut Optimizer,
    on_event: &mut dyn FnMut(TrainEvent<'_>),
) -> Result<TrainState> {
    crate::util::fsutil::check_folder_makeable(&config.out_dir)?;
    let existing = config.out_dir.join(WEIGHTS_FILE);
    if existing.is_file() {
        let saved = load_checkpoint(&config.out_dir)?;
        check_same_run(&saved.meta, &config.model, record, &existing)?;
        restore_variables(vs, &saved.model, &existing)?;
        if saved.optimizer.is_empty() && saved.meta.state.epochs_done > 0 {
            // A --slim checkpoint: the run goes on, but not as one never stopped would.
            on_event(TrainEvent::Note(format!(
                "{} holds no optimiser state (saved with --slim): the optimiser's moments start again from zero, so this run will not match one never stopped",
                existing.display()
            )));
        }
        optimizer.load_state(&saved.optimizer);
        record.init_from = saved.meta.training.init_from;
        return Ok(saved.meta.state);
    }
    if let Some(dir) = &config.init_from {
        if config.backbone_weights.is_some() {
            return Err(Error::invalid(
                "init-from",
                "starts every layer from a checkpoint; leave --backbone-weights out",
            ));
        }
        let init = super::super::init_from::init_from_checkpoint(vs, &config.model, dir)?;
        on_event(TrainEvent::Note(format!(
            "starting from the weights of {} (epoch {}{})",
            init.checkpoint,
            init.epochs_done,
            if init.widened.is_empty() {
                String::new()
            } else {
                format!("; input channels mapped in {}", init.widened.join(", "))
            }
        )));
        record.init_from = Some(init);
    }
    match &config.backbone_weights {
        Some(path) => {
            load_backbone_weights(vs, config.model.arch, path)?;
        }
        None if config.model.arch.is_map() => {}
        None => on_event(TrainEvent::Warning(
            "no --backbone-weights: training from scratch (every layer trains in stage 1; the paper's accuracy needs ImageNet weights, see docs/learning.md)".into(),
        )),
    }
    Ok(TrainState {
        epochs_done: 0,
        lr: config.lr,
        best_val_loss: None,
        epochs_since_best: 0,
        history: Vec::new(),
    })
}

/// The training items (every image outside the held-out fold with positives; for graspability
/// also one negative item per image with negatives) and the held-out images.
pub(super) fn split_items(
    samples: &[Sample],
    fold_of: &[usize],
    config: &TrainConfig,
) -> (Vec<Item>, Vec<usize>) {
    let mut train_items = Vec::new();
    let mut val = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        if fold_of[i] == config.fold {
            val.push(i);
            continue;
        }
        if !s.positives.is_empty() {
            train_items.push(Item {
                image: i,
                good: true,
            });
        }
        if config.model.arch == Arch::Graspability && !s.negatives.is_empty() {
            train_items.push(Item {
                image: i,
                good: false,
            });
        }
    }
    (train_items, val)
}

/// Stage 2's plateau rule: the learning rate halves after two epochs without a relative gain of
/// 1e-4 in the watched loss.
pub(super) fn plateau_step(state: &mut TrainState, watched_loss: f64) {
    match state.best_val_loss {
        Some(best) if watched_loss >= best * (1.0 - 1e-4) => {
            state.epochs_since_best += 1;
            if state.epochs_since_best >= 2 {
                state.lr *= 0.5;
                state.epochs_since_best = 0;
            }
        }
        _ => {
            state.best_val_loss = Some(watched_loss);
            state.epochs_since_best = 0;
        }
    }
}

/// A folder holding a checkpoint of a different run is refused, naming the first difference.
pub(super) fn check_same_run(
    saved: &CheckpointMeta,
    model: &ModelConfig,
    record: &TrainingRecord,
    path: &std::path::Path,
) -> Result<()> {
    let differ = |what: &str, a: String, b: String| {
        Error::dataset(
            path,
            format!(
                "holds a checkpoint of another run ({what} is {a} there, {b} now): choose another --out, or delete the folder to start again"
            ),
        )
    };
    if saved.model != *model {
        return Err(differ(
            "the network",
            format!("{:?}", saved.model),
            format!("{model:?}"),
        ));
    }
    let a = serde_json::to_value(&saved.training).unwrap_or_default();
    let b = serde_json::to_value(record).unwrap_or_default();
    if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
        for (key, value) in a {
            // The epoch counts may change while no stage-2 epoch has run (stage 2 then starts
            // later or sooner; nothing done so far differs), and fine-tuning may be lengthened
            // at any time. Everything else must match.
            let done = saved.state.epochs_done;
            let stage1_untouched = done <= saved.training.epochs && done <= record.epochs;
            // Where the first weights came from mattered only at the start.
            if key == "finetune_epochs"
                || key == "dataset"
                || key == "init_from"
                || (key == "epochs" && stage1_untouched)
            {
                continue;
            }
            if b.get(key) != Some(value) {
                return Err(differ(
                    key,
                    value.to_string(),
                    b.get(key)
                        .map_or_else(|| "absent".into(), ToString::to_string),
                ));
            }
        }
        // A field the saved record leaves out (a validation dataset, say) may not appear now.
        if let Some((key, value)) = b
            .iter()
            .find(|(key, _)| !a.contains_key(*key) && *key != "init_from")
        {
            return Err(differ(key, "absent".into(), value.to_string()));
        }
    }
    Ok(())
}
