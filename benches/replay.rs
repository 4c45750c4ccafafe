//! The replay of a trial: rendering about 100 frames of two 320 x 240 views and encoding the GIF
//! (target: under 2 s for the box's 3.4 s reference trial), and the trial's own recording beside
//! it for scale.

use criterion::{Criterion, criterion_group, criterion_main};
use simgrasp::gripper::GripperModel;
use simgrasp::replay::render_replay;
use simgrasp::scene::load_scene;
use simgrasp::sim::{Trial, TrialMeshes};
use std::path::Path;

fn replay(c: &mut Criterion) {
    let scene = load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/box.ron")).unwrap();
    let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
    let grasp = scene.reference("top_down_centre").unwrap().pose.pose7();
    let mut samples = Vec::new();
    let mut sink = |s| samples.push(s);
    Trial::new(&scene, &gripper)
        .run(&grasp, Some(&mut sink))
        .unwrap();
    let meshes = TrialMeshes::new(&scene, &gripper).unwrap();
    let replay = render_replay(&meshes, &scene, &samples, &grasp, 0).unwrap();
    let gif = replay.gif().unwrap();
    eprintln!(
        "box top_down_centre: {:.2} s simulated after the settle, {} frames of {}x{}, GIF {:.0} kB",
        samples.last().unwrap().t_s - samples[0].t_s,
        replay.frames.len(),
        replay.frames[0].width(),
        replay.frames[0].height(),
        gif.len() as f64 / 1e3
    );
    let mut group = c.benchmark_group("replay");
    group.sample_size(10);
    group.bench_function("box_reference_render_and_gif", |b| {
        b.iter(|| {
            let meshes = TrialMeshes::new(&scene, &gripper).unwrap();
            render_replay(&meshes, &scene, &samples, &grasp, 0)
                .unwrap()
                .gif()
                .unwrap()
        })
    });
    group.bench_function("box_reference_trial_recorded", |b| {
        b.iter(|| {
            let mut n = 0usize;
            let mut sink = |_| n += 1;
            Trial::new(&scene, &gripper)
                .run(&grasp, Some(&mut sink))
                .unwrap();
            n
        })
    });
    group.finish();
}

criterion_group!(benches, replay);
criterion_main!(benches);
