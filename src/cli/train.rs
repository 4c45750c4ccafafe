//! `simgrasp train`: one checkpoint trained from a Cornell-layout dataset, with a progress bar.

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use simgrasp::cornell::{Dataset, SplitKind};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct TrainArgs {
    /// The Cornell-layout dataset folder.
    #[arg(long, value_name = "DIR")]
    pub dataset: PathBuf,
    /// The checkpoint folder: written after every epoch; an existing one resumes.
    #[arg(long, value_name = "CKPT_DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub recipe: simgrasp::predict::learned::Recipe,
    /// How images are grouped into folds.
    #[arg(long, value_enum, default_value = "image")]
    pub split: SplitKind,
    /// Number of cross-validation folds.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(2..=1000))]
    pub folds: u32,
    /// The held-out fold (0-based): training uses the others and validates on it.
    #[arg(long, default_value_t = 0)]
    pub fold: u32,
    /// The seed of the folds, initialisation, augmentation and dropout.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Leave the optimiser's momentum out of the final checkpoint (half the size, for shipping;
    /// training it further restarts the momentum from zero).
    #[arg(long)]
    pub slim: bool,
    /// Start from the weights of another checkpoint of the same kind of network (a map network
    /// may change --modality: the channels it did not see start at zero; docs/grasp-maps.md).
    /// Only when --out holds no checkpoint yet; a resumed run keeps its own weights.
    #[arg(long, value_name = "CKPT_DIR")]
    pub init_from: Option<PathBuf>,
}

/// Trains one checkpoint with a progress bar; returns its record.
pub fn train_one(
    dataset: &Dataset,
    config: &simgrasp::predict::learned::TrainConfig,
    label: &str,
) -> simgrasp::Result<simgrasp::predict::learned::CheckpointMeta> {
    use simgrasp::predict::learned::TrainEvent;
    let bar = ProgressBar::hidden();
    let meta = simgrasp::predict::learned::train(dataset, config, &mut |event| match event {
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
    })?;
    bar.finish_and_clear();
    Ok(meta)
}

pub fn train_command(args: TrainArgs) -> Result<()> {
    let dataset = Dataset::open(&args.dataset)?;
    let mut config = args.recipe.config(
        args.split,
        args.folds as usize,
        args.fold as usize,
        args.seed,
        args.out.clone(),
    );
    config.slim = args.slim;
    config.init_from = args.init_from.clone();
    let meta = train_one(&dataset, &config, &format!("fold {}", args.fold))?;
    let last = meta.state.history.last();
    println!(
        "checkpoint {} ({} after {} epochs): validation accuracy on fold {}: {}",
        args.out.display(),
        meta.model.label(),
        meta.state.epochs_done,
        meta.training.fold,
        last.and_then(|e| e.val_accuracy)
            .map_or_else(|| "-".into(), |a| format!("{:.2}%", 100.0 * a))
    );
    Ok(())
}
