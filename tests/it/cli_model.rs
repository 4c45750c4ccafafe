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
    assert!(
        text(&out.stdout).contains("   1  "),
        "{}",
        text(&out.stdout)
    );
    let picture = image::open(&overlay).unwrap();
    assert_eq!((picture.width(), picture.height()), (640, 480));

    // The closed loop and a batch take the checkpoint folder as --model.
    let out = simgrasp(&[
        "trial",
        "--scene",
        path(&scenes_dir().join("box.ron")),
        "--model",
        path(&ckpt),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("multimodal-tiny"),
        "{}",
        text(&out.stdout)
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
    assert_eq!(
        std::fs::read_to_string(&results).unwrap().lines().count(),
        10
    );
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
    // The mean of the folds' accuracies, recomputed from the folds listed.
    let folds = report["folds"].as_array().unwrap();
    let accuracies: Vec<f64> = folds
        .iter()
        .filter_map(|f| f["accuracy"].as_f64())
        .collect();
    let mean = accuracies.iter().sum::<f64>() / accuracies.len() as f64;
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
