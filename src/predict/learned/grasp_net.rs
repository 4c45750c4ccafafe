//! The grasp networks: one or two backbones and a fully connected head (Xavier-initialised).
//!
//! Input: [B, 4, S, S] with R, G, B and depth each in [0, 1] (depth by the rule in
//! [`super::crop`]). The network applies ImageNet normalisation itself: RGB with ImageNet's mean
//! and std; the depth image, replicated to 3 channels, is treated as an RGB image and normalised
//! the same way (what a pretrained backbone expects); RGD normalises its depth channel with the
//! blue channel's figures.
//!
//! Var-store layout: backbones under `rgb` and `depth` (two-stream) or `backbone` (uni-modal),
//! the head under `head` (`fc1`, `fc2`, and `fc3` for the three-layer head).

use super::config::{Arch, ModelConfig};
use super::resnet::ResNet;
use tch::Tensor;
use tch::nn::{self, ModuleT};

/// ImageNet channel means (RGB).
pub const IMAGENET_MEAN: [f64; 3] = [0.485, 0.456, 0.406];
/// ImageNet channel standard deviations (RGB).
pub const IMAGENET_STD: [f64; 3] = [0.229, 0.224, 0.225];

/// The var-store paths of the backbones for an architecture.
pub fn backbone_paths(arch: Arch) -> &'static [&'static str] {
    if arch.is_two_stream() {
        &["rgb", "depth"]
    } else {
        &["backbone"]
    }
}

fn xavier_linear(p: nn::Path, c_in: i64, c_out: i64) -> nn::Linear {
    let bound = (6.0 / (c_in + c_out) as f64).sqrt();
    nn::linear(
        p,
        c_in,
        c_out,
        nn::LinearConfig {
            ws_init: nn::Init::Uniform {
                lo: -bound,
                up: bound,
            },
            bs_init: Some(nn::Init::Const(0.0)),
            bias: true,
        },
    )
}

/// A grasp network (see the module docs).
#[derive(Debug)]
pub struct GraspNet {
    config: ModelConfig,
    backbones: Vec<ResNet>,
    fcs: Vec<nn::Linear>,
}

impl GraspNet {
    /// Builds the network for `config` under `root`.
    pub fn new(root: &nn::Path, config: ModelConfig) -> Self {
        let backbones: Vec<ResNet> = backbone_paths(config.arch)
            .iter()
            .map(|name| ResNet::new(root / *name, config.backbone))
            .collect();
        let features: i64 = backbones.iter().map(ResNet::features).sum();
        let head = root / "head";
        let widths: Vec<i64> = if config.arch.is_two_stream() {
            vec![features, config.hidden, config.hidden, config.outputs()]
        } else {
            vec![features, config.hidden, config.outputs()]
        };
        let fcs = widths
            .windows(2)
            .enumerate()
            .map(|(i, w)| xavier_linear(&head / format!("fc{}", i + 1), w[0], w[1]))
            .collect();
        Self {
            config,
            backbones,
            fcs,
        }
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &ModelConfig {
        &self.config
    }

    /// The backbones' inputs, normalised: one [B, 3, S, S] tensor per backbone.
    fn stream_inputs(&self, xs: &Tensor) -> Vec<Tensor> {
        let device = xs.device();
        let kind = xs.kind();
        let stats = |v: [f64; 3]| {
            Tensor::from_slice(&v)
                .to_kind(kind)
                .to_device(device)
                .view([1, 3, 1, 1])
        };
        let (mean, std) = (stats(IMAGENET_MEAN), stats(IMAGENET_STD));
        let rgb = xs.narrow(1, 0, 3);
        let depth = xs.narrow(1, 3, 1);
        let normalise = |t: &Tensor| (t - &mean) / &std;
        match self.config.arch {
            Arch::Multimodal | Arch::Graspability => {
                vec![
                    normalise(&rgb),
                    normalise(&depth.expand([-1, 3, -1, -1], false)),
                ]
            }
            // The map networks are built by `Network`, never as a `GraspNet`; asked to, it reads
            // them as the RGB network.
            Arch::UnimodalRgb | Arch::Ggcnn | Arch::Grconvnet => vec![normalise(&rgb)],
            Arch::UnimodalRgd => vec![normalise(&Tensor::cat(&[xs.narrow(1, 0, 2), depth], 1))],
        }
    }

    /// The backbones' features, concatenated (each L2-normalised in the two-stream networks).
    pub fn features_t(&self, xs: &Tensor, train: bool) -> Tensor {
        let inputs = self.stream_inputs(xs);
        let features: Vec<Tensor> = self
            .backbones
            .iter()
            .zip(&inputs)
            .map(|(b, x)| {
                let f = b.forward_t(x, train);
                if self.config.arch.is_two_stream() {
                    let norm = f.norm_scalaropt_dim(2, [1], true).clamp_min(1e-12);
                    f / norm
                } else {
                    f
                }
            })
            .collect();
        Tensor::cat(&features, 1)
    }

    /// The head on features: ReLU and dropout after every layer but the last.
    pub fn head_t(&self, features: &Tensor, train: bool) -> Tensor {
        let last = self.fcs.len() - 1;
        let mut ys = features.shallow_clone();
        for (i, fc) in self.fcs.iter().enumerate() {
            ys = ys.apply(fc);
            if i != last {
                ys = ys.relu().dropout(self.config.dropout, train);
            }
        }
        ys
    }
}

impl ModuleT for GraspNet {
    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        self.head_t(&self.features_t(xs, train), train)
    }
}
