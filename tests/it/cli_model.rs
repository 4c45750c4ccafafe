//! The learned predictors from the command line: `train` writes a checkpoint that `cornell-eval
//! --model` scores on its held-out fold, `cornell-eval --train` cross-validates, `predict` draws,
//! `trial` and `batch` run a checkpoint, and bad input exits 2 naming what is wrong.

use crate::common::{bundled_samples, path, scenes_dir, simgrasp};

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

const QUICK: &[&str] = &[
    "--backbone",
    "tiny",
    "--epochs",
    "1",
    "--finetune-epochs",
    "1",
    "--batch",
    "2",
    "--lr",
    "0.01",
    "--device",
    "cpu",
];

#[test]
fn train_then_score_predict_and_grasp_with_the_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("ckpt");
    let samples = bundled_samples();
    let mut args = vec![
        "train",
        "--dataset",
        path(&samples),
        "--out",
        path(&ckpt),
        "--folds",
        "2",
        "--fold",
        "1",
        "--seed",
        "3",
    ];
    args.extend_from_slice(QUICK);
    let out = simgrasp(&args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("epoch   2 stage 2"), "{stdout}");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ckpt.join("checkpoint.json")).unwrap())
            .unwrap();
    assert_eq!(meta["state"]["epochs_done"], 2);
    assert_eq!(meta["training"]["fold"], 1);
    assert_eq!(meta["model"]["backbone"], "tiny");
    // Running it again resumes: nothing left to do, the checkpoint stays as it was.
    let before = std::fs::read(ckpt.join("checkpoint.safetensors")).unwrap();
    let again = simgrasp(&args);
    assert!(again.status.success());
    assert_eq!(
        std::fs::read(ckpt.join("checkpoint.safetensors")).unwrap(),
        before
    );

    // cornell-eval --model scores the held-out fold recorded in it (the flags' folds are ignored).
    let json = dir.path().join("report.json");
    let out = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&samples),
        "--model",
        path(&ckpt),
        "--folds",
        "5",
        "--json",
        path(&json),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["fold_count"], 2);
    assert_eq!(report["seed"], 3);
    // The held-out fold dealt again from the checkpoint's own split settings.
    let split: simgrasp::cornell::SplitKind =
        serde_json::from_value(meta["training"]["split"].clone()).unwrap();
    let held_out = simgrasp::cornell::Dataset::open(&samples)
        .unwrap()
        .folds(split, 2, 3)
        .unwrap()
        .members(1)
        .len();
    assert!(held_out > 0);
    assert_eq!(report["images_scored"], held_out as u64);
    assert!(
        report["images"]
            .as_array()
            .unwrap()
            .iter()
            .all(|i| i["fold"] == 1)
    );
    let all = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&samples),
        "--model",
        path(&ckpt),
        "--all-images",
        "--json",
        path(&json),
    ]);
    assert!(all.status.success(), "{}", text(&all.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["images_scored"], 4);

    // predict prints a rectangle and draws it.
    let overlay = dir.path().join("pred.png");
    let out = simgrasp(&[
        "predict",
        "--model",
        path(&ckpt),
        "--rgb",
        path(&samples.join("01/pcd0100r.png")),
        "--depth",
        path(&samples.join("01/pcd0100d.tiff")),
        "--overlay",
        path(&overlay),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // A rectangle regressor proposes exactly one rectangle: one row, ranked 1, whose numbers are
    // those of the checkpoint loaded here and run on the same two files (to the table's 0.1).
    let stdout = text(&out.stdout);
    let rows: Vec<Vec<f64>> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("rank"))
        .skip(1)
        .take_while(|l| !l.starts_with("overlay"))
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1, "{stdout}");
    // (Loading builds a network from libtorch's global generator before restoring the weights:
    // in turn with the tests that seed it, tests/it/model.rs.)
    let predictor = {
        let _turn = crate::model::rng_turn();
        simgrasp::predict::learned::NetPredictor::load(
            &ckpt,
            simgrasp::util::torch::DeviceRequest::Cpu,
            false,
        )
        .unwrap()
    };
    let rgbd = simgrasp::cornell::read_rgbd(
        &samples.join("01/pcd0100r.png"),
        &samples.join("01/pcd0100d.tiff"),
    )
    .unwrap();
    let mine = simgrasp::predict::Predictor::predict(&predictor, &rgbd).unwrap();
    assert_eq!(mine.len(), 1);
    let g = mine[0];
    let want = [
        1.0,
        g.x_px,
        g.y_px,
        g.angle_rad.to_degrees(),
        g.opening_px,
        g.plate_px,
    ];
    for (got, want) in rows[0].iter().zip(want) {
        assert!((got - want).abs() <= 0.05 + 1e-4, "{stdout}: {want}");
    }
    let picture = image::open(&overlay).unwrap();
    assert_eq!((picture.width(), picture.height()), (640, 480));

    // The closed loop and a batch take the checkpoint folder as --model.
    let trial_json = dir.path().join("trial.json");
    let out = simgrasp(&[
        "trial",
        "--scene",
        path(&scenes_dir().join("box.ron")),
        "--model",
        path(&ckpt),
        "--json",
        path(&trial_json),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("multimodal-tiny"),
        "{}",
        text(&out.stdout)
    );
    let trial: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trial_json).unwrap()).unwrap();
    assert_eq!(trial["predictor"], "multimodal-tiny:ckpt");
    assert_eq!(trial["rectangles_proposed"], 1);
    // Its one rectangle, carried to the table by box.ron's top camera: straight down from
    // (0, 0, 1.32), fx = fy = 525, principal point (319.5, 239.5), image right = +X and up = +Y.
    // A pixel (u, v) on a surface Z below the camera is at X = (u - 319.5) Z / 525 and
    // Y = (239.5 - v) Z / 525: Z = 0.60 m on the table, 0.50 m on the box's top, which covers
    // the 52.5 px square about the principal point. The opening is the width so measured plus
    // the projection's 1 cm margin each side.
    let attempt = &trial["attempts"][0];
    let r: simgrasp::Grasp5 = serde_json::from_value(attempt["rectangle"].clone()).unwrap();
    let from_centre = (r.x_px - 319.5).abs().max((r.y_px - 239.5).abs());
    let reach = r.opening_px.hypot(r.plate_px) / 2.0;
    let z = if from_centre > 26.25 + reach + 1.0 {
        0.60
    } else if from_centre + reach + 1.0 < 26.25 {
        0.50
    } else {
        panic!("the rectangle straddles the box's edge: {r:?}; choose another seed")
    };
    let pose = &attempt["projection"]["pose"];
    let (x, y) = (
        pose["position_m"][0].as_f64().unwrap(),
        pose["position_m"][1].as_f64().unwrap(),
    );
    assert!((x - (r.x_px - 319.5) * z / 525.0).abs() < 1e-4, "{x} {r:?}");
    assert!((y - (239.5 - r.y_px) * z / 525.0).abs() < 1e-4, "{y} {r:?}");
    let opening = pose["opening_m"].as_f64().unwrap();
    assert!(
        (opening - (r.opening_px * z / 525.0 + 0.02)).abs() < 1e-4,
        "{opening} {r:?}"
    );
    let results = dir.path().join("batch.jsonl");
    let out = simgrasp(&[
        "batch",
        "--scenes",
        path(&scenes_dir()),
        "--trials-per-scene",
        "1",
        "--model",
        path(&ckpt),
        "--results",
        path(&results),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // One trial of each of the twelve scenes in scenes/ (listed by hand), each by the checkpoint.
    let records: Vec<serde_json::Value> = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let mut scenes: Vec<&str> = records
        .iter()
        .map(|r| r["scene"].as_str().unwrap())
        .collect();
    scenes.sort_unstable();
    assert_eq!(
        scenes,
        [
            "ball",
            "banana",
            "block",
            "bottle",
            "bowl",
            "box",
            "carton",
            "clutter",
            "flat_card",
            "mug",
            "screwdriver",
            "tape_roll"
        ]
    );
    for r in &records {
        assert_eq!(r["index"], 0, "{r}");
        assert_eq!(r["predictor"], "multimodal-tiny:ckpt", "{r}");
    }
}

#[test]
fn cornell_eval_train_cross_validates_every_fold() {
    let dir = tempfile::tempdir().unwrap();
    let checkpoints = dir.path().join("ck");
    let json = dir.path().join("report.json");
    let samples = bundled_samples();
    let mut args = vec![
        "cornell-eval",
        "--dataset",
        path(&samples),
        "--train",
        "--arch",
        "unimodal-rgd",
        "--folds",
        "2",
        "--checkpoints",
        path(&checkpoints),
        "--json",
        path(&json),
    ];
    args.extend_from_slice(QUICK);
    let out = simgrasp(&args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["images_scored"], 4);
    assert_eq!(report["folds"].as_array().unwrap().len(), 2);
    // Each fold's accuracy counted again from the per-image verdicts (not from the fold list),
    // and their mean. The image split deals 4 images into 2 folds of 2 (position x 2 / 4).
    let folds = report["folds"].as_array().unwrap();
    let images = report["images"].as_array().unwrap();
    let mut accuracies = Vec::new();
    for k in 0..2u64 {
        let members: Vec<&serde_json::Value> = images.iter().filter(|i| i["fold"] == k).collect();
        assert_eq!(members.len(), 2, "fold {k}");
        let hits = members.iter().filter(|i| i["hit"] == true).count();
        let fold = &folds[k as usize];
        assert_eq!(
            (fold["images"].as_u64(), fold["hits"].as_u64()),
            (Some(2), Some(hits as u64))
        );
        assert_eq!(
            fold["accuracy"].as_f64(),
            Some(hits as f64 / 2.0),
            "fold {k}"
        );
        accuracies.push(hits as f64 / 2.0);
    }
    let mean = (accuracies[0] + accuracies[1]) / 2.0;
    assert!((report["fold_accuracy_mean"].as_f64().unwrap() - mean).abs() < 1e-12);
    assert!(
        report["predictor"]
            .as_str()
            .unwrap()
            .contains("unimodal-rgd-tiny")
    );
    for k in 0..2 {
        assert!(
            checkpoints
                .join(format!("fold-{k}/checkpoint.safetensors"))
                .is_file()
        );
    }
    assert!(text(&out.stdout).contains("fold accuracy"));
}

fn assert_bad_input(args: &[&str], needles: &[&str]) {
    let out = simgrasp(args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?}: {}",
        text(&out.stderr)
    );
    let err = text(&out.stderr);
    for needle in needles {
        assert!(err.contains(needle), "{needle:?} not in: {err}");
    }
}

