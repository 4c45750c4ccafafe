//! Golden values: the seeds, labels and batch results today's code derives, pinned so that a
//! refactor of the shared mechanisms (seed derivation, perturbation, results files) changes none
//! of them silently. When a change means to alter one, re-record it here in the same commit and
//! say why.

use crate::common::scenes_dir;
use simgrasp::runs::batch::trial_seed;
use simgrasp::runs::synth::draw_seed;

#[test]
fn trial_and_draw_seeds_are_pinned() {
    let trial: Vec<u64> = [
        (0, "box", 0),
        (0, "box", 4),
        (7, "mug", 3),
        (u64::MAX, "tape_roll", 9),
    ]
    .iter()
    .map(|&(seed, scene, index)| trial_seed(seed, scene, index))
    .collect();
    let draws: Vec<u64> = [(0, 100, 0), (0, 101, 0), (3, 150, 2), (11, 1599, 19)]
        .iter()
        .map(|&(seed, id, draw)| draw_seed(seed, id, draw))
        .collect();
    assert_eq!(
        trial,
        [
            188909728179686938,
            880260182758386087,
            2407447423905187508,
            14650548082925465188
        ],
        "trial seeds"
    );
    assert_eq!(
        draws,
        [
            10814367889343551974,
            10216703792368820155,
            7192456387209976090,
            1500340081799806345
        ],
        "draw seeds"
    );
}

#[test]
fn a_small_batch_and_a_tiny_synth_set_are_pinned() {
    use simgrasp::predict::AnalyticPredictor;
    use simgrasp::runs::batch::{BatchConfig, run_batch};
    let library: Vec<_> = ["box.ron", "mug.ron"]
        .iter()
        .map(|n| simgrasp::scene::load_scene(&scenes_dir().join(n)).unwrap())
        .collect();
    let grippers = simgrasp::gripper::load_grippers(&library).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let config = BatchConfig {
        trials_per_scene: 2,
        seed: 5,
        ..BatchConfig::default()
    };
    let records = run_batch(
        &library,
        &grippers,
        &AnalyticPredictor::default(),
        &config,
        &dir.path().join("r.jsonl"),
        &|| {},
    )
    .unwrap();
    let got: Vec<(String, u64, String, u64)> = records
        .iter()
        .map(|r| {
            (
                r.scene.clone(),
                r.seed,
                r.outcome.as_str().to_string(),
                r.lift_height_m.unwrap().to_bits(),
            )
        })
        .collect();
    // Re-pinned 2026-12-23: the gripper's frame-only `tool` link no longer adds a 10 g default
    // mass to the palm (0.41 -> 0.40 kg); the lifts moved by under 0.1 mm, no outcome changed.
    // Re-pinned 2026-12-25: contacts at 960 Hz, not 120, and the mug as the merged shell
    // (docs/results.md, "Soft contacts on thin parts"); the lifts moved by 0.005-0.2 mm, no
    // outcome changed.
    let pinned: Vec<(String, u64, String, u64)> = [
        ("box", 570895745553282006, "success", 4596366132075560960),
        ("box", 2580434805419840294, "success", 4596363196465414144),
        ("mug", 7369049547683810087, "success", 4596368852937342976),
        ("mug", 15835709438871500317, "success", 4596367338961371136),
    ]
    .iter()
    .map(|&(s, seed, o, bits)| (s.to_string(), seed, o.to_string(), bits))
    .collect();
    assert_eq!(got, pinned, "batch records");
    // The synth labels under the default opening rule (clamp: a candidate wider than the gripper
    // is tried at the widest opening) and, pinned since before that rule, under the exact rule
    // (such a candidate is refused): only the rule changed them.
    let labels_with = |rule: simgrasp::grasp::OpeningRule, name: &str| -> String {
        let set = dir.path().join(name);
        let synth = simgrasp::runs::synth::SynthConfig {
            images: 2,
            candidates: 6,
            seed: 11,
            library: library.iter().map(|s| s.scene.name.clone()).collect(),
            view: simgrasp::scene::View::Top,
            content_hash: None,
            shard: None,
            objects: None,
            sensor: simgrasp::perception::sensor::SensorModel::default(),
            randomisation: None,
        };
        simgrasp::runs::synth::run_synth(
            &library,
            &grippers,
            &set,
            &synth,
            &simgrasp::grasp::ProjectionConfig {
                opening: rule,
                ..Default::default()
            },
            &|| {},
        )
        .unwrap();
        [
            "01/pcd0100cpos.txt",
            "01/pcd0100cneg.txt",
            "01/pcd0101cpos.txt",
            "01/pcd0101cneg.txt",
        ]
        .iter()
        .map(|f| std::fs::read_to_string(set.join(f)).unwrap())
        .collect()
    };
    // Re-pinned 2026-12-25 (the contacts and the mug's decomposition, as above): the settled poses
    // moved, so 1 to 3 rectangles of each file are others; the counts stay (4 and 3 lifted of 6).
    let exact = labels_with(simgrasp::grasp::OpeningRule::Exact, "exact");
    assert_eq!(
        fnv(&exact),
        11766868696596887794,
        "synth labels, exact rule:\n{exact}"
    );
    let clamp = labels_with(simgrasp::grasp::OpeningRule::Clamp, "clamp");
    assert_eq!(
        fnv(&clamp),
        3214046102466757430,
        "synth labels, clamp rule:\n{clamp}"
    );
}

fn fnv(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
