//! What a network is: its kind, backbone, output encoding and input geometry. Stored in every
//! checkpoint, so a checkpoint folder rebuilds its own network.

use serde::{Deserialize, Serialize};

/// Which channels a map network takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Modality {
    /// Depth only (one channel): the original GG-CNN.
    Depth,
    /// Depth, then R, G, B (four channels): GR-ConvNet's default.
    #[default]
    Rgbd,
}

impl Modality {
    /// Input channels.
    pub fn channels(self) -> usize {
        match self {
            Modality::Depth => 1,
            Modality::Rgbd => 4,
        }
    }

    /// The name used on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Modality::Depth => "depth",
            Modality::Rgbd => "rgbd",
        }
    }
}

/// What a map network's depth is measured from (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum DepthReference {
    /// The crop's mean depth: the reference code's, and the only one a TorchScript file gets.
    #[default]
    Mean,
    /// The fitted support surface; the mean where none can be fitted.
    Support,
}

impl DepthReference {
    /// The name used on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            DepthReference::Mean => "mean",
            DepthReference::Support => "support",
        }
    }
}

/// Where the width map's error counts in training (`train --width-loss`), and so how a network
/// trained that way is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum WidthLoss {
    /// At every pixel, as the reference code's `compute_loss`. The width target is 0 wherever
    /// the quality's is, so the map learns P(grasp) x E[opening | grasp] and is read as the
    /// conditional mean (`maps::decode::WidthReading::Conditional`).
    #[default]
    Everywhere,
    /// Only at the pixels whose quality target is 1 (a grasp is centred there), averaged over
    /// every pixel as before, so a grasp pixel weighs what it did. Nothing pulls the width
    /// towards 0 between grasps, so the map learns the opening itself and is read as it is
    /// (`maps::decode::WidthReading::Reference`); thin centre thirds (a 9 px pinch of a bowl's rim) keep
    /// their opening instead of being blurred into the zeros around them.
    Grasps,
}

/// Where a map network's quality error counts in training (`train --quality-loss`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum QualityLoss {
    /// At every pixel, as the reference code's `compute_loss`: 1 inside a positive's centre
    /// third, 0 everywhere else, so the map learns P(a labelled grasp is centred here). Right for
    /// dense human labels; with 20 candidates tried an image, every untried place that would
    /// have lifted is taught as a failure.
    #[default]
    Everywhere,
    /// Only inside the centre thirds of the candidates tried (positives 1, negatives 0), so the
    /// map learns P(lift | a grasp centred here is tried) and an untried place teaches nothing;
    /// the angle and the width count only where a grasp lifted (so it needs
    /// [`WidthLoss::Grasps`]: training refuses it with [`WidthLoss::Everywhere`]). Each map's
    /// error is still averaged over every pixel.
    Tried,
}

impl QualityLoss {
    /// Planes of a map network's training target: the four maps, and the tried mask with
    /// [`QualityLoss::Tried`].
    pub fn target_planes(self) -> usize {
        match self {
            QualityLoss::Everywhere => 4,
            QualityLoss::Tried => 5,
        }
    }
}

/// The kind of network (`--arch`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Arch {
    /// Two backbones, RGB and depth (as 3 channels); L2-normalised features concatenated; three
    /// fully connected layers (ReLU, dropout after the first two). The paper's model.
    Multimodal,
    /// One backbone on RGB; two fully connected layers (ReLU, dropout after the first).
    UnimodalRgb,
    /// One backbone on RGD (blue replaced by depth); two fully connected layers.
    UnimodalRgd,
    /// The multi-modal network with a 2-way softmax head: is this rectangle a good grasp?
    Graspability,
    /// GG-CNN (Morrison et al. 2018), the original: a fully convolutional network from a 300 x 300
    /// crop to four grasp maps (see `ggcnn`).
    Ggcnn,
    /// GR-ConvNet (Kumra et al. 2020, `grconvnet3`): a residual fully convolutional network from a
    /// 224 x 224 crop to four grasp maps (see `grconvnet`).
    Grconvnet,
}

impl Arch {
    /// The name used on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Arch::Multimodal => "multimodal",
            Arch::UnimodalRgb => "unimodal-rgb",
            Arch::UnimodalRgd => "unimodal-rgd",
            Arch::Graspability => "graspability",
            Arch::Ggcnn => "ggcnn",
            Arch::Grconvnet => "grconvnet",
        }
    }

    /// Whether it outputs grasp maps (quality, cos 2θ, sin 2θ, width per pixel) rather than one
    /// rectangle.
    pub fn is_map(self) -> bool {
        matches!(self, Arch::Ggcnn | Arch::Grconvnet)
    }

    /// Whether the network has an RGB and a depth backbone.
    pub fn is_two_stream(self) -> bool {
        matches!(self, Arch::Multimodal | Arch::Graspability)
    }

    /// The paper's stage-1 learning rate and epochs: 6e-4 and 50 for the multi-modal networks,
    /// 1e-3 and 30 for the uni-modal ones; for the map networks their references' Adam rate and
    /// epochs, 1e-3 and 50.
    pub fn paper_stage1(self) -> (f64, usize) {
        if self.is_map() {
            (1e-3, 50)
        } else if self.is_two_stream() {
            (6e-4, 50)
        } else {
            (1e-3, 30)
        }
    }
}