#[test]
fn bad_training_and_model_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let samples = bundled_samples();
    let ckpt = dir.path().join("ckpt");
    let mut args = vec![
        "train",
        "--dataset",
        path(&samples),
        "--out",
        path(&ckpt),
        "--folds",
        "2",
        "--fold",
        "2",
    ];
    args.extend_from_slice(QUICK);
    assert_bad_input(&args, &["fold", "0 to 1"]);
    // Issue 49, case 14: --out under a file was found only when the first epoch's checkpoint was
    // written; now before the first step (no epoch line printed).
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("ckpt");
    let mut args = vec!["train", "--dataset", path(&samples), "--out", path(&under)];
    args.extend_from_slice(QUICK);
    let out = simgrasp(&args);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("cannot be made: ")
            && text(&out.stderr).contains("a_file is a file"),
        "{}",
        text(&out.stderr)
    );
    assert!(
        !text(&out.stdout).contains("epoch"),
        "{}",
        text(&out.stdout)
    );
    // A NaN rotation is named as the rotation (it was blamed on the learning rate).
    let mut args = vec![
        "train",
        "--dataset",
        path(&samples),
        "--out",
        path(&ckpt),
        "--folds",
        "2",
        "--rotate-deg",
        "NaN",
    ];
    args.extend_from_slice(QUICK);
    assert_bad_input(
        &args,
        &["rotate-deg: must be a number of degrees in [0, 180], not NaN"],
    );
    // The tried quality counts the width where grasps lifted: the reference's width is refused.
    let mut args = vec![
        "train",
        "--dataset",
        path(&samples),
        "--out",
        path(&ckpt),
        "--folds",
        "2",
        "--arch",
        "ggcnn",
        "--quality-loss",
        "tried",
        "--width-loss",
        "everywhere",
    ];
    args.extend_from_slice(QUICK);
    assert_bad_input(&args, &["width-loss: `--quality-loss tried`"]);
    let weights = dir.path().join("weights.safetensors");
    std::fs::write(&weights, b"not a safetensors file").unwrap();
    let mut args = vec![
        "train",
        "--dataset",
        path(&samples),
        "--out",
        path(&ckpt),
        "--folds",
        "2",
        "--backbone-weights",
        path(&weights),
    ];
    args.extend_from_slice(QUICK);
    assert_bad_input(&args, &["weights.safetensors", "safetensors"]);
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert_bad_input(
        &[
            "cornell-eval",
            "--dataset",
            path(&samples),
            "--model",
            path(&empty),
        ],
        &["empty", "not a checkpoint folder"],
    );
    assert_bad_input(
        &[
            "predict",
            "--model",
            path(&empty),
            "--rgb",
            "x.png",
            "--depth",
            "x.tiff",
        ],
        &["not a checkpoint folder"],
    );
    assert_bad_input(
        &[
            "cornell-eval",
            "--dataset",
            path(&samples),
            "--model",
            path(&empty),
            "--train",
        ],
        &["cannot be used with"],
    );
}

