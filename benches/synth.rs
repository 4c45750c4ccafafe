//! Speed of physics labelling: one synth draw (randomise, settle, render, 20 candidates each
//! projected and tried in physics) on one thread, 8 images in parallel on every core (the
//! figure that becomes "labelled images per minute"; redraws for want of a positive included),
//! and one pile image of 5 generated objects on one thread (`synth --objects DIR --scenario pile`:
//! the pile dropped and settled, rendered, 20 candidates tried; the objects of CI's seed, 9000,
//! never the test library's).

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
            let names = library.iter().map(|s| s.scene.name.clone()).collect();
            let config = SynthConfig::new(8, 20, run, names);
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
    pile_image(&mut group, &projection);
    group.finish();
}

/// One labelled pile image of 5 generated objects, on one thread.
fn pile_image(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    projection: &ProjectionConfig,
) {
    let objects = tempfile::tempdir().unwrap();
    let library = simgrasp::objects::LibraryConfig {
        count: 20,
        seed: 9000,
        kinds: simgrasp::objects::Kind::ALL.to_vec(),
        max_opening_m: 0.10,
    };
    simgrasp::objects::generate_library(objects.path(), &library).unwrap();
    let gripper = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/parallel_gripper.urdf");
    let settings = simgrasp::runs::synth::SynthObjects {
        dir: objects.path().display().to_string(),
        scenario: simgrasp::runs::bench::Scenario::Pile,
        objects_per_scene: 5,
    };
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    group.throughput(Throughput::Elements(1));
    let mut run = 0u64;
    group.bench_function("pile_image_5_objects_20_candidates_one_thread", |b| {
        b.iter(|| {
            run += 1;
            let dir = tempfile::tempdir().unwrap();
            // The object names and settings are filled in by `run_synth_on_objects`.
            let config = SynthConfig::new(1, 20, run, Vec::new());
            one_thread.install(|| {
                simgrasp::runs::synth::run_synth_on_objects(
                    &settings,
                    &gripper,
                    dir.path(),
                    &config,
                    projection,
                    &|| {},
                )
                .unwrap()
                .images
            })
        })
    });
}

criterion_group!(benches, synth);
criterion_main!(benches);
