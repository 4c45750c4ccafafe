//! The learned predictors on the command line: `train`, `predict`, and what `cornell-eval`,
//! `trial` and `batch` need to load a checkpoint folder or a TorchScript file (`--model`).

use anyhow::Result;
use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressStyle};
use simgrasp::cornell::{Dataset, SplitKind};
use simgrasp::predict::Predictor;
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

#[derive(clap::Args)]
pub struct TrainArgs {
    /// The Cornell-layout dataset folder.
    #[arg(long, value_name = "DIR")]
    pub dataset: PathBuf,
    /// The checkpoint folder: written after every epoch; an existing one resumes.
    #[arg(long, value_name = "CKPT_DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub recipe: RecipeArgs,
    /// How images are grouped into folds.
    #[arg(long, value_enum, default_value = "image")]
    pub split: super::SplitArg,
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
) -> Result<simgrasp::predict::learned::CheckpointMeta> {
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
        TrainEvent::Epoch(e) => {
            let fmt = |v: Option<f64>, pct: bool| match v {
                Some(v) if pct => format!("{:.1}%", 100.0 * v),
                Some(v) => format!("{v:.4}"),
                None => "-".into(),
            };
            let line = format!(
                "{label} epoch {:>3} stage {} lr {:.2e}: train loss {:.4}, val loss {}, val accuracy {} ({:.1} s)",
                e.epoch + 1,
                e.stage,
                e.lr,
                e.train_loss,
                fmt(e.val_loss, false),
                fmt(e.val_accuracy, true),
                e.wall_s
            );
            bar.suspend(|| println!("{line}"));
        }
    })?;
    bar.finish_and_clear();
    Ok(meta)
}