/// The feature extractor (`--backbone`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Backbone {
    /// ResNet-50 (bottleneck blocks 3-4-6-3, 2048-d features): the paper's.
    Resnet50,
    /// ResNet-34 (basic blocks 3-4-6-3, 512-d).
    Resnet34,
    /// ResNet-18 (basic blocks 2-2-2-2, 512-d).
    Resnet18,
    /// A small residual network (basic blocks 1-1-1-1, widths 16-32-64-128, 128-d) that trains in
    /// minutes on 2 CPU cores.
    Tiny,
}

impl Backbone {
    /// The name used on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Backbone::Resnet50 => "resnet50",
            Backbone::Resnet34 => "resnet34",
            Backbone::Resnet18 => "resnet18",
            Backbone::Tiny => "tiny",
        }
    }
}

/// How a rectangle is written as the regression target (in the 224 x 224 crop's frame).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Encoding {
    /// `(x/224, y/224, cos 2θ, sin 2θ, opening/224, plate/224)`: no wrap at ±90°.
    SinCos,
    /// `(x/224, y/224, θ/(π/2), opening/224, plate/224)`: the paper's, wrapping at ±90°.
    Angle,
}

impl Encoding {
    /// Outputs of the regression head.
    pub fn outputs(self) -> i64 {
        match self {
            Encoding::SinCos => 6,
            Encoding::Angle => 5,
        }
    }
}

/// Everything needed to rebuild a network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// The kind of network.
    pub arch: Arch,
    /// The backbone (both streams use the same one).
    pub backbone: Backbone,
    /// The rectangle encoding (ignored by `graspability`).
    pub encoding: Encoding,
    /// Side of the square network input, pixels (224).
    pub input_px: u32,
    /// Side of the fixed centre crop as a fraction of the image's shorter side (2/3: 320 px of
    /// Cornell's 640 x 480), resized to `input_px`.
    pub crop_fraction: f64,
    /// Width of the hidden fully connected layers (512).
    pub hidden: i64,
    /// Dropout probability after the hidden layers (0.5); GR-ConvNet's before its heads (0.1).
    pub dropout: f64,
    /// The map networks' input channels (GG-CNN depth by default, GR-ConvNet RGB-D; the other
    /// networks always take RGB-D and ignore it).
    #[serde(default)]
    pub modality: Modality,
    /// GR-ConvNet's channel width (32; the others ignore it).
    #[serde(default = "default_channel_width")]
    pub channel_width: i64,
    /// What depth is measured from: the per-crop rule (the default: the map networks' mean, the
    /// regressors' nearest-to-farthest range) or the fitted support surface (see
    /// [`super::maps::input`] and [`super::crop`]).
    #[serde(default)]
    pub depth_reference: DepthReference,
    /// Where a map network's width error counts in training, and so how its width map is read
    /// (see [`WidthLoss`]; the others ignore it).
    #[serde(default)]
    pub width_loss: WidthLoss,
    /// Where a map network's quality error counts in training (see [`QualityLoss`]; the others
    /// ignore it).
    #[serde(default)]
    pub quality_loss: QualityLoss,
}

fn default_channel_width() -> i64 {
    32
}

impl ModelConfig {
    /// The defaults for an architecture and backbone (the backbone means nothing to the map
    /// networks). GG-CNN takes its reference's crop, 300 pixels of a 480-row image, not resized;
    /// GR-ConvNet the regressors' 2/3 (320 px of 480, resized to 224) where its reference takes
    /// 224 px unresized: the library's clutter spreads wider than a 224 px square.
    pub fn new(arch: Arch, backbone: Backbone) -> Self {
        let (input_px, crop_fraction, dropout, modality) = match arch {
            Arch::Ggcnn => (300, 300.0 / 480.0, 0.0, Modality::Depth),
            Arch::Grconvnet => (224, 2.0 / 3.0, 0.1, Modality::Rgbd),
            _ => (224, 2.0 / 3.0, 0.5, Modality::Rgbd),
        };
        Self {
            arch,
            backbone,
            encoding: Encoding::Angle,
            input_px,
            crop_fraction,
            hidden: 512,
            dropout,
            modality,
            channel_width: 32,
            depth_reference: DepthReference::Mean,
            width_loss: WidthLoss::Everywhere,
            quality_loss: QualityLoss::Everywhere,
        }
    }

