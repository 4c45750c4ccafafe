//! Transposed convolutions as sub-pixel convolutions: the same numbers, much faster on the CPU.
//!
//! libtorch's CPU transposed convolution scatters every input pixel's k x k patch (`col2im`);
//! GG-CNN's last one (16 -> 32 channels, 9 x 9, stride 3, to 301 x 301) took 46 ms of a 53 ms
//! forward pass on 2 cores. When the kernel is a whole number of strides (k = s x t), output pixel
//! y = s q + a - p (a in 0..s) sums the inputs q - m (m in 0..t) with kernel tap s m + a, so the layer
//! is s² ordinary t x t convolutions on the input, one per output phase (a_y, a_x), interleaved by
//! pixel shuffle (Shi et al. 2016): one `conv2d` with s² x C_out kernels built from the same weight
//! (taps flipped), then the pixel shuffle and a crop of p. The shuffle is a view, a permutation and one
//! copy (`reshape`), not libtorch's `pixel_shuffle`, whose CPU kernel took 4-6 ms of GG-CNN's
//! forward pass on 2 cores where the copy takes 2. Gradients flow to the transposed layer's
//! own weight and bias, so training and checkpoints are unchanged.

use tch::Tensor;
use tch::nn::ConvTranspose2D;

/// The layer's settings that the rewrite needs.
#[derive(Debug, Clone, Copy)]
pub struct Transposed {
    /// Kernel side.
    pub kernel: i64,
    /// Stride.
    pub stride: i64,
    /// Padding.
    pub padding: i64,
    /// Output padding.
    pub output_padding: i64,
}

impl Transposed {
    /// Whether the rewrite applies: the kernel is a whole number of strides and the output
    /// padding is at most the padding (else the shuffled output does not cover the layer's).
    pub fn applies(&self) -> bool {
        self.stride > 1 && self.kernel % self.stride == 0 && self.output_padding <= self.padding
    }

    /// The layer's output side for an input side.
    pub fn output_side(&self, input: i64) -> i64 {
        (input - 1) * self.stride - 2 * self.padding + self.kernel + self.output_padding
    }

    /// `layer` applied to `x` ([B, C_in, H, W]): the sub-pixel form when it applies, else the
    /// layer itself.
    pub fn forward(&self, layer: &ConvTranspose2D, x: &Tensor) -> Tensor {
        if !self.applies() {
            return x.apply(layer);
        }
        let phases = self.phases(layer, x, PhaseOrder::ChannelMajor);
        let c_out = layer.ws.size()[1];
        let (h, w) = self.output_sides(x);
        self.shuffle(&phases, c_out)
            .narrow(2, self.padding, h)
            .narrow(3, self.padding, w)
    }

    /// `conv2d(relu(layer(x)), weight, bias)` for a stride-1, unpadded convolution `weight`
    /// ([C_h, C_out, kh, kw]), without making `relu(layer(x))`: ReLU on the phase images, the
    /// convolution's kh·kw taps as one matrix product there (each tap is a 1 x 1 convolution), and
    /// the pixel shuffle and crop on the C_h·kh·kw products, shifted by their tap and summed.
    /// GG-CNN's tail (its last transposed convolution into the 2 x 2 heads): its 32 x 301 x 301
    /// features are never built, and the heads become one matrix product.
    pub fn relu_then_conv(
        &self,
        layer: &ConvTranspose2D,
        x: &Tensor,
        weight: &Tensor,
        bias: Option<&Tensor>,
    ) -> Tensor {
        if !self.applies() {
            return self
                .forward(layer, x)
                .relu()
                .conv2d(weight, bias, [1, 1], [0, 0], [1, 1], 1);
        }
        let s = self.stride;
        let w = weight.size();
        let (c_h, c_out, kh, kw) = (w[0], w[1], w[2], w[3]);
        // Channels last, phase-major: the phase images' memory is [B, H', W', a_y, a_x, C_out],
        // so each phase pixel's C_out features are one contiguous row of the heads' product.
        let mut phases = self.phases(layer, x, PhaseOrder::PhaseMajorChannelsLast);
        let _ = phases.relu_();
        let size = phases.size();
        let (n, h_phase, w_phase) = (size[0], size[2], size[3]);
        let rows = phases
            .permute([0, 2, 3, 1])
            .reshape([n * h_phase * w_phase * s * s, c_out]);
        // Columns (tap_y, tap_x, head channel); each a 1 x 1 convolution of every phase image.
        let taps = weight.permute([1, 2, 3, 0]).reshape([c_out, kh * kw * c_h]);
        let products = rows
            .mm(&taps)
            .view([n, h_phase, w_phase, s, s, kh * kw * c_h])
            .permute([0, 5, 1, 3, 2, 4])
            .reshape([n, kh * kw * c_h, h_phase * s, w_phase * s]);
        let (h, w_out) = self.output_sides(x);
        let (h, w_out) = (h - kh + 1, w_out - kw + 1);
        let mut sum: Option<Tensor> = None;
        for dy in 0..kh {
            for dx in 0..kw {
                let part = products
                    .narrow(1, (dy * kw + dx) * c_h, c_h)
                    .narrow(2, self.padding + dy, h)
                    .narrow(3, self.padding + dx, w_out);
                sum = Some(match sum {
                    None => part.contiguous(),
                    Some(total) => total + part,
                });
            }
        }
        let sum = sum.expect("a kernel has at least one tap");
        match bias {
            Some(b) => sum + b.view([1, c_h, 1, 1]),
            None => sum,
        }
    }

