//! Speed of the clearing scenarios: a whole pile round of 5 generated objects that the analytic
//! baseline clears (dropping the pile included; throughput in attempts), and one attempt on the
//! settled pile (render, predict, project, trial, remove, settle). The target: under 1 s per
//! attempt on average over a round that clears.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use simgrasp::objects::{Kind, LibraryConfig, generate_library};
use simgrasp::predict::AnalyticPredictor;
use simgrasp::runs::bench::{
    ObjectLibrary, RoundEnd, Scenario, ScenarioConfig, attempt, pile_poses, round_members,
    round_seed, run_round, settle, with_objects,
};
use std::time::Duration;

fn scenario(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    // CI's own objects (seed 9000): the test library (seed 1000) is never run along the way.
    let config = LibraryConfig {
        count: 20,
        seed: 9000,
        kinds: Kind::ALL.to_vec(),
        max_opening_m: 0.10,
    };
    generate_library(dir.path(), &config).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let library =
        ObjectLibrary::open(dir.path(), &root.join("robots/parallel_gripper.urdf")).unwrap();
    let gripper = simgrasp::gripper::GripperModel::load(&library.gripper_urdf).unwrap();
    let predictor = AnalyticPredictor::default();
    let pile = ScenarioConfig {
        scenario: Scenario::Pile,
        ..ScenarioConfig::default()
    };
    // The first round the baseline clears (also warms the decompositions).
    let (round, attempts) = (0..20)
        .find_map(|r| {
            let outcome = run_round(&library, &gripper, &predictor, &pile, r, None).unwrap();
            (outcome.ended == RoundEnd::Cleared).then_some((r, outcome.attempts.len()))
        })
        .expect("a pile round the analytic baseline clears");
    eprintln!("pile round {round} clears in {attempts} attempts");
    let mut group = c.benchmark_group("scenario");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(20));
    group.throughput(Throughput::Elements(attempts as u64));
    group.bench_function("pile_round_that_clears_5_objects", |b| {
        b.iter(|| run_round(&library, &gripper, &predictor, &pile, round, None).unwrap())
    });
    // One attempt on that round's settled pile.
    let members = round_members(&library, &pile, round);
    let template = library
        .scene(
            "bench_pile",
            &members,
            &vec![nalgebra::Isometry3::identity(); 5],
            pile.view,
        )
        .unwrap();
    let mut rng =
        simgrasp::util::rng::substream(round_seed(pile.seed, Scenario::Pile, round), &[2]);
    let poses = pile_poses(&library, &template, &members, &mut rng).unwrap();
    let all: Vec<usize> = (0..members.len()).collect();
    let state = with_objects(&template, &all, &poses);
    let state = with_objects(&state, &all, &settle(&state).unwrap());
    group.throughput(Throughput::Elements(1));
    group.bench_function("pile_attempt_5_objects", |b| {
        b.iter(|| attempt(&state, &gripper, &predictor, &pile, None).unwrap())
    });
    group.finish();
}

criterion_group!(benches, scenario);
criterion_main!(benches);
