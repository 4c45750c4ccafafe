//! The whole loop with the analytic predictor (settle, render, predict, project, simulate), one
//! loop at a time and with rayon on all cores, for a primitive scene and the mesh mug; and where the
//! time goes, stage by stage.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use simgrasp::gripper::GripperModel;
use simgrasp::predict::{AnalyticPredictor, Predictor};
use simgrasp::runs::closed_loop::{ClosedLoopConfig, run_closed_loop};
use simgrasp::scene::load_scene;
use simgrasp::sim::SimWorld;
use simgrasp::sim::capture::render_settled;
use std::path::Path;

fn bench_loop(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let predictor = AnalyticPredictor::default();
    let config = ClosedLoopConfig::default();
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    for file in ["box.ron", "mug.ron"] {
        let scene = load_scene(&root.join("scenes").join(file)).unwrap();
        let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
        run_closed_loop(&scene, &gripper, &predictor, &config).unwrap();
        group.throughput(Throughput::Elements(1));
        group.bench_function(format!("{file}_whole_loop"), |b| {
            b.iter(|| {
                run_closed_loop(&scene, &gripper, &predictor, &config)
                    .unwrap()
                    .attempts
                    .len()
            })
        });
        group.throughput(Throughput::Elements(8));
        group.bench_function(format!("{file}_whole_loop_rayon_x8"), |b| {
            b.iter(|| {
                (0..8)
                    .into_par_iter()
                    .map(|_| {
                        run_closed_loop(&scene, &gripper, &predictor, &config)
                            .unwrap()
                            .attempts
                            .len()
                    })
                    .sum::<usize>()
            })
        });
        group.throughput(Throughput::Elements(1));
        group.bench_function(format!("{file}_stage_settle"), |b| {
            b.iter(|| {
                let mut w = SimWorld::build(&scene).unwrap();
                w.run_for(scene.scene.trial.settle_s);
                w.time_s
            })
        });
        group.bench_function(format!("{file}_stage_settle_and_render"), |b| {
            b.iter(|| render_settled(&scene).unwrap().depth.valid_count())
        });
        let rgbd = render_settled(&scene).unwrap();
        group.bench_function(format!("{file}_stage_predict"), |b| {
            b.iter(|| predictor.predict(&rgbd).unwrap().len())
        });
    }
    group.finish();
}

criterion_group!(benches, bench_loop);
criterion_main!(benches);
