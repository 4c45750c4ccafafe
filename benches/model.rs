//! Speed of the tch grasp networks on the CPU: frames per second of each architecture and
//! backbone at batch 1 and 32 (forward pass in inference mode on prepared 224 x 224 inputs), the
//! grasp-map networks at batch 1 on their own inputs (GG-CNN 1 x 300 x 300, GR-ConvNet
//! 4 x 224 x 224) in float32 and in bfloat16 (`--half` on the CPU), the decoding of their maps,
//! the input pipeline per image, and one SGD training step (multi-modal, batch 32). libtorch uses
//! its default threads (2 here).
//!
//! `cargo bench --bench model` runs everything (about 10 minutes on 2 cores);
//! `cargo bench --bench model -- resnet50` only the paper's backbone, `-- maps` the map networks.
//! Under `cargo test --all-targets` each runs once, the batches of 32 as batches of 2.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use simgrasp::predict::learned::maps::GraspMaps;
use simgrasp::predict::learned::maps::decode::{DecodeConfig, decode_maps};
use simgrasp::predict::learned::{
    Arch, Backbone, CropFrame, GraspNet, MAP_GRASPS, ModelConfig, Network, Sgd, input_planes,
};
use std::time::Duration;
use tch::nn::{ModuleT, VarStore};
use tch::{Device, Kind, Reduction, Tensor};

/// The large batch: 32 when criterion measures (`cargo bench` passes `--bench`); 2 when
/// `cargo test --all-targets` runs each benchmark once to see that it works, where a ResNet-50
/// pair's forward pass and training step at 32 took most of a minute and test nothing more.
fn large_batch() -> i64 {
    if std::env::args().any(|a| a == "--bench") {
        32
    } else {
        2
    }
}

fn input(batch: i64) -> Tensor {
    Tensor::rand([batch, 4, 224, 224], (Kind::Float, Device::Cpu))
}

fn forward(c: &mut Criterion) {
    simgrasp::util::torch::init();
    tch::manual_seed(0);
    let mut group = c.benchmark_group("forward");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for backbone in [
        Backbone::Tiny,
        Backbone::Resnet18,
        Backbone::Resnet34,
        Backbone::Resnet50,
    ] {
        for arch in [Arch::Multimodal, Arch::UnimodalRgd] {
            let vs = VarStore::new(Device::Cpu);
            let net = GraspNet::new(&vs.root(), ModelConfig::new(arch, backbone));
            for batch in [1, large_batch()] {
                let x = input(batch);
                group.throughput(Throughput::Elements(batch as u64));
                group.measurement_time(Duration::from_secs(if batch == 1 { 5 } else { 20 }));
                let id = format!("{}-{}", arch.as_str(), backbone.as_str());
                group.bench_with_input(BenchmarkId::new(id, batch), &x, |b, x| {
                    b.iter(|| tch::no_grad(|| net.forward_t(x, false)).size())
                });
            }
        }
    }
    group.finish();
}

fn maps(c: &mut Criterion) {
    simgrasp::util::torch::init();
    tch::manual_seed(0);
    let mut group = c.benchmark_group("maps");
    group.sample_size(20);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(10));
    group.throughput(Throughput::Elements(1));
    for arch in [Arch::Ggcnn, Arch::Grconvnet] {
        let config = ModelConfig::new(arch, Backbone::Tiny);
        let vs = VarStore::new(Device::Cpu);
        let net = Network::new(&vs.root(), config);
        let s = i64::from(config.input_px);
        let x = Tensor::rand(
            [1, config.input_channels() as i64, s, s],
            (Kind::Float, Device::Cpu),
        );
        group.bench_function(format!("{}/1", config.label()), |b| {
            b.iter(|| tch::no_grad(|| net.forward_t(&x, false)).size())
        });
        // `--half` on the CPU: the same network in bfloat16 (`simgrasp::predict::learned::half_kind`).
        let mut vs_half = VarStore::new(Device::Cpu);
        let net_half = Network::new(&vs_half.root(), config);
        vs_half.copy(&vs).expect("the same variables");
        simgrasp::predict::learned::cast_to_half(&mut vs_half);
        let x_half = x.to_kind(simgrasp::predict::learned::half_kind(Device::Cpu));
        group.bench_function(format!("{}-bf16/1", config.label()), |b| {
            b.iter(|| tch::no_grad(|| net_half.forward_t(&x_half, false)).size())
        });
    }
    // The reference post-processing of one 300 x 300 output with a few peaks.
    let mut maps = GraspMaps::zeros(300, 300);
    for (i, q) in maps.quality.iter_mut().enumerate() {
        let (x, y) = ((i % 300) as f32, (i / 300) as f32);
        *q = ((x * 0.05).sin() * (y * 0.07).cos()).max(0.0);
    }
    maps.cos2.fill(1.0);
    maps.width.fill(0.3);
    group.bench_function("decode/300x300", |b| {
        b.iter(|| decode_maps(&maps, &DecodeConfig::default(), MAP_GRASPS).len())
    });
    group.finish();
}

fn pipeline(c: &mut Criterion) {
    let config = ModelConfig::new(Arch::Multimodal, Backbone::Tiny);
    let rgb = image::RgbImage::from_fn(640, 480, |x, y| image::Rgb([x as u8, y as u8, 90]));
    let depth = simgrasp::DepthImage::from_vec(
        640,
        480,
        (0..640 * 480)
            .map(|i| 0.6 + (i % 97) as f32 * 1e-3)
            .collect(),
    )
    .expect("sizes agree");
    let frame = CropFrame::centred(640, 480, &config);
    c.bench_function("input_planes/640x480-to-224", |b| {
        b.iter(|| input_planes(&rgb, &depth, &frame).len())
    });
}

fn training_step(c: &mut Criterion) {
    simgrasp::util::torch::init();
    let mut group = c.benchmark_group("train_step");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(30));
    for backbone in [Backbone::Tiny, Backbone::Resnet50] {
        let vs = VarStore::new(Device::Cpu);
        let config = ModelConfig::new(Arch::Multimodal, backbone);
        let net = GraspNet::new(&vs.root(), config);
        let params = vs
            .variables()
            .into_iter()
            .filter(|(_, t)| t.requires_grad())
            .collect();
        let mut sgd = Sgd::new(params, 1e-4, 0.9, 1e-6);
        let batch = large_batch();
        let x = input(batch);
        let y = Tensor::rand([batch, config.outputs()], (Kind::Float, Device::Cpu));
        group.throughput(Throughput::Elements(batch as u64));
        group.bench_function(format!("multimodal-{}/{batch}", backbone.as_str()), |b| {
            b.iter(|| {
                let loss = net.forward_t(&x, true).mse_loss(&y, Reduction::Mean);
                sgd.zero_grad();
                loss.backward();
                sgd.step();
            })
        });
    }
    group.finish();
}

criterion_group!(benches, maps, pipeline, forward, training_step);
criterion_main!(benches);
