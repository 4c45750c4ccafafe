//! Makes `tests/data/models/raised_maps_ggcnn.pt`, the small grasp-map TorchScript file the tests
//! put through `--model FILE --input-preset ggcnn`: a traced module with GG-CNN's input and output
//! (input [1, 1, 300, 300], the `ggcnn` preset's normalised depth, `clip(d - mean, -1, 1)`;
//! output the four maps as one [1, 4, 300, 300] tensor: libtorch's tracer, which tch drives, cannot
//! give a traced method several return values, so the tuple of four [1, 1, H, W] maps that GG-CNN's
//! and GR-ConvNet's Python `forward` return is tested on the decoding of such a tuple instead). It marks the pixels at least 1 cm nearer than the crop's mean depth (what stands on a
//! table seen from above), and scores each by a Gaussian (sigma 20 px) of its distance to their
//! centroid: quality peaks at the centroid. Angle 0 everywhere (cos 1, sin 0) and width 0.4, i.e.
//! an opening of 0.4 x 150 = 60 px and a plate size of 30 px.
//!
//! `cargo run --release --example make_map_torchscript [OUT.pt]`. A researcher's GG-CNN comes the
//! same way from Python: `torch.jit.trace(net, torch.zeros(1, 1, 300, 300)).save("ggcnn.pt")`.

use tch::{CModule, Device, Kind, Tensor};

/// The side of GG-CNN's input.
const SIDE: i64 = 300;

fn raised_maps(inputs: &[Tensor]) -> Vec<Tensor> {
    let depth = inputs[0].squeeze_dim(0).squeeze_dim(0);
    let raised = depth.lt(-0.01).to_kind(Kind::Float);
    let total = raised.sum(Kind::Float).clamp_min(1.0);
    let opts = (Kind::Float, Device::Cpu);
    let xs = Tensor::arange(SIDE, opts).view([1, SIDE]);
    let ys = Tensor::arange(SIDE, opts).view([SIDE, 1]);
    let cx = (&raised * &xs).sum(Kind::Float) / &total;
    let cy = (&raised * &ys).sum(Kind::Float) / &total;
    let r2 = (&xs - &cx).square() + (&ys - &cy).square();
    let quality = &raised * (r2 / (-2.0 * 20.0 * 20.0)).exp();
    let cos = quality.ones_like();
    let sin = quality.zeros_like();
    let width = quality.ones_like() * 0.4;
    vec![Tensor::stack(&[quality, cos, sin, width], 0).view([1, 4, SIDE, SIDE])]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "tests/data/models/raised_maps_ggcnn.pt".into());
    simgrasp::util::torch::init();
    let example = Tensor::zeros([1, 1, SIDE, SIDE], (Kind::Float, Device::Cpu));
    let mut f = |inputs: &[Tensor]| raised_maps(inputs);
    let module = CModule::create_by_tracing("RaisedMaps", "forward", &[example], &mut f)?;
    module.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
