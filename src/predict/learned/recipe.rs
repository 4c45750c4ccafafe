//! The network and training recipe a command line asks for ([`Recipe`], a `clap::Args` group that
//! `train` and `cornell-eval --train` flatten): the kind of network, its inputs and losses, the
//! optimiser, the epochs and rates, the augmentation and the device, each at the paper's default
//! unless given; [`Recipe::config`] makes the [`TrainConfig`] of one fold.

use super::config::{
    Arch, Augment, Backbone, DepthReference, Encoding, Modality, ModelConfig, PositiveRule,
    QualityLoss, WidthLoss,
};
use super::optimizer::OptimizerKind;
use super::train::TrainConfig;
use crate::cornell::SplitKind;
use crate::util::torch::DeviceRequest;
use std::path::PathBuf;

/// The network and its training recipe, as `train` and `cornell-eval --train` take them.
#[derive(clap::Args, Debug, Clone)]
pub struct Recipe {
    /// The kind of network.
    #[arg(long, value_enum, default_value = "multimodal")]
    pub arch: Arch,
    /// The backbone of each stream (the map networks have none).
    #[arg(long, value_enum, default_value = "resnet50")]
    pub backbone: Backbone,
    /// The map networks' input channels. Default: depth for ggcnn (the original), rgbd for
    /// grconvnet.
    #[arg(long, value_enum)]
    pub modality: Option<Modality>,
    /// GR-ConvNet's channel width.
    #[arg(long, default_value_t = 32, value_name = "N")]
    pub channel_width: i64,
    /// What depth is measured from: the crop's own rule (the map networks' mean, as the reference
    /// code; the regressors' nearest-to-farthest range) or the support surface fitted under the
    /// objects (height over the table, whatever the depth's definition or the camera's pose;
    /// docs/grasp-maps.md).
    #[arg(long, value_enum, default_value = "mean")]
    pub depth_reference: DepthReference,
    /// Where a map network's width error counts: at every pixel (the reference code's; the map
    /// is then read as the width over the quality) or only where a grasp is centred (the map is
    /// then the opening itself). The rectangle regressors ignore it. docs/grasp-maps.md.
    /// Default: everywhere, grasps with `--quality-loss tried` (which needs it).
    #[arg(long, value_enum)]
    pub width_loss: Option<WidthLoss>,
    /// Where a map network's quality error counts: at every pixel, 0 wherever no positive is
    /// centred (the reference code's), or only where a candidate was tried, positives 1 and
    /// negatives 0 (the map is then the chance a grasp centred there lifts; the angle and the
    /// width count where one lifted). The rectangle regressors ignore it. docs/grasp-maps.md.
    #[arg(long, value_enum, default_value = "everywhere")]
    pub quality_loss: QualityLoss,
    /// The optimiser. Default: sgd for the paper's networks, adam for ggcnn and grconvnet.
    #[arg(long, value_enum)]
    pub optimizer: Option<OptimizerKind>,
    /// How rectangles are regressed.
    #[arg(long, value_enum, default_value = "angle")]
    pub encoding: Encoding,
    /// Stage-1 epochs (backbones frozen when pretrained weights are given). Default: 50
    /// multi-modal and map networks, 30 uni-modal.
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Stage-2 epochs: everything fine-tunes at --finetune-lr, halved on plateau.
    #[arg(long, default_value_t = 20)]
    pub finetune_epochs: usize,
    /// Batch size.
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(2..))]
    pub batch: u32,
    /// Stage-1 learning rate. Default: 6e-4 multi-modal, 1e-3 uni-modal and map networks.
    #[arg(long)]
    pub lr: Option<f64>,
    /// Stage-2 starting learning rate. Default: a tenth of --lr.
    #[arg(long)]
    pub finetune_lr: Option<f64>,
    /// ResNet weights in torchvision's layout, saved as safetensors (see docs/learning.md for the
    /// one-line conversion). Without it training starts from scratch.
    #[arg(long, value_name = "FILE")]
    pub backbone_weights: Option<PathBuf>,
    /// Training augmentation: the largest rotation of a crop either way, degrees.
    #[arg(long, default_value_t = 15.0, value_name = "DEG")]
    pub rotate_deg: f64,
    /// Training augmentation: the largest shift of a crop, as a fraction of its side.
    #[arg(long, default_value_t = 0.1, value_name = "FRACTION")]
    pub shift: f64,
    /// Which positive an image trains on in a step: random (the paper's), or the one nearest the
    /// network's current output (it then settles on one grasp instead of their average).
    #[arg(long, value_enum, default_value = "random")]
    pub positive: PositiveRule,
    /// Where to run.
    #[arg(long, value_enum, default_value = "auto")]
    pub device: DeviceRequest,
}

impl Recipe {
    /// The library's training settings for fold `fold`.
    pub fn config(
        &self,
        split: SplitKind,
        folds: usize,
        fold: usize,
        seed: u64,
        out_dir: PathBuf,
    ) -> TrainConfig {
        let mut model = ModelConfig::new(self.arch, self.backbone);
        model.encoding = self.encoding;
        if let Some(m) = self.modality {
            model.modality = m;
        }
        model.channel_width = self.channel_width;
        model.depth_reference = self.depth_reference;
        model.quality_loss = self.quality_loss;
        model.width_loss = self.width_loss.unwrap_or(match self.quality_loss {
            QualityLoss::Everywhere => WidthLoss::Everywhere,
            QualityLoss::Tried => WidthLoss::Grasps,
        });
        let mut config = TrainConfig::paper(model, out_dir);
        if let Some(o) = self.optimizer {
            config.optimizer = o;
        }
        if let Some(e) = self.epochs {
            config.epochs = e;
        }
        if let Some(lr) = self.lr {
            config.lr = lr;
            config.finetune_lr = lr / 10.0;
        }
        if let Some(lr) = self.finetune_lr {
            config.finetune_lr = lr;
        }
        config.finetune_epochs = self.finetune_epochs;
        config.batch = self.batch as usize;
        config.split = split;
        config.folds = folds;
        config.fold = fold;
        config.seed = seed;
        config.device = self.device;
        config.backbone_weights = self.backbone_weights.clone();
        config.positive = self.positive;
        config.augment = Augment {
            rotation_deg: self.rotate_deg,
            shift: self.shift,
        };
        config
    }
}
