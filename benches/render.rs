//! Rendering speed on this machine's adapter (lavapipe on CPU machines): frames per second at
//! 640x480 and 224x224 including the colour and depth readback (target: 60 fps at 640x480), and a
//! new device plus its first frame (target: first frame within 200 ms of process start); the sensor
//! models on a 640x480 frame, each stream alone and both (what `synth` adds to every image).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use simgrasp::render::Renderer;
use simgrasp::scene::load_scene;
use simgrasp::sim::SimWorld;
use std::path::Path;

fn bench_render(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = load_scene(&root.join("scenes/clutter.ron")).unwrap();
    let mut world = SimWorld::build(&scene).unwrap();
    world.run_for(scene.scene.trial.settle_s);
    let snapshot = world.snapshot(&scene, &[]);
    let clip = scene.clip();
    let renderer = Renderer::shared().unwrap();
    let mut group = c.benchmark_group(format!("render_{}_triangles", snapshot.triangle_count()));
    group.throughput(Throughput::Elements(1));
    let mut small = scene.camera;
    small.intrinsics = simgrasp::Intrinsics {
        fx: 183.75,
        fy: 183.75,
        cx: 111.5,
        cy: 111.5,
        width: 224,
        height: 224,
    };
    for (name, camera) in [("640x480", scene.camera), ("224x224", small)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                renderer
                    .render(&snapshot, &camera, clip)
                    .unwrap()
                    .depth
                    .valid_count()
            })
        });
    }
    group.sample_size(10);
    group.bench_function("new_device_and_first_640x480_frame", |b| {
        b.iter(|| {
            Renderer::new()
                .unwrap()
                .render(&snapshot, &scene.camera, clip)
                .unwrap()
                .depth
                .valid_count()
        })
    });
    group.finish();
    let frame = renderer.render(&snapshot, &scene.camera, clip).unwrap();
    let mut group = c.benchmark_group("sensor_640x480");
    group.sample_size(20);
    let models = [
        (
            "rgb",
            simgrasp::sensor::SensorModel {
                depth: None,
                ..simgrasp::sensor::SensorModel::kinect_v1()
            },
        ),
        (
            "depth",
            simgrasp::sensor::SensorModel {
                rgb: None,
                ..simgrasp::sensor::SensorModel::kinect_v1()
            },
        ),
        ("both", simgrasp::sensor::SensorModel::kinect_v1()),
    ];
    for (name, model) in models {
        group.bench_function(name, |b| {
            b.iter(|| model.apply(&frame, 7).unwrap().depth.valid_count())
        });
    }
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
