//! `simgrasp train`: one checkpoint trained from a Cornell-layout dataset, with a progress bar.

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use simgrasp::cornell::Dataset;
use simgrasp::runs::flags::TrainFlags;

/// Trains one checkpoint with a progress bar, validating on a fold of `dataset` or on all of
/// `validation`; returns its record.
pub fn train_one(
    dataset: &Dataset,
    validation: Option<&Dataset>,
    config: &simgrasp::predict::learned::TrainConfig,
    label: &str,
) -> simgrasp::Result<simgrasp::predict::learned::CheckpointMeta> {
    use simgrasp::predict::learned::TrainEvent;
    let bar = ProgressBar::hidden();
    let mut on_event = |event: TrainEvent<'_>| match event {
        TrainEvent::Warning(text) => tracing::warn!("{text}"),
        TrainEvent::Note(text) => tracing::info!("{text}"),
        TrainEvent::Started {
            first_epoch,
            epochs_total,
            steps_per_epoch,
            device,
        } => {
            if first_epoch > 0 {
                tracing::info!(
                    "resuming {} after epoch {first_epoch} of {epochs_total}",
                    config.out_dir.display()
                );
            }
            tracing::info!(device, steps_per_epoch, "training {label}");
            bar.set_length(
                ((epochs_total - first_epoch.min(epochs_total)) * steps_per_epoch) as u64,
            );
            bar.set_style(
                ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} steps ({eta})")
                    .expect("a valid template")
                    .progress_chars("=> "),
            );
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.set_message(label.to_string());
        }
        TrainEvent::Step { loss } => {
            bar.set_message(format!("{label} loss {loss:.4}"));
            bar.inc(1);
        }
        TrainEvent::Epoch(e) => bar.suspend(|| println!("{label} {}", e.line())),
    };
    let meta = match validation {
        Some(val) => {
            simgrasp::predict::learned::train_validated(dataset, val, config, &mut on_event)
        }
        None => simgrasp::predict::learned::train(dataset, config, &mut on_event),
    }?;
    bar.finish_and_clear();
    Ok(meta)
}

pub fn train_command(args: TrainFlags) -> Result<()> {
    args.paths().check()?;
    let open_all = |dirs: &[std::path::PathBuf], first: Option<u64>| -> Result<Dataset> {
        let parts = dirs
            .iter()
            .map(|d| {
                Dataset::open(d).map(|set| match first {
                    Some(n) => set.first_images(usize::try_from(n).unwrap_or(usize::MAX)),
                    None => set,
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Dataset::joined(parts)?)
    };
    let dataset = open_all(&args.dataset, args.first_images)?;
    let validation = (!args.val_dataset.is_empty())
        .then(|| open_all(&args.val_dataset, None))
        .transpose()?;
    let mut config = args.recipe.config(
        args.split,
        args.folds as usize,
        args.fold as usize,
        args.seed,
        args.out.clone(),
    );
    config.slim = args.slim;
    config.init_from = args.init_from.clone();
    let (meta, validated_on) = match &validation {
        Some(val) => (
            train_one(&dataset, Some(val), &config, "train")?,
            val.describe(),
        ),
        None => (
            train_one(&dataset, None, &config, &format!("fold {}", args.fold))?,
            format!("fold {}", args.fold),
        ),
    };
    let last = meta.state.history.last();
    println!(
        "checkpoint {} ({} after {} epochs): validation accuracy on {validated_on}: {}",
        args.out.display(),
        meta.model.label(),
        meta.state.epochs_done,
        last.and_then(|e| e.val_accuracy)
            .map_or_else(|| "-".into(), |a| format!("{:.2}%", 100.0 * a))
    );
    Ok(())
}