pub fn train_command(args: TrainArgs) -> Result<()> {
    let dataset = Dataset::open(&args.dataset)?;
    let mut config = args.recipe.config(
        args.split.into(),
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

/// `network` with `--map-width` and `--peak-distance` applied, each when given.
pub fn with_map_decoding(
    network: simgrasp::predict::learned::NetPredictor,
    script: &ScriptInputArgs,
) -> simgrasp::predict::learned::NetPredictor {
    let network = match script.map_width {
        Some(reading) => network.with_width_reading(reading.into()),
        None => network,
    };
    match script.peak_distance {
        Some(px) => network.with_peak_distance(px as usize),
        None => network,
    }
}

/// The committed learned predictor's checkpoint folder, inside a simgrasp tree.
const LEARNED_MODEL: &str = "models/ggcnn-rgbd-synth";

/// The least distance between the learned predictor's peaks, px, unless `--peak-distance` says
/// otherwise: with `--screen`, more rectangles per object to choose among (models/README.md).
pub const LEARNED_PEAK_DISTANCE_PX: u32 = 5;

/// `--predictor learned`: the committed map network, read with `script`'s `--map-width` and
/// `--peak-distance` when given, each of its rectangles followed by itself opened to the widest
/// the gripper executes ([`simgrasp::predict::WidestToo`]).
pub fn learned(script: &ScriptInputArgs) -> Result<Box<dyn simgrasp::predict::Predictor>> {
    let candidates = simgrasp::util::fsutil::shipped_candidates(LEARNED_MODEL);
    let Some(dir) = candidates.iter().find(|d| d.is_dir()) else {
        let tried: Vec<String> = candidates.iter().map(|d| d.display().to_string()).collect();
        return Err(simgrasp::Error::invalid(
            "--predictor learned",
            format!(
                "needs the committed checkpoint {LEARNED_MODEL}, found in none of {}: pass --model CKPT_DIR, or --predictor analytic",
                tried.join(", ")
            ),
        )
        .into());
    };
    let script = ScriptInputArgs {
        peak_distance: script.peak_distance.or(Some(LEARNED_PEAK_DISTANCE_PX)),
        ..*script
    };
    let network = load_model(dir, DeviceArg::Auto, false, &script)?;
    Ok(Box::new(simgrasp::predict::WidestToo::new(network)))
}

/// A loaded `--model`, kept as what it is so that its maps can be drawn.
enum LoadedModel {
    Network(Box<simgrasp::predict::learned::NetPredictor>),
    Script(simgrasp::predict::learned::TorchScriptPredictor),
}

/// A map network's maps of one image and where each map pixel's centre falls in the image.
type ImageMaps = (
    simgrasp::predict::learned::maps::GraspMaps,
    Box<dyn Fn(f64, f64) -> (f64, f64)>,
    Box<dyn Fn(&simgrasp::Grasp5) -> simgrasp::Grasp5>,
);

impl LoadedModel {
    fn predictor(&self) -> &dyn Predictor {
        match self {
            LoadedModel::Network(n) => n.as_ref(),
            LoadedModel::Script(s) => s,
        }
    }

    /// The maps of `rgbd`, with the map-to-image point map and the image-to-map grasp map;
    /// `None` for a rectangle regressor.
    fn maps(&self, rgbd: &simgrasp::Rgbd) -> Result<Option<ImageMaps>> {
        let cropped = |maps, frame: simgrasp::predict::learned::CropFrame| -> ImageMaps {
            (
                maps,
                Box::new(move |u, v| frame.to_image(u, v)),
                Box::new(move |g| frame.grasp_to_input(g)),
            )
        };
        Ok(match self {
            LoadedModel::Network(n) => n.maps(rgbd)?.map(|(maps, frame)| cropped(maps, frame)),
            LoadedModel::Script(s) => s.maps(rgbd)?.map(|(maps, frame)| match frame {
                Some(frame) => cropped(maps, frame),
                // The `simgrasp` preset: the maps are the image's pixels.
                None => {
                    let whole: ImageMaps = (maps, Box::new(|u, v| (u, v)), Box::new(|g| *g));
                    whole
                }
            }),
        })
    }
}

/// A predictor from `--model`: a checkpoint folder (made by `train`) or a TorchScript file.
pub fn load_model(
    path: &Path,
    device: DeviceArg,
    half: bool,
    script: &ScriptInputArgs,
) -> Result<Box<dyn Predictor>> {
    Ok(match load_model_as_is(path, device, half, script)? {
        LoadedModel::Network(n) => n,
        LoadedModel::Script(s) => Box::new(s),
    })
}

/// [`load_model`], keeping the kind of model.
fn load_model_as_is(
    path: &Path,
    device: DeviceArg,
    half: bool,
    script: &ScriptInputArgs,
) -> Result<LoadedModel> {
    if path.is_dir() {
        if script.input_preset.is_some() || script.input_modality.is_some() {
            return Err(simgrasp::Error::invalid(
                "--input-preset",
                "applies to TorchScript files; a checkpoint folder records its own input",
            )
            .into());
        }
        let network = simgrasp::predict::learned::NetPredictor::load(path, device.into(), half)?;
        return Ok(LoadedModel::Network(Box::new(with_map_decoding(
            network, script,
        ))));
    }
    if half {
        return Err(simgrasp::Error::invalid(
            "--half",
            "applies to checkpoint folders; a TorchScript file runs in the precision it was saved in",
        )
        .into());
    }
    let module = simgrasp::predict::learned::TorchScriptPredictor::load_with(
        path,
        device.into(),
        script.input(),
    )?;
    let module = match script.map_width {
        Some(reading) => module.with_width_reading(reading.into()),
        None => module,
    };
    Ok(LoadedModel::Script(match script.peak_distance {
        Some(px) => module.with_peak_distance(px as usize),
        None => module,
    }))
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
    /// The library's form.
    pub fn input(&self) -> simgrasp::predict::learned::ScriptInput {
        use simgrasp::predict::learned::maps::input::InputPreset;
        simgrasp::predict::learned::ScriptInput {
            preset: match self.input_preset {
                None | Some(PresetArg::Simgrasp) => InputPreset::Simgrasp,
                Some(PresetArg::Grconvnet) => InputPreset::Grconvnet,
                Some(PresetArg::Ggcnn) => InputPreset::Ggcnn,
            },
            modality: self.input_modality.map(Into::into),
        }
    }
}

#[derive(clap::Args)]
pub struct PredictArgs {
    /// A checkpoint folder (made by `simgrasp train`) or a TorchScript file.
    #[arg(long, value_name = "CKPT_DIR|FILE")]
    pub model: PathBuf,
    /// The colour image (PNG).
    #[arg(long, value_name = "FILE")]
    pub rgb: PathBuf,
    /// The depth: a float32 TIFF in metres (pcdNNNNd.tiff, render's depth.tiff), a 16-bit PNG in
    /// millimetres (render's depth.png), or a Cornell point cloud (pcdNNNN.txt).
    #[arg(long, value_name = "FILE")]
    pub depth: PathBuf,
    #[command(flatten)]
    pub script: ScriptInputArgs,
    /// Where to draw the rectangles (PNG). Default: beside the colour image, STEM_pred.png.
    #[arg(long, value_name = "FILE")]
    pub overlay: Option<PathBuf>,
    /// For a map network: also draw its four maps here (PNG): the input crop with the five best
    /// rectangles, quality, angle and opening side by side (docs/grasp-maps.md).
    #[arg(long, value_name = "FILE")]
    pub maps: Option<PathBuf>,
    /// Where to run.
    #[arg(long, value_enum, default_value = "auto")]
    pub device: DeviceArg,
    /// Half precision: float16 on CUDA, bfloat16 on the CPU.
    #[arg(long)]
    pub half: bool,
}

fn read_depth(
    path: &Path,
    width: u32,
    height: u32,
) -> Result<simgrasp::perception::rgbd::DepthImage> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match ext.as_deref() {
        Some("tif" | "tiff") => simgrasp::perception::depth_tiff::read_depth_tiff(path)?,
        Some("txt" | "pcd") => simgrasp::cornell::read_pcd_depth(path, width, height)?,
        Some("png") => {
            let img = image::open(path)
                .map_err(|e| simgrasp::Error::Image {
                    path: path.to_path_buf(),
                    message: format!("not a readable PNG: {e}"),
                })?
                .to_luma16();
            let metres = img
                .pixels()
                .map(|p| {
                    if p[0] == 0 {
                        f32::NAN
                    } else {
                        f32::from(p[0]) / 1000.0
                    }
                })
                .collect();
            simgrasp::perception::rgbd::DepthImage::from_vec(img.width(), img.height(), metres)
                .expect("sizes agree")
        }
        _ => {
            return Err(simgrasp::Error::dataset(
                path,
                "unknown depth format: expected .tiff (float32 metres), .png (16-bit millimetres) or a Cornell point cloud .txt",
            )
            .into());
        }
    })
}