    /// The layer's output sides (height, width) for `x`.
    fn output_sides(&self, x: &Tensor) -> (i64, i64) {
        let size = x.size();
        (self.output_side(size[2]), self.output_side(size[3]))
    }

    /// The s² phase images of `layer` on `x`: [B, C_out·s², H', W'], phase (i, j) of channel c
    /// being output pixels (y·s + i, x·s + j) of channel c, before the crop of p. `order` says
    /// which of channel and phase is the outer index, and the memory layout.
    fn phases(&self, layer: &ConvTranspose2D, x: &Tensor, order: PhaseOrder) -> Tensor {
        let (s, t) = (self.stride, self.kernel / self.stride);
        let w = &layer.ws; // [C_in, C_out, k, k]
        let size = w.size();
        let (c_in, c_out) = (size[0], size[1]);
        // Tap k = s m + a: split each kernel axis into (m, a), flip m (a correlation runs the
        // other way), and make (C_out, a_y, a_x) or (a_y, a_x, C_out) the output channels.
        let split = w.view([c_in, c_out, t, s, t, s]).flip([2, 4]);
        let bias = layer.bs.as_ref();
        let (kernels, bias, x) = match order {
            PhaseOrder::ChannelMajor => (
                split.permute([1, 3, 5, 0, 2, 4]),
                bias.map(|b| b.repeat_interleave_self_int(s * s, 0, None)),
                x.shallow_clone(),
            ),
            PhaseOrder::PhaseMajorChannelsLast => (
                split.permute([3, 5, 1, 0, 2, 4]),
                bias.map(|b| b.repeat([s * s])),
                channels_last(x),
            ),
        };
        let kernels = kernels.reshape([c_out * s * s, c_in, t, t]);
        x.conv2d(&kernels, bias.as_ref(), [1, 1], [t - 1, t - 1], [1, 1], 1)
    }

    /// Phase images [B, C·s², H', W'] interleaved into [B, C, H'·s, W'·s] (one copy).
    fn shuffle(&self, phases: &Tensor, channels: i64) -> Tensor {
        let s = self.stride;
        let size = phases.size();
        let (n, h_phase, w_phase) = (size[0], size[2], size[3]);
        phases
            .reshape([n, channels, s, s, h_phase, w_phase])
            .permute([0, 1, 4, 2, 5, 3])
            .reshape([n, channels, h_phase * s, w_phase * s])
    }
}

/// How [`Transposed::phases`] lays out its channels.
#[derive(Debug, Clone, Copy)]
enum PhaseOrder {
    /// Channel c·s² + i·s + j, contiguous memory: what the pixel shuffle takes.
    ChannelMajor,
    /// Channel (i·s + j)·C_out + c in channels-last memory: each phase pixel's C_out features one
    /// contiguous row, as the tail's matrix product over them wants (3 ms -> 0.8 ms for GG-CNN's
    /// heads, and the convolution itself 10-20% faster, 2 cores).
    PhaseMajorChannelsLast,
}

