//! The learned predictors on the command line: `train`, `predict`, and what `cornell-eval`,
//! `trial` and `batch` need to load a checkpoint folder or a TorchScript file (`--model`).

use anyhow::Result;
use clap::ValueEnum;
use simgrasp::cornell::SplitKind;
use simgrasp::predict::Predictor;
use simgrasp::predict::learned::{
    LoadedModel, MapReading, ModelSpec, ScriptInput, learned_default,
};
use simgrasp::util::torch::DeviceRequest;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, ValueEnum)]
pub enum DeviceArg {
    /// CUDA when libtorch sees a GPU, else the CPU.
    Auto,
    /// The CPU.
    Cpu,
    /// The first CUDA device (an error without one).
    Cuda,
}

impl From<DeviceArg> for DeviceRequest {
    fn from(d: DeviceArg) -> Self {
        match d {
            DeviceArg::Auto => DeviceRequest::Auto,
            DeviceArg::Cpu => DeviceRequest::Cpu,
            DeviceArg::Cuda => DeviceRequest::Cuda,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ArchArg {
    /// RGB and depth backbones, features concatenated, three FC layers (the paper's).
    Multimodal,
    /// One backbone on RGB, two FC layers.
    UnimodalRgb,
    /// One backbone on RGD (blue replaced by depth), two FC layers.
    UnimodalRgd,
    /// The multi-modal network with a 2-way softmax: is this rectangle a good grasp?
    Graspability,
    /// GG-CNN (Morrison et al. 2018): four grasp maps from a 300 x 300 crop, 62 k parameters.
    Ggcnn,
    /// GR-ConvNet (Kumra et al. 2020, grconvnet3): four grasp maps from a 224 x 224 crop.
    Grconvnet,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ModalityArg {
    /// Depth only.
    Depth,
    /// Depth, then RGB.
    Rgbd,
}

impl From<ModalityArg> for simgrasp::predict::learned::Modality {
    fn from(m: ModalityArg) -> Self {
        match m {
            ModalityArg::Depth => simgrasp::predict::learned::Modality::Depth,
            ModalityArg::Rgbd => simgrasp::predict::learned::Modality::Rgbd,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum DepthReferenceArg {
    /// The crop's mean (the reference code's).
    Mean,
    /// The support surface fitted under the objects: depth becomes height over the table.
    Support,
}

impl From<DepthReferenceArg> for simgrasp::predict::learned::DepthReference {
    fn from(d: DepthReferenceArg) -> Self {
        match d {
            DepthReferenceArg::Mean => simgrasp::predict::learned::DepthReference::Mean,
            DepthReferenceArg::Support => simgrasp::predict::learned::DepthReference::Support,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum WidthLossArg {
    /// At every pixel, zeros between the grasps included (the reference code's).
    Everywhere,
    /// Only at the pixels where a grasp is centred (quality target 1).
    Grasps,
}

impl From<WidthLossArg> for simgrasp::predict::learned::WidthLoss {
    fn from(w: WidthLossArg) -> Self {
        match w {
            WidthLossArg::Everywhere => simgrasp::predict::learned::WidthLoss::Everywhere,
            WidthLossArg::Grasps => simgrasp::predict::learned::WidthLoss::Grasps,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum OptimizerArg {
    /// SGD, momentum 0.9, weight decay 1e-6 (the paper's).
    Sgd,
    /// Adam (the map networks' references').
    Adam,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum BackboneArg {
    /// ResNet-50 (the paper's).
    Resnet50,
    /// ResNet-34.
    Resnet34,
    /// ResNet-18.
    Resnet18,
    /// A small residual network for CPUs and tests.
    Tiny,
}

impl From<ArchArg> for simgrasp::predict::learned::Arch {
    fn from(a: ArchArg) -> Self {
        use simgrasp::predict::learned::Arch;
        match a {
            ArchArg::Multimodal => Arch::Multimodal,
            ArchArg::UnimodalRgb => Arch::UnimodalRgb,
            ArchArg::UnimodalRgd => Arch::UnimodalRgd,
            ArchArg::Graspability => Arch::Graspability,
            ArchArg::Ggcnn => Arch::Ggcnn,
            ArchArg::Grconvnet => Arch::Grconvnet,
        }
    }
}

impl From<BackboneArg> for simgrasp::predict::learned::Backbone {
    fn from(b: BackboneArg) -> Self {
        use simgrasp::predict::learned::Backbone;
        match b {
            BackboneArg::Resnet50 => Backbone::Resnet50,
            BackboneArg::Resnet34 => Backbone::Resnet34,
            BackboneArg::Resnet18 => Backbone::Resnet18,
            BackboneArg::Tiny => Backbone::Tiny,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum EncodingArg {
    /// (x, y, cos 2θ, sin 2θ, opening, plate): no wrap at ±90°.
    SinCos,
    /// (x, y, θ, opening, plate): the paper's.
    Angle,
}

/// The network and recipe flags shared by `train` and `cornell-eval --train`.
#[derive(clap::Args, Clone)]
pub struct RecipeArgs {
    /// The kind of network.
    #[arg(long, value_enum, default_value = "multimodal")]
    pub arch: ArchArg,
    /// The backbone of each stream (the map networks have none).
    #[arg(long, value_enum, default_value = "resnet50")]
    pub backbone: BackboneArg,
    /// The map networks' input channels. Default: depth for ggcnn (the original), rgbd for
    /// grconvnet.
    #[arg(long, value_enum)]
    pub modality: Option<ModalityArg>,
    /// GR-ConvNet's channel width.
    #[arg(long, default_value_t = 32, value_name = "N")]
    pub channel_width: i64,
    /// What depth is measured from: the crop's own rule (the map networks' mean, as the reference
    /// code; the regressors' nearest-to-farthest range) or the support surface fitted under the
    /// objects (height over the table, whatever the depth's definition or the camera's pose;
    /// docs/grasp-maps.md).
    #[arg(long, value_enum, default_value = "mean")]
    pub depth_reference: DepthReferenceArg,
    /// Where a map network's width error counts: at every pixel (the reference code's; the map
    /// is then read as the width over the quality) or only where a grasp is centred (the map is
    /// then the opening itself). The rectangle regressors ignore it. docs/grasp-maps.md.
    #[arg(long, value_enum, default_value = "everywhere")]
    pub width_loss: WidthLossArg,
    /// The optimiser. Default: sgd for the paper's networks, adam for ggcnn and grconvnet.
    #[arg(long, value_enum)]
    pub optimizer: Option<OptimizerArg>,
    /// How rectangles are regressed.
    #[arg(long, value_enum, default_value = "angle")]
    pub encoding: EncodingArg,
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
    pub positive: PositiveArg,
    /// Where to run.
    #[arg(long, value_enum, default_value = "auto")]
    pub device: DeviceArg,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum PositiveArg {
    /// Uniform among the positives inside the crop.
    Random,
    /// The positive nearest the network's current output.
    Nearest,
}

impl RecipeArgs {
    /// The library's training settings for fold `fold`.
    pub fn config(
        &self,
        split: SplitKind,
        folds: usize,
        fold: usize,
        seed: u64,
        out_dir: PathBuf,
    ) -> simgrasp::predict::learned::TrainConfig {
        use simgrasp::predict::learned::{Arch, Backbone, Encoding, ModelConfig, TrainConfig};
        let mut model = ModelConfig::new(Arch::from(self.arch), Backbone::from(self.backbone));
        model.encoding = match self.encoding {
            EncodingArg::SinCos => Encoding::SinCos,
            EncodingArg::Angle => Encoding::Angle,
        };
        if let Some(m) = self.modality {
            model.modality = m.into();
        }
        model.channel_width = self.channel_width;
        model.depth_reference = self.depth_reference.into();
        model.width_loss = self.width_loss.into();
        let mut config = TrainConfig::paper(model, out_dir);
        if let Some(o) = self.optimizer {
            config.optimizer = match o {
                OptimizerArg::Sgd => simgrasp::predict::learned::OptimizerKind::Sgd,
                OptimizerArg::Adam => simgrasp::predict::learned::OptimizerKind::Adam,
            };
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
        config.device = self.device.into();
        config.backbone_weights = self.backbone_weights.clone();
        config.positive = match self.positive {
            PositiveArg::Random => simgrasp::predict::learned::PositiveRule::Random,
            PositiveArg::Nearest => simgrasp::predict::learned::PositiveRule::Nearest,
        };
        config.augment = simgrasp::predict::learned::Augment {
            rotation_deg: self.rotate_deg,
            shift: self.shift,
        };
        config
    }
}

/// A predictor from `--model`: a checkpoint folder (made by `train`) or a TorchScript file.
pub fn load_model(
    path: &Path,
    device: DeviceArg,
    half: bool,
    script: &ScriptInputArgs,
) -> Result<Box<dyn Predictor>> {
    Ok(LoadedModel::load(&script.spec(path, device, half))?.into_predictor())
}

/// `--predictor learned` ([`learned_default`]), read with `script`'s `--map-width` and
/// `--peak-distance` when given.
pub fn learned(script: &ScriptInputArgs) -> Result<Box<dyn Predictor>> {
    Ok(learned_default(script.script_input(), script.reading())?)
}

#[derive(Clone, Copy, ValueEnum)]
pub enum PresetArg {
    /// The whole image, [1, 4, H, W]: RGB in [0, 1], then depth in metres.
    Simgrasp,
    /// GR-ConvNet's: the 224 px centre crop, depth then RGB, each minus its mean.
    Grconvnet,
    /// GG-CNN's: the 300 px centre crop, depth (clipped to ±1 m about its mean).
    Ggcnn,
}

/// How a map network's width map is read at a peak (docs/grasp-maps.md).
#[derive(Clone, Copy, ValueEnum)]
pub enum MapWidthArg {
    /// The reference post-processing's: the width map as it is.
    Reference,
    /// The width map divided by the quality map at the peak: the opening of the grasps found
    /// there, for networks trained on targets that are 0 where no grasp is.
    Conditional,
}

impl From<MapWidthArg> for simgrasp::predict::learned::maps::decode::WidthReading {
    fn from(a: MapWidthArg) -> Self {
        match a {
            MapWidthArg::Reference => Self::Reference,
            MapWidthArg::Conditional => Self::Conditional,
        }
    }
}

/// How a `--model`'s input is made (TorchScript files) and its grasp maps are read.
#[derive(clap::Args, Clone, Copy, Default)]
pub struct ScriptInputArgs {
    /// For a TorchScript --model: the input its network expects: crop, channel order and
    /// normalisation, each as the reference code makes it (docs/file-formats.md). Default: simgrasp.
    #[arg(long, value_enum, value_name = "PRESET")]
    pub input_preset: Option<PresetArg>,
    /// For a TorchScript --model with the ggcnn or grconvnet preset: its channels. Default: depth
    /// for ggcnn, rgbd for grconvnet.
    #[arg(long, value_enum, value_name = "MODALITY")]
    pub input_modality: Option<ModalityArg>,
    /// For a map network (GG-CNN, GR-ConvNet, a TorchScript module returning maps): how the
    /// opening is read from its width map. Default: conditional for checkpoint folders (simgrasp
    /// trained them on its own targets), reference for TorchScript files (their own
    /// post-processing).
    #[arg(long, value_enum, value_name = "READING")]
    pub map_width: Option<MapWidthArg>,
    /// For a map network: the least distance between two quality peaks, in the maps' pixels
    /// (Chebyshev; scikit-image's `min_distance`). Default 20, the reference post-processing's,
    /// and 5 for `--predictor learned`; a smaller one proposes more rectangles per object, for
    /// `--screen` to choose among.
    #[arg(long, value_name = "PX", value_parser = clap::value_parser!(u32).range(1..=100))]
    pub peak_distance: Option<u32>,
}

impl ScriptInputArgs {
    /// A TorchScript file's input as the flags give it; `None` when neither is given.
    pub fn script_input(&self) -> Option<ScriptInput> {
        use simgrasp::predict::learned::maps::input::InputPreset;
        (self.input_preset.is_some() || self.input_modality.is_some()).then(|| ScriptInput {
            preset: match self.input_preset {
                None | Some(PresetArg::Simgrasp) => InputPreset::Simgrasp,
                Some(PresetArg::Grconvnet) => InputPreset::Grconvnet,
                Some(PresetArg::Ggcnn) => InputPreset::Ggcnn,
            },
            modality: self.input_modality.map(Into::into),
        })
    }

    /// How a map network's maps are read, as the flags say.
    pub fn reading(&self) -> MapReading {
        MapReading {
            width: self.map_width.map(Into::into),
            peak_distance_px: self.peak_distance,
        }
    }

    /// What `--model PATH` loads with these flags.
    pub fn spec(&self, path: &Path, device: DeviceArg, half: bool) -> ModelSpec {
        ModelSpec {
            path: path.to_path_buf(),
            device: device.into(),
            half,
            script_input: self.script_input(),
            reading: self.reading(),
        }
    }
}