pub fn predict_command(args: PredictArgs) -> Result<()> {
    let loaded = load_model_as_is(&args.model, args.device, args.half, &args.script)?;
    let predictor = loaded.predictor();
    if args.maps.is_some()
        && let LoadedModel::Network(n) = &loaded
        && !n.meta().model.arch.is_map()
    {
        return Err(simgrasp::Error::invalid(
            "--maps",
            format!(
                "draws a map network's maps; {} is a rectangle regressor ({})",
                args.model.display(),
                n.meta().model.label()
            ),
        )
        .into());
    }
    let rgb = image::open(&args.rgb)
        .map_err(|e| simgrasp::Error::Image {
            path: args.rgb.clone(),
            message: format!("not a readable image: {e}"),
        })?
        .to_rgb8();
    let depth = read_depth(&args.depth, rgb.width(), rgb.height())?;
    if (depth.width(), depth.height()) != rgb.dimensions() {
        return Err(simgrasp::Error::SizeMismatch {
            rgb_path: args.rgb.clone(),
            rgb_width: rgb.width(),
            rgb_height: rgb.height(),
            depth_path: args.depth.clone(),
            depth_width: depth.width(),
            depth_height: depth.height(),
        }
        .into());
    }
    let rgbd = simgrasp::perception::rgbd::Rgbd {
        rgb,
        depth,
        depth_kind: simgrasp::perception::rgbd::DepthKind::CameraZ,
        camera: None,
    };
    let start = std::time::Instant::now();
    let grasps = predictor.predict(&rgbd)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    println!(
        "{} on {} ({ms:.1} ms)",
        predictor.name(),
        args.rgb.display()
    );
    println!("rank  x_px     y_px     angle_deg  opening_px  plate_px");
    for (i, g) in grasps.iter().enumerate() {
        println!(
            "{:>4}  {:>7.1}  {:>7.1}  {:>9.1}  {:>10.1}  {:>8.1}",
            i + 1,
            g.x_px,
            g.y_px,
            g.angle_rad.to_degrees(),
            g.opening_px,
            g.plate_px
        );
    }
    if grasps.is_empty() {
        println!("no rectangle");
    }
    let overlay_path = args.overlay.clone().unwrap_or_else(|| {
        let stem = args
            .rgb
            .file_stem()
            .map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
        args.rgb.with_file_name(format!("{stem}_pred.png"))
    });
    let picture = simgrasp::grasp::overlay::overlay(&rgbd.rgb, &[], &[], &grasps, 1);
    simgrasp::util::fsutil::write_png(&overlay_path, &picture)?;
    println!("overlay written to {}", overlay_path.display());
    if let Some(path) = &args.maps {
        let Some((maps, to_image, to_maps)) = loaded.maps(&rgbd)? else {
            return Err(simgrasp::Error::invalid(
                "--maps",
                format!(
                    "draws a map network's maps; {} returns rectangles",
                    args.model.display()
                ),
            )
            .into());
        };
        let best: Vec<simgrasp::Grasp5> = grasps.iter().take(5).map(to_maps).collect();
        let figure = simgrasp::predict::learned::maps::figure::maps_figure(
            &rgbd.rgb, to_image, &maps, &best,
        )?;
        simgrasp::util::fsutil::write_png(path, &figure)?;
        println!("maps written to {}", path.display());
    }
    Ok(())
}
