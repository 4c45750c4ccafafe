//! GG-CNN, the original (Morrison, Corke and Leitner 2018, "Closing the Loop for Robotic
//! Grasping"; dougsm/ggcnn `models/ggcnn.py`, not GG-CNN2): three strided convolutions down, three
//! transposed convolutions up, ReLU after each, and four 2 x 2 convolutions to the quality, cos,
//! sin and width maps (no activation). Filters 32-16-8-8-16-32, kernels 9-5-3-3-5-9, strides
//! 3-2-2-2-2-3; 62 k parameters on depth alone. At 300 x 300 the maps come out 300 x 300 (any side
//! that is a multiple of 12 comes out its own size).
//!
//! The last transposed convolution runs as sub-pixel convolutions, and its ReLU and the four heads
//! follow in the phase domain ([`super::subpixel`], `relu_then_conv`): the same numbers, 46 ms
//! (the sub-pixel form) and a further ~4 ms (the tail) faster per 300 x 300 image on 2 cores;
//! the tail runs in channels-last memory (about 4% more: the median ratio of 7 alternating rounds).
//!
//! Variables carry the reference's names (`conv1.weight`, ..., `width_output.bias`) at the root of
//! the var store, so a state dict saved from the Python model loads onto it. Weights are
//! Xavier-uniform as in the reference; biases PyTorch's default (uniform in ±1/sqrt(fan-in)).

use super::subpixel::Transposed;
use tch::Tensor;
use tch::nn;

const FILTERS: [i64; 6] = [32, 16, 8, 8, 16, 32];
const KERNELS: [i64; 6] = [9, 5, 3, 3, 5, 9];
const STRIDES: [i64; 6] = [3, 2, 2, 2, 2, 3];

/// Xavier-uniform bound for a weight of `fan_in` + `fan_out`.
pub(crate) fn xavier(fan_in: i64, fan_out: i64) -> nn::Init {
    let bound = (6.0 / (fan_in + fan_out) as f64).sqrt();
    nn::Init::Uniform {
        lo: -bound,
        up: bound,
    }
}

/// PyTorch's default bias: uniform in ±1/sqrt(fan-in).
pub(crate) fn default_bias(fan_in: i64) -> nn::Init {
    let bound = 1.0 / (fan_in as f64).sqrt();
    nn::Init::Uniform {
        lo: -bound,
        up: bound,
    }
}

/// A convolution with the reference initialisation.
pub(crate) fn conv(
    p: nn::Path,
    c_in: i64,
    c_out: i64,
    k: i64,
    stride: i64,
    padding: i64,
) -> nn::Conv2D {
    nn::conv2d(
        p,
        c_in,
        c_out,
        k,
        nn::ConvConfig {
            stride,
            padding,
            ws_init: xavier(c_in * k * k, c_out * k * k),
            bs_init: default_bias(c_in * k * k),
            ..Default::default()
        },
    )
}

/// A transposed convolution with the reference initialisation (PyTorch reads its weight
/// [in, out, k, k] as fan-in = out x k x k).
pub(crate) fn deconv(
    p: nn::Path,
    c_in: i64,
    c_out: i64,
    k: i64,
    stride: i64,
    padding: i64,
    output_padding: i64,
) -> nn::ConvTranspose2D {
    nn::conv_transpose2d(
        p,
        c_in,
        c_out,
        k,
        nn::ConvTransposeConfig {
            stride,
            padding,
            output_padding,
            ws_init: xavier(c_out * k * k, c_in * k * k),
            bs_init: default_bias(c_out * k * k),
            ..Default::default()
        },
    )
}

/// The four output heads: 2 x 2 convolutions to one map each.
pub(crate) fn heads(root: &nn::Path, c_in: i64) -> [nn::Conv2D; 4] {
    ["pos_output", "cos_output", "sin_output", "width_output"]
        .map(|name| conv(root / name, c_in, 1, 2, 1, 0))
}