    /// Channels of the network's input: the modality's for the map networks, else 4 (RGB-D).
    pub fn input_channels(&self) -> usize {
        if self.arch.is_map() {
            self.modality.channels()
        } else {
            4
        }
    }

    /// The network's name in reports: `ARCH-BACKBONE`, or the map network's own
    /// (`ggcnn-depth`, `grconvnet32-rgbd`); `-support` after either when depth is measured from
    /// the support.
    pub fn label(&self) -> String {
        let support = match self.depth_reference {
            DepthReference::Support => "-support",
            DepthReference::Mean => "",
        };
        match self.arch {
            Arch::Ggcnn => format!("ggcnn-{}{support}", self.modality.as_str()),
            Arch::Grconvnet => format!(
                "grconvnet{}-{}{support}",
                self.channel_width,
                self.modality.as_str()
            ),
            _ => format!("{}-{}{support}", self.arch.as_str(), self.backbone.as_str()),
        }
    }

    /// The first field out of its range, as (field, what it must be, what it is): `input_px` in
    /// [32, 2048] (the backbone halves it five times), `crop_fraction` in (0, 1], `hidden` in
    /// [1, 65536], `dropout` in [0, 1).
    pub fn out_of_range(&self) -> Option<(&'static str, &'static str, String)> {
        let px = self.input_px;
        let c = self.crop_fraction;
        let d = self.dropout;
        if !(32..=2048).contains(&px) {
            Some(("input_px", "a whole number in [32, 2048]", px.to_string()))
        } else if !(c.is_finite() && c > 0.0 && c <= 1.0) {
            Some(("crop_fraction", "a number in (0, 1]", c.to_string()))
        } else if !(1..=65536).contains(&self.hidden) {
            Some((
                "hidden",
                "a whole number in [1, 65536]",
                self.hidden.to_string(),
            ))
        } else if !(d.is_finite() && (0.0..1.0).contains(&d)) {
            Some(("dropout", "a number in [0, 1)", d.to_string()))
        } else if self.arch == Arch::Ggcnn && !px.is_multiple_of(12) {
            Some((
                "input_px",
                "a multiple of 12 for GG-CNN (its maps then come out the input's size)",
                px.to_string(),
            ))
        } else if self.arch == Arch::Grconvnet && !px.is_multiple_of(4) {
            Some((
                "input_px",
                "a multiple of 4 for GR-ConvNet (its maps then come out the input's size)",
                px.to_string(),
            ))
        } else if !(1..=1024).contains(&self.channel_width) {
            Some((
                "channel_width",
                "a whole number in [1, 1024]",
                self.channel_width.to_string(),
            ))
        } else {
            None
        }
    }

    /// Outputs of the head: 2 logits for graspability, 4 maps for the map networks, else the
    /// encoding's size.
    pub fn outputs(&self) -> i64 {
        match self.arch {
            Arch::Graspability => 2,
            Arch::Ggcnn | Arch::Grconvnet => 4,
            _ => self.encoding.outputs(),
        }
    }
}

/// How far training crops vary (see `input`'s module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Augment {
    /// Largest rotation either way, degrees (180: any; default 15, see the module docs).
    pub rotation_deg: f64,
    /// Largest shift of the crop's centre in x and in y, as a fraction of its side.
    pub shift: f64,
}

impl Augment {
    /// The first field out of its range, as (flag, what it must be, what it is): the rotation in
    /// [0, 180] degrees, the shift in [0, 1].
    pub fn out_of_range(&self) -> Option<(&'static str, &'static str, String)> {
        let (r, s) = (self.rotation_deg, self.shift);
        if !(r.is_finite() && (0.0..=180.0).contains(&r)) {
            Some((
                "rotate-deg",
                "a number of degrees in [0, 180]",
                r.to_string(),
            ))
        } else if !(s.is_finite() && (0.0..=1.0).contains(&s)) {
            Some(("shift", "a fraction of the crop in [0, 1]", s.to_string()))
        } else {
            None
        }
    }
}

impl Default for Augment {
    fn default() -> Self {
        Self {
            rotation_deg: 15.0,
            shift: 0.1,
        }
    }
}

/// Which positive rectangle an image trains on in a step.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum PositiveRule {
    /// Uniform among the positives whose centre is inside the step's crop (among all when none
    /// is): the paper's.
    #[default]
    Random,
    /// Among the same positives, the one nearest (squared distance of the encodings) to what the
    /// network outputs for the image in this step: the network settles on one of an image's
    /// grasps instead of regressing to their average (a min-over-targets loss).
    Nearest,
}
