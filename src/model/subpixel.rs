//! Transposed convolutions as sub-pixel convolutions: the same numbers, much faster on the CPU.
//!
//! libtorch's CPU transposed convolution scatters every input pixel's k x k patch (`col2im`);
//! GG-CNN's last one (16 -> 32 channels, 9 x 9, stride 3, to 301 x 301) took 46 ms of a 53 ms
//! forward pass on 2 cores. When the kernel is a whole number of strides (k = s x t), output pixel
//! y = s q + a - p (a in 0..s) sums the inputs q - m (m in 0..t) with kernel tap s m + a, so the layer
//! is s² ordinary t x t convolutions on the input, one per output phase (a_y, a_x), interleaved by
//! pixel shuffle (Shi et al. 2016): one `conv2d` with s² x C_out kernels built from the same weight
//! (taps flipped), then `pixel_shuffle(s)` and a crop of p. Gradients flow to the transposed layer's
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
        let (s, t) = (self.stride, self.kernel / self.stride);
        let w = &layer.ws; // [C_in, C_out, k, k]
        let size = w.size();
        let (c_in, c_out) = (size[0], size[1]);
        // Tap k = s m + a: split each kernel axis into (m, a), flip m (a correlation runs the
        // other way), and make (C_out, a_y, a_x) the output channels.
        let kernels = w
            .view([c_in, c_out, t, s, t, s])
            .flip([2, 4])
            .permute([1, 3, 5, 0, 2, 4])
            .reshape([c_out * s * s, c_in, t, t]);
        let bias = layer
            .bs
            .as_ref()
            .map(|b| b.repeat_interleave_self_int(s * s, 0, None));
        let phases = x.conv2d(&kernels, bias.as_ref(), [1, 1], [t - 1, t - 1], [1, 1], 1);
        let shuffled = phases.pixel_shuffle(s);
        let in_size = x.size();
        let (h, w_out) = (self.output_side(in_size[2]), self.output_side(in_size[3]));
        shuffled
            .narrow(2, self.padding, h)
            .narrow(3, self.padding, w_out)
    }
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

    #[test]
    fn the_rewrite_gives_the_transposed_convolution() {
        crate::torch::init();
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
