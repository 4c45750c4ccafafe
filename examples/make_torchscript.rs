//! Makes `tests/data/models/raised_blob.pt`, the small TorchScript file the tests put through
//! simgrasp's `--model` contract: a traced module that looks at the depth channel, takes the pixels
//! at least 1 cm nearer than their row's median (what stands up from a table seen at a slant),
//! and proposes one horizontal rectangle at their centroid, sized by their spread, with score 1.
//! It is traced at 640 x 480 and takes images of that size. Input [1, 4, H, W] (RGB in [0, 1], depth in
//! metres, 0 = no reading); output [1, 6] (x_px, y_px, angle_rad, opening_px, plate_px, score).
//!
//! `cargo run --release --example make_torchscript [OUT.pt]`. A researcher's own network comes the
//! same way from Python: `torch.jit.trace(model, torch.zeros(1, 4, 480, 640)).save("model.pt")`.

use tch::{CModule, Device, Kind, Tensor};

fn raised_blob(inputs: &[Tensor]) -> Vec<Tensor> {
    let x = &inputs[0];
    let size = x.size();
    let (h, w) = (size[2], size[3]);
    let depth = x.narrow(1, 3, 1).squeeze_dim(0).squeeze_dim(0);
    let valid = depth.gt(0.0).to_kind(Kind::Float);
    // Missing readings count as far away.
    let filled: Tensor = &depth * &valid + (-&valid + 1.0) * 1e3;
    let (row_median, _) = filled.median_dim(1, true);
    let blob = (row_median - &filled).gt(0.01).to_kind(Kind::Float) * &valid;
    let total = blob.sum(Kind::Float).clamp_min(1.0);
    let opts = (Kind::Float, Device::Cpu);
    let xs = Tensor::arange(w, opts).view([1, w]);
    let ys = Tensor::arange(h, opts).view([h, 1]);
    let cx = (&blob * &xs).sum(Kind::Float) / &total;
    let cy = (&blob * &ys).sum(Kind::Float) / &total;
    let spread = |coord: &Tensor, centre: &Tensor| {
        ((&blob * (coord - centre).square()).sum(Kind::Float) / &total).sqrt()
    };
    let opening = (spread(&xs, &cx) * 4.0).clamp(10.0, 200.0);
    let plate = (spread(&ys, &cy) * 2.0).clamp(10.0, 100.0);
    let zero = Tensor::zeros([], opts);
    let one = Tensor::ones([], opts);
    vec![Tensor::stack(&[cx, cy, zero, opening, plate, one], 0).view([1, 6])]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "tests/data/models/raised_blob.pt".into());
    simgrasp::util::torch::init();
    let example = Tensor::zeros([1, 4, 480, 640], (Kind::Float, Device::Cpu));
    let mut f = |inputs: &[Tensor]| raised_blob(inputs);
    let module = CModule::create_by_tracing("RaisedBlob", "forward", &[example], &mut f)?;
    module.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
