//! Rendering speed on this machine's adapter (lavapipe on CPU machines): frames per second at
//! 640x480 and 224x224 including the colour and depth readback, with every realism feature on
//! (shadows, a textured table and objects, the room around them; target: 60 fps at 640x480), the
//! same untextured (what the textures cost), and a
//! new device plus its first frame (target: first frame within 200 ms of process start); the sensor
//! models on a 640x480 frame, each stream alone and both (what `synth` adds to every image).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use simgrasp::render::Renderer;
use simgrasp::scene::load_scene;
use simgrasp::sim::SimWorld;
use simgrasp::texture::{Pattern, Texture};
use std::path::Path;

fn bench_render(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plain_scene = load_scene(&root.join("scenes/clutter.ron")).unwrap();
    let mut scene = plain_scene.clone();
    let patterns = [
        Pattern::Noise,
        Pattern::Paper,
        Pattern::Cloth,
        Pattern::Wood,
    ];
    scene.scene.table.texture = Texture {
        pattern: Pattern::Wood,
        ..Texture::default()
    };
    for (i, object) in scene.scene.objects.iter_mut().enumerate() {
        object.texture = Texture {
            pattern: patterns[i % patterns.len()],
            seed: i as u64,
            ..Texture::default()
        };
    }
    let mut world = SimWorld::build(&scene).unwrap();
    world.run_for(scene.scene.trial.settle_s);
    let snapshot = world.snapshot(&scene, &[]);
    let plain = world.snapshot(&plain_scene, &[]);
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
    for (name, camera, snapshot) in [
        ("640x480", scene.camera, &snapshot),
        ("224x224", small, &snapshot),
        ("640x480_untextured", scene.camera, &plain),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                renderer
                    .render(snapshot, &camera, clip)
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
