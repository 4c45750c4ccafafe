//! The flags of `train` (a grasp network on a Cornell-layout dataset, one fold held out).

use crate::cornell::SplitKind;
use crate::util::distinct::PathPlan;
use std::path::PathBuf;

/// The flags of `train`.
#[derive(clap::Args)]
pub struct TrainFlags {
    /// The Cornell-layout dataset folder; several (`--dataset A B`) are trained on as one.
    #[arg(long, value_name = "DIR", required = true, num_args = 1..)]
    pub dataset: Vec<PathBuf>,
    /// Validate on these datasets (held-out objects, say) instead of a fold of --dataset: all
    /// of --dataset trains, and --split, --folds and --fold do not apply.
    #[arg(long, value_name = "DIR", num_args = 1.., conflicts_with_all = ["split", "folds", "fold"])]
    pub val_dataset: Vec<PathBuf>,
    /// Train on only the first N images (in id order) of each --dataset folder: the smaller sets
    /// of a learning curve (a synth set's first N images are the set `synth --images N` makes).
    /// The --val-dataset folders stay whole.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub first_images: Option<u64>,
    /// The checkpoint folder: written after every epoch; an existing one resumes.
    #[arg(long, value_name = "CKPT_DIR")]
    pub out: PathBuf,
    /// The training recipe.
    #[command(flatten)]
    pub recipe: crate::predict::learned::Recipe,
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

impl TrainFlags {
    /// What training reads and writes ([`PathPlan`]): `--out` is the checkpoint folder (read
    /// again when it resumes) and may not hold an input.
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        for dir in &self.dataset {
            plan.reads("--dataset", Some(dir));
        }
        for dir in &self.val_dataset {
            plan.reads("--val-dataset", Some(dir));
        }
        plan.reads("--init-from", self.init_from.as_deref())
            .fills("--out", Some(&self.out));
        plan
    }
}
