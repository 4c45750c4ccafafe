//! GR-ConvNet (Kumra, Joshi and Sahin 2020, "Antipodal Robotic Grasping using Generative Residual
//! Convolutional Neural Network"; skumra/robotic-grasping `inference/models/grconvnet3.py`, the
//! `GenerativeResnet` of `grconvnet3`): a 9 x 9 convolution and two strided 4 x 4 convolutions
//! down (batch norm and ReLU after each), five residual blocks, two strided 4 x 4 transposed
//! convolutions up (batch norm and ReLU) and a 9 x 9 transposed convolution, then dropout (p 0.1,
//! the reference's `--use-dropout 1 --dropout-prob 0.1`; a separate mask for each head) and four
//! 2 x 2 convolutions to the quality, cos, sin and width maps. Channel width `w` (default 32):
//! w, 2w, 4w down, 4w in the residual blocks, 2w, w up; 1.9 M parameters at 32 on RGB-D. A side
//! that is a multiple of 4 comes out its own size (224 -> 224).
//!
//! conv4 and conv5 run as sub-pixel convolutions and the heads as one convolution outside training
//! ([`super::subpixel`]): the same numbers, faster.
//!
//! A residual block (`inference/models/grasp_model.py` `ResidualBlock`): conv-bn-ReLU-conv-bn plus
//! the input, no activation after the sum. Variables carry the reference's names (`conv1`, `bn1`,
//! `res1.conv1`, ..., `width_output`) at the root of the var store; batch norm's
//! `num_batches_tracked` is the only reference variable without a counterpart (it is not used with
//! the default momentum).

use super::ggcnn::{conv, deconv, fused_heads, heads};
use super::subpixel::Transposed;
use tch::Tensor;
use tch::nn::{self, ModuleT};

/// One residual block.
#[derive(Debug)]
struct Residual {
    conv1: nn::Conv2D,
    bn1: nn::BatchNorm,
    conv2: nn::Conv2D,
    bn2: nn::BatchNorm,
}

impl Residual {
    fn new(p: nn::Path, c: i64) -> Self {
        Self {
            conv1: conv(&p / "conv1", c, c, 3, 1, 1),
            bn1: nn::batch_norm2d(&p / "bn1", c, Default::default()),
            conv2: conv(&p / "conv2", c, c, 3, 1, 1),
            bn2: nn::batch_norm2d(&p / "bn2", c, Default::default()),
        }
    }

    fn forward_t(&self, x: &Tensor, train: bool) -> Tensor {
        let y = x.apply(&self.conv1).apply_t(&self.bn1, train).relu();
        y.apply(&self.conv2).apply_t(&self.bn2, train) + x
    }
}

/// GR-ConvNet (see the module docs).
#[derive(Debug)]
pub struct GrConvNet {
    down: [(nn::Conv2D, nn::BatchNorm); 3],
    residuals: Vec<Residual>,
    up: [(nn::ConvTranspose2D, nn::BatchNorm, Transposed); 2],
    conv6: nn::ConvTranspose2D,
    heads: [nn::Conv2D; 4],
    dropout: f64,
}

impl GrConvNet {
    /// The network on `input_channels` channels, channel width `width`, dropout `dropout` before
    /// the heads, under `root`.
    pub fn new(root: &nn::Path, input_channels: i64, width: i64, dropout: f64) -> Self {
        let bn = |name: &str, c: i64| nn::batch_norm2d(root / name, c, Default::default());
        let down = [
            (
                conv(root / "conv1", input_channels, width, 9, 1, 4),
                bn("bn1", width),
            ),
            (
                conv(root / "conv2", width, 2 * width, 4, 2, 1),
                bn("bn2", 2 * width),
            ),
            (
                conv(root / "conv3", 2 * width, 4 * width, 4, 2, 1),
                bn("bn3", 4 * width),
            ),
        ];
        let residuals = (1..=5)
            .map(|i| Residual::new(root / format!("res{i}"), 4 * width))
            .collect();
        let layer = |padding: i64| Transposed {
            kernel: 4,
            stride: 2,
            padding,
            output_padding: 1,
        };
        let up = [
            (
                deconv(root / "conv4", 4 * width, 2 * width, 4, 2, 1, 1),
                bn("bn4", 2 * width),
                layer(1),
            ),
            (
                deconv(root / "conv5", 2 * width, width, 4, 2, 2, 1),
                bn("bn5", width),
                layer(2),
            ),
        ];
        Self {
            down,
            residuals,
            up,
            conv6: deconv(root / "conv6", width, width, 9, 1, 4, 0),
            heads: heads(root, width),
            dropout,
        }
    }

    /// The side of the maps for an input of side `input_px` (equal to it for multiples of 4).
    pub fn output_px(input_px: i64) -> i64 {
        let down = |n: i64| (n + 2 - 4).div_euclid(2) + 1;
        let n = down(down(input_px));
        let n = (n - 1) * 2 - 2 + 4 + 1;
        let n = (n - 1) * 2 - 4 + 4 + 1;
        n - 1
    }
}

impl ModuleT for GrConvNet {
    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        let mut x = xs.shallow_clone();
        for (c, b) in &self.down {
            x = x.apply(c).apply_t(b, train).relu();
        }
        for r in &self.residuals {
            x = r.forward_t(&x, train);
        }
        for (c, b, t) in &self.up {
            x = t.forward(c, &x).apply_t(b, train).relu();
        }
        let x = x.apply(&self.conv6);
        if train && self.dropout > 0.0 {
            // A separate dropout mask for each head, as the reference's four `nn.Dropout`s.
            let maps = self
                .heads
                .each_ref()
                .map(|h| x.dropout(self.dropout, train).apply(h));
            return Tensor::cat(&maps, 1);
        }
        fused_heads(&self.heads, &x)
    }
}
