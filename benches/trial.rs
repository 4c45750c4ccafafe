//! Lift-trial throughput: trials per second single-threaded and with rayon on all cores (2 on CI),
//! for a primitive object (the box scene) and the mesh mug; and the mug's convex decomposition
//! (made once per process, then cached). Targets: 20 trials/s per core for a primitive with ~3 s
//! simulated; a first decomposition under 1 s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use simgrasp::Pose7;
use simgrasp::gripper::GripperModel;
use simgrasp::scene::load_scene;
use simgrasp::sim::{Trial, decompose};
use std::path::Path;

fn reference(scene: &simgrasp::scene::LoadedScene, name: &str) -> Pose7 {
    scene.reference(name).unwrap().pose.pose7()
}

fn bench_trials(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("trial");
    group.sample_size(10);
    for (file, grasp_name) in [
        ("box.ron", "top_down_centre"),
        ("mug.ron", "around_the_body"),
    ] {
        let scene = load_scene(&root.join("scenes").join(file)).unwrap();
        let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
        let grasp = reference(&scene, grasp_name);
        let trial = Trial::new(&scene, &gripper);
        // Warm the decomposition cache: the figures are per trial, not per first decomposition.
        trial.run(&grasp, None).unwrap();
        group.throughput(Throughput::Elements(1));
        group.bench_function(format!("{file}_single_thread"), |b| {
            b.iter(|| trial.run(&grasp, None).unwrap().outcome)
        });
        let batch = 8;
        group.throughput(Throughput::Elements(batch));
        group.bench_function(
            format!(
                "{file}_rayon_{}_threads_x{batch}",
                rayon::current_num_threads()
            ),
            |b| {
                b.iter(|| {
                    (0..batch)
                        .into_par_iter()
                        .map(|_| trial.run(&grasp, None).unwrap().steps)
                        .sum::<usize>()
                })
            },
        );
    }
    group.finish();
    let mug =
        simgrasp::objects::mesh::load_mesh(&root.join("scenes/meshes/mug.obj"), [1.0; 3]).unwrap();
    let mut group = c.benchmark_group("convex_decomposition");
    group.sample_size(10);
    group.bench_function("mug_first_time", |b| b.iter(|| decompose(&mug)));
    group.finish();
}

criterion_group!(benches, bench_trials);
criterion_main!(benches);
