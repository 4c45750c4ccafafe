//! Residual backbones in tch, with torchvision's parameter names (`conv1.weight`,
//! `layer2.0.downsample.1.running_mean`, ...) so torchvision weights load as they are. Each is cut
//! before its classifier: the output is the global-average-pooled feature vector.

use super::config::Backbone;
use tch::nn::{self, ModuleT};
use tch::{Tensor, nn::init::FanInOut, nn::init::NonLinearity, nn::init::NormalOrUniform};

/// torchvision's convolution initialisation: Kaiming normal, fan-out, ReLU.
const CONV_INIT: nn::Init = nn::Init::Kaiming {
    dist: NormalOrUniform::Normal,
    fan: FanInOut::FanOut,
    non_linearity: NonLinearity::ReLU,
};

fn conv(p: nn::Path, c_in: i64, c_out: i64, k: i64, stride: i64) -> nn::Conv2D {
    nn::conv2d(
        p,
        c_in,
        c_out,
        k,
        nn::ConvConfig {
            stride,
            padding: k / 2,
            bias: false,
            ws_init: CONV_INIT,
            ..Default::default()
        },
    )
}

fn bn(p: nn::Path, c: i64) -> nn::BatchNorm {
    nn::batch_norm2d(
        p,
        c,
        nn::BatchNormConfig {
            ws_init: nn::Init::Const(1.0),
            bs_init: nn::Init::Const(0.0),
            ..Default::default()
        },
    )
}

/// One residual block, basic (two 3x3) or bottleneck (1x1, 3x3, 1x1 with expansion 4).
#[derive(Debug)]
struct Block {
    convs: Vec<(nn::Conv2D, nn::BatchNorm)>,
    downsample: Option<(nn::Conv2D, nn::BatchNorm)>,
}

impl Block {
    fn new(p: nn::Path, bottleneck: bool, c_in: i64, width: i64, stride: i64) -> Self {
        let (specs, c_out): (Vec<(i64, i64, i64, i64)>, i64) = if bottleneck {
            (
                vec![
                    (c_in, width, 1, 1),
                    (width, width, 3, stride),
                    (width, width * 4, 1, 1),
                ],
                width * 4,
            )
        } else {
            (vec![(c_in, width, 3, stride), (width, width, 3, 1)], width)
        };
        let convs = specs
            .iter()
            .enumerate()
            .map(|(i, &(a, b, k, s))| {
                (
                    conv(&p / format!("conv{}", i + 1), a, b, k, s),
                    bn(&p / format!("bn{}", i + 1), b),
                )
            })
            .collect();
        let downsample = (stride != 1 || c_in != c_out).then(|| {
            let d = &p / "downsample";
            (conv(&d / "0", c_in, c_out, 1, stride), bn(&d / "1", c_out))
        });
        Self { convs, downsample }
    }

    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        let last = self.convs.len() - 1;
        let mut ys = xs.shallow_clone();
        for (i, (c, b)) in self.convs.iter().enumerate() {
            ys = ys.apply(c).apply_t(b, train);
            if i != last {
                ys = ys.relu();
            }
        }
        let shortcut = match &self.downsample {
            Some((c, b)) => xs.apply(c).apply_t(b, train),
            None => xs.shallow_clone(),
        };
        (ys + shortcut).relu()
    }
}

/// A ResNet cut before its classifier.
#[derive(Debug)]
pub struct ResNet {
    conv1: nn::Conv2D,
    bn1: nn::BatchNorm,
    layers: Vec<Block>,
    features: i64,
}

impl ResNet {
    /// Builds `backbone` under the var-store path `p` (random initialisation, as torchvision's).
    pub fn new(p: nn::Path, backbone: Backbone) -> Self {
        let (bottleneck, blocks, widths, stem): (bool, [i64; 4], [i64; 4], i64) = match backbone {
            Backbone::Resnet50 => (true, [3, 4, 6, 3], [64, 128, 256, 512], 64),
            Backbone::Resnet34 => (false, [3, 4, 6, 3], [64, 128, 256, 512], 64),
            Backbone::Resnet18 => (false, [2, 2, 2, 2], [64, 128, 256, 512], 64),
            Backbone::Tiny => (false, [1, 1, 1, 1], [16, 32, 64, 128], 16),
        };
        let conv1 = conv(&p / "conv1", 3, stem, 7, 2);
        let bn1 = bn(&p / "bn1", stem);
        let mut layers = Vec::new();
        let mut c_in = stem;
        for (l, (&n, &width)) in blocks.iter().zip(&widths).enumerate() {
            let lp = &p / format!("layer{}", l + 1);
            for i in 0..n {
                let stride = if i == 0 && l > 0 { 2 } else { 1 };
                layers.push(Block::new(&lp / i, bottleneck, c_in, width, stride));
                c_in = if bottleneck { width * 4 } else { width };
            }
        }
        Self {
            conv1,
            bn1,
            layers,
            features: c_in,
        }
    }

    /// Length of the feature vector.
    pub fn features(&self) -> i64 {
        self.features
    }
}

impl ModuleT for ResNet {
    /// [B, 3, H, W] normalised images to [B, features].
    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        let mut ys = xs
            .apply(&self.conv1)
            .apply_t(&self.bn1, train)
            .relu()
            .max_pool2d([3, 3], [2, 2], [1, 1], [1, 1], false);
        for block in &self.layers {
            ys = block.forward_t(&ys, train);
        }
        ys.adaptive_avg_pool2d([1, 1]).flatten(1, -1)
    }
}
