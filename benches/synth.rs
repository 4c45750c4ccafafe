//! Speed of physics labelling: one synth draw (randomise, settle, render, 20 candidates each
//! projected and tried in physics) on one thread, and 8 images in parallel on every core (the
//! figure that becomes "labelled images per minute"; redraws for want of a positive included).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use simgrasp::grasp::ProjectionConfig;
use simgrasp::runs::synth::{Labelling, SynthConfig, draw_seed, label_draw, run_synth};
use simgrasp::scene::load_scene_dir;
use std::path::Path;
use std::time::Duration;

fn synth(c: &mut Criterion) {
    let library = load_scene_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")).unwrap();
    let grippers = simgrasp::gripper::load_grippers(&library).unwrap();
    let projection = ProjectionConfig::default();
    let mut group = c.benchmark_group("synth");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(10));
    let mut draw = 0usize;
    group.bench_function("one_draw_20_candidates", |b| {
        b.iter(|| {
            draw += 1;
            label_draw(
                &library,
                &grippers,
                draw_seed(0, 100, draw),
                &Labelling {
                    candidate_count: 20,
                    projection: &projection,
                    sensor: &simgrasp::perception::sensor::SensorModel::kinect_v1(),
                    randomisation: Some(&simgrasp::runs::synth::Randomisation::default()),
                },
            )
            .unwrap()
            .positives
            .len()
        })
    });
    group.throughput(Throughput::Elements(8));
    let mut run = 0u64;
    group.bench_function("8_images_all_cores", |b| {
        b.iter(|| {
            run += 1;
            let dir = tempfile::tempdir().unwrap();
            let config = SynthConfig {
                images: 8,
                candidates: 20,
                seed: run,
                library: library.iter().map(|s| s.scene.name.clone()).collect(),
                view: simgrasp::scene::View::Top,
                content_hash: None,
                shard: None,
                objects: None,
                // `simgrasp synth`'s default.
                sensor: simgrasp::perception::sensor::SensorModel::kinect_v1(),
                randomisation: Some(simgrasp::runs::synth::Randomisation::default()),
            };
            run_synth(
                &library,
                &grippers,
                dir.path(),
                &config,
                &projection,
                &|| {},
            )
            .unwrap()
            .images
        })
    });
    group.finish();
}

criterion_group!(benches, synth);
criterion_main!(benches);