/// Issue 49's second case: `model init` into a folder that holds a checkpoint is refused, exit 2,
/// and the checkpoint keeps its bytes (it replaced trained weights with random ones).
#[test]
fn model_init_over_a_checkpoint_is_refused_and_the_weights_survive() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("ckpt");
    let init = |seed: &str| {
        simgrasp(&[
            "model",
            "init",
            "--backbone",
            "tiny",
            "--seed",
            seed,
            "--out",
            path(&ckpt),
        ])
    };
    let first = init("1");
    assert!(first.status.success(), "{}", text(&first.stderr));
    let weights = std::fs::read(ckpt.join("checkpoint.safetensors")).unwrap();
    let again = init("2");
    assert_eq!(again.status.code(), Some(2), "{}", text(&again.stderr));
    let message = text(&again.stderr);
    assert!(message.contains("holds a checkpoint"), "{message}");
    assert!(message.contains("checkpoint.json"), "{message}");
    assert_eq!(
        std::fs::read(ckpt.join("checkpoint.safetensors")).unwrap(),
        weights
    );
}

/// `--model CKPT --peak-distance 5 --widest-too` is the learned default with another checkpoint:
/// given the default's own, the same rectangles in the same order. Beside any other predictor
/// the flag is refused.
#[test]
fn a_model_read_as_the_learned_default_reads_gives_the_defaults_rectangles() {
    let dir = tempfile::tempdir().unwrap();
    let mug = scenes_dir().join("mug.ron");
    let attempts = |name: &str, predictor: &[&str]| {
        let json = dir.path().join(format!("{name}.json"));
        let mut args = vec![
            "trial",
            "--scene",
            path(&mug),
            "--top",
            "6",
            "--screen",
            "1",
        ];
        args.extend_from_slice(predictor);
        args.extend_from_slice(&["--json", path(&json)]);
        let out = simgrasp(&args);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        report["attempts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["rectangle"].clone())
            .collect::<Vec<_>>()
    };
    let default = attempts("default", &["--predictor", "learned"]);
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/ggcnn-rgbd-synth");
    let read_alike = attempts(
        "model",
        &[
            "--model",
            path(&model),
            "--peak-distance",
            "5",
            "--widest-too",
        ],
    );
    assert!(default.len() >= 2, "{default:?}");
    assert_eq!(default, read_alike);
    // Without --widest-too the widened ones are missing: those at the centre and angle of the
    // rectangle before them, wider.
    let plain = attempts("plain", &["--model", path(&model), "--peak-distance", "5"]);
    let widened = |i: usize| {
        let (a, b) = (&default[i - 1], &default[i]);
        ["x_px", "y_px", "angle_rad"].iter().all(|k| a[k] == b[k])
            && b["opening_px"].as_f64() > a["opening_px"].as_f64()
    };
    let unwidened: Vec<_> = (0..default.len())
        .filter(|&i| i == 0 || !widened(i))
        .map(|i| default[i].clone())
        .collect();
    assert!(unwidened.len() < default.len(), "{default:?}");
    assert_eq!(unwidened[..], plain[..unwidened.len()]);
    let refused = simgrasp(&[
        "trial",
        "--scene",
        path(&mug),
        "--predictor",
        "analytic",
        "--widest-too",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        text(&refused.stderr).contains("--widest-too"),
        "{}",
        text(&refused.stderr)
    );
}