/// `x` ([B, C, H, W]) in channels-last memory (the same values and shape).
fn channels_last(x: &Tensor) -> Tensor {
    x.permute([0, 2, 3, 1]).contiguous().permute([0, 3, 1, 2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::nn::{self, Module};
    use tch::{Device, Kind};

    fn same_as_the_layer(c_in: i64, c_out: i64, layer: Transposed, side: i64) {
        let vs = nn::VarStore::new(Device::Cpu);
        let conv = nn::conv_transpose2d(
            vs.root() / "t",
            c_in,
            c_out,
            layer.kernel,
            nn::ConvTransposeConfig {
                stride: layer.stride,
                padding: layer.padding,
                output_padding: layer.output_padding,
                ..Default::default()
            },
        );
        let x = Tensor::rand([2, c_in, side, side], (Kind::Float, Device::Cpu));
        let plain = conv.forward(&x);
        let fast = layer.forward(&conv, &x);
        assert_eq!(plain.size(), fast.size());
        let diff = (&plain - &fast).abs().max().double_value(&[]);
        assert!(diff < 1e-4, "{layer:?}: {diff}");
    }

    /// `relu_then_conv` against the layer, ReLU and the convolution run one after the other.
    fn tail_same_as_the_layers(c_in: i64, c_out: i64, layer: Transposed, c_h: i64, k: i64) {
        let vs = nn::VarStore::new(Device::Cpu);
        let conv = nn::conv_transpose2d(
            vs.root() / "t",
            c_in,
            c_out,
            layer.kernel,
            nn::ConvTransposeConfig {
                stride: layer.stride,
                padding: layer.padding,
                output_padding: layer.output_padding,
                ..Default::default()
            },
        );
        let x = Tensor::randn([2, c_in, 13, 11], (Kind::Float, Device::Cpu));
        let weight = Tensor::randn([c_h, c_out, k, k], (Kind::Float, Device::Cpu));
        let bias = Tensor::randn([c_h], (Kind::Float, Device::Cpu));
        let plain = conv
            .forward(&x)
            .relu()
            .conv2d(&weight, Some(&bias), [1, 1], [0, 0], [1, 1], 1);
        let fast = layer.relu_then_conv(&conv, &x, &weight, Some(&bias));
        assert_eq!(plain.size(), fast.size());
        let diff = (&plain - &fast).abs().max().double_value(&[]);
        let scale = plain.abs().max().double_value(&[]);
        assert!(
            diff < 1e-5 * scale.max(1.0),
            "{layer:?} k {k}: {diff} of {scale}"
        );
    }

    #[test]
    fn the_tail_gives_the_layer_relu_and_convolution() {
        crate::util::torch::init();
        let ggcnn = Transposed {
            kernel: 9,
            stride: 3,
            padding: 3,
            output_padding: 1,
        };
        // GG-CNN's: 16 -> 32 channels, then the four 2 x 2 heads.
        tail_same_as_the_layers(16, 32, ggcnn, 4, 2);
        tail_same_as_the_layers(3, 5, ggcnn, 2, 3);
        let two = Transposed {
            kernel: 4,
            stride: 2,
            padding: 1,
            output_padding: 1,
        };
        tail_same_as_the_layers(4, 6, two, 3, 1);
        // Where the rewrite does not apply, the layers themselves run.
        let odd = Transposed {
            kernel: 5,
            stride: 2,
            padding: 2,
            output_padding: 1,
        };
        tail_same_as_the_layers(3, 4, odd, 2, 2);
    }

    #[test]
    fn the_rewrite_gives_the_transposed_convolution() {
        crate::util::torch::init();
        // GG-CNN's last layer, GR-ConvNet's two upsampling layers.
        let ggcnn = Transposed {
            kernel: 9,
            stride: 3,
            padding: 3,
            output_padding: 1,
        };
        assert!(ggcnn.applies());
        same_as_the_layer(16, 32, ggcnn, 20);
        for padding in [1, 2] {
            let layer = Transposed {
                kernel: 4,
                stride: 2,
                padding,
                output_padding: 1,
            };
            same_as_the_layer(8, 4, layer, 15);
        }
        // Not a whole number of strides: the layer itself.
        let odd = Transposed {
            kernel: 5,
            stride: 2,
            padding: 2,
            output_padding: 1,
        };
        assert!(!odd.applies());
        same_as_the_layer(3, 5, odd, 9);
    }
}