/// GG-CNN (see the module docs).
#[derive(Debug)]
pub struct Ggcnn {
    down: [nn::Conv2D; 3],
    up: [(nn::ConvTranspose2D, Transposed); 3],
    heads: [nn::Conv2D; 4],
}

/// The four 2 x 2 heads' weights and biases as those of one convolution with four output
/// channels (the same numbers as four separate ones).
pub(crate) fn stacked_heads(heads: &[nn::Conv2D; 4]) -> (Tensor, Option<Tensor>) {
    let weights: Vec<&Tensor> = heads.iter().map(|h| &h.ws).collect();
    let biases: Vec<&Tensor> = heads.iter().filter_map(|h| h.bs.as_ref()).collect();
    let bias = (biases.len() == 4).then(|| Tensor::cat(&biases, 0));
    (Tensor::cat(&weights, 0), bias)
}

/// The four 2 x 2 heads as one convolution with four output channels (a quarter of the passes
/// over the features).
pub(crate) fn fused_heads(heads: &[nn::Conv2D; 4], x: &Tensor) -> Tensor {
    let (weight, bias) = stacked_heads(heads);
    x.conv2d(&weight, bias.as_ref(), [1, 1], [0, 0], [1, 1], 1)
}

impl Ggcnn {
    /// The network on `input_channels` channels (1: depth; 4: depth and RGB) under `root`.
    pub fn new(root: &nn::Path, input_channels: i64) -> Self {
        let (f, k, s) = (FILTERS, KERNELS, STRIDES);
        let down = [
            conv(root / "conv1", input_channels, f[0], k[0], s[0], 3),
            conv(root / "conv2", f[0], f[1], k[1], s[1], 2),
            conv(root / "conv3", f[1], f[2], k[2], s[2], 1),
        ];
        let layer = |i: usize, padding: i64| Transposed {
            kernel: k[i],
            stride: s[i],
            padding,
            output_padding: 1,
        };
        let up = [
            (
                deconv(root / "convt1", f[2], f[3], k[3], s[3], 1, 1),
                layer(3, 1),
            ),
            (
                deconv(root / "convt2", f[3], f[4], k[4], s[4], 2, 1),
                layer(4, 2),
            ),
            (
                deconv(root / "convt3", f[4], f[5], k[5], s[5], 3, 1),
                layer(5, 3),
            ),
        ];
        Self {
            down,
            up,
            heads: heads(root, f[5]),
        }
    }

    /// The side of the maps for an input of side `input_px` (equal to it for multiples of 12).
    pub fn output_px(input_px: i64) -> i64 {
        let down = |n: i64, k: i64, s: i64, p: i64| (n + 2 * p - k).div_euclid(s) + 1;
        let up = |n: i64, k: i64, s: i64, p: i64| (n - 1) * s - 2 * p + k + 1;
        let (k, s) = (KERNELS, STRIDES);
        let n = down(input_px, k[0], s[0], 3);
        let n = down(n, k[1], s[1], 2);
        let n = down(n, k[2], s[2], 1);
        let n = up(n, k[3], s[3], 1);
        let n = up(n, k[4], s[4], 2);
        let n = up(n, k[5], s[5], 3);
        n - 1
    }

    /// The maps [B, 4, S, S] (quality, cos, sin, width) of an input [B, C, S, S].
    pub fn forward(&self, xs: &Tensor) -> Tensor {
        let mut x = xs.shallow_clone();
        for c in &self.down {
            x = x.apply(c).relu();
        }
        let [(c1, t1), (c2, t2), (c3, t3)] = &self.up;
        x = t1.forward(c1, &x).relu();
        x = t2.forward(c2, &x).relu();
        // The last transposed convolution, its ReLU and the heads in one (`relu_then_conv`).
        let (weight, bias) = stacked_heads(&self.heads);
        t3.relu_then_conv(c3, &x, &weight, bias.as_ref())
    }
}
