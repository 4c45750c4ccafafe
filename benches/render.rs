//! Rendering speed on this machine's adapter (lavapipe on CPU machines): frames per second at
//! 640x480 and 224x224 including the colour and depth readback, with every realism feature on
//! (shadows, a textured table and objects, the room around them; target: 60 fps at 640x480), the
//! same untextured (what the textures cost), without shadows (what the shadow pass and the
//! per-pixel lookup cost), at 64x48 (what a frame costs whatever its size: the shadow pass, the
//! geometry, the submission), and of nothing at all at 640x480 (clearing, reading back and
//! decoding); a new device plus its first frame (target: first frame within 200 ms of process
//! start); the sensor models on a 640x480 frame, each stream alone and both (what `synth` adds to
//! every image).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use simgrasp::perception::render::Renderer;
use simgrasp::perception::texture::{Pattern, Texture};
use simgrasp::scene::load_scene;
use simgrasp::sim::SimWorld;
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
    // Frame times on a CPU rasteriser depend on the driver's version: say which one ran.
    eprintln!("render bench on {}", renderer.adapter());
    let mut group = c.benchmark_group(format!("render_{}_triangles", snapshot.triangle_count()));
    group.throughput(Throughput::Elements(1));
    // The scene's camera with another image size and the focal length scaled to keep its view.
    let sized = |width: u32, height: u32| {
        let mut camera = scene.camera;
        let f = scene.camera.intrinsics.fx * f64::from(width)
            / f64::from(scene.camera.intrinsics.width);
        camera.intrinsics = simgrasp::Intrinsics {
            fx: f,
            fy: f,
            cx: (f64::from(width) - 1.0) / 2.0,
            cy: (f64::from(height) - 1.0) / 2.0,
            width,
            height,
        };
        camera
    };
    let small = sized(224, 224);
    let tiny = sized(64, 48);
    let nothing = simgrasp::perception::snapshot::Snapshot::default();
    let lit = simgrasp::perception::render::Lighting::default();
    let unshadowed = simgrasp::perception::render::Lighting {
        shadows: false,
        ..lit
    };
    for (name, camera, snapshot, lighting) in [
        ("640x480", scene.camera, &snapshot, &lit),
        ("224x224", small, &snapshot, &lit),
        ("640x480_untextured", scene.camera, &plain, &lit),
        ("640x480_no_shadows", scene.camera, &snapshot, &unshadowed),
        ("64x48", tiny, &snapshot, &lit),
        ("640x480_nothing_drawn", scene.camera, &nothing, &lit),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                renderer
                    .render_lit(snapshot, &camera, clip, [0.0; 3], lighting)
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
            simgrasp::perception::sensor::SensorModel {
                depth: None,
                ..simgrasp::perception::sensor::SensorModel::kinect_v1()
            },
        ),
        (
            "depth",
            simgrasp::perception::sensor::SensorModel {
                rgb: None,
                ..simgrasp::perception::sensor::SensorModel::kinect_v1()
            },
        ),
        (
            "both",
            simgrasp::perception::sensor::SensorModel::kinect_v1(),
        ),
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
