//! TorchScript networks as predictors: a module made here by tracing (so no Python is needed)
//! runs in the closed loop and in a batch through `--model`, and a wrong output shape is a clear
//! error.

use crate::common::scenes_dir;
use simgrasp::predict::learned::TorchScriptPredictor;
use simgrasp::predict::{AnalyticPredictor, Predictor};
use simgrasp::util::torch::DeviceRequest;
use std::process::Command;
use tch::{CModule, Kind, Tensor};

/// A traced module that returns `rows` whatever the image, and uses the input (so tracing keeps it).
fn constant_module(rows: &[[f32; 5]], path: &std::path::Path) {
    simgrasp::util::torch::init();
    let flat: Vec<f32> = rows.iter().flatten().copied().collect();
    let constant = Tensor::from_slice(&flat).reshape([rows.len() as i64, 5]);
    let example = Tensor::zeros([1, 4, 480, 640], (Kind::Float, tch::Device::Cpu));
    let mut f = |inputs: &[Tensor]| vec![&constant + inputs[0].sum(Kind::Float) * 0.0];
    let module = CModule::create_by_tracing("Constant", "forward", &[example], &mut f).unwrap();
    module.save(path).unwrap();
}

#[test]
fn a_torchscript_network_drives_the_closed_loop_and_batches() {
    let dir = tempfile::tempdir().unwrap();
    // The analytic predictor's best rectangle on the rendered box scene, as a "network".
    let scene = simgrasp::scene::load_scene(&scenes_dir().join("box.ron")).unwrap();
    let rgbd = simgrasp::sim::capture::render_settled(&scene).unwrap();
    let best = AnalyticPredictor::default().predict(&rgbd).unwrap()[0];
    let model = dir.path().join("constant.pt");
    constant_module(
        &[[
            best.x_px as f32,
            best.y_px as f32,
            best.angle_rad as f32,
            best.opening_px as f32,
            best.plate_px as f32,
        ]],
        &model,
    );
    let loaded = TorchScriptPredictor::load(&model, DeviceRequest::Cpu).unwrap();
    let rects = loaded.predict(&rgbd).unwrap();
    assert_eq!(rects.len(), 1);
    assert!(
        (rects[0].x_px - best.x_px).abs() < 1e-3
            && (rects[0].opening_px - best.opening_px).abs() < 1e-3
    );
    assert_eq!(loaded.name(), "torchscript:constant.pt");

    let json = dir.path().join("loop.json");
    let out = Command::new(env!("CARGO_BIN_EXE_simgrasp"))
        .args([
            "trial",
            "--scene",
            scenes_dir().join("box.ron").to_str().unwrap(),
            "--model",
            model.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["predictor"], "torchscript:constant.pt");
    assert_eq!(report["lifted"], true);

    let results = dir.path().join("batch.jsonl");
    let out = Command::new(env!("CARGO_BIN_EXE_simgrasp"))
        .args([
            "batch",
            "--scenes",
            scenes_dir().to_str().unwrap(),
            "--trials-per-scene",
            "1",
            "--perturb",
            "none",
            "--model",
            model.to_str().unwrap(),
            "--results",
            results.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("| box | 1 | 100.0%"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn wrong_shapes_and_bad_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.pt");
    simgrasp::util::torch::init();
    let example = Tensor::zeros([1, 4, 8, 8], (Kind::Float, tch::Device::Cpu));
    let mut f =
        |inputs: &[Tensor]| vec![inputs[0].sum_dim_intlist([2, 3].as_slice(), false, Kind::Float)];
    CModule::create_by_tracing("Bad", "forward", &[example], &mut f)
        .unwrap()
        .save(&bad)
        .unwrap();
    let scene = simgrasp::scene::load_scene(&scenes_dir().join("box.ron")).unwrap();
    let rgbd = simgrasp::sim::capture::render_settled(&scene).unwrap();
    let err = TorchScriptPredictor::load(&bad, DeviceRequest::Cpu)
        .unwrap()
        .predict(&rgbd)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("[N, 5] or [N, 6]") && err.contains("[1, 4]"),
        "{err}"
    );
    // Issue 49, case 13: a module traced for another input shape failed with libtorch's whole
    // TorchScript traceback; now the input's shape and libtorch's one-line reason.
    let small = dir.path().join("small.pt");
    let example = Tensor::zeros([1, 3, 8, 8], (Kind::Float, tch::Device::Cpu));
    let mut f = |inputs: &[Tensor]| vec![inputs[0].view([1, 192]).narrow(1, 0, 5)];
    CModule::create_by_tracing("Small", "forward", &[example], &mut f)
        .unwrap()
        .save(&small)
        .unwrap();
    let err = TorchScriptPredictor::load(&small, DeviceRequest::Cpu)
        .unwrap()
        .predict(&rgbd)
        .unwrap_err()
        .to_string();
    let (w, h) = (rgbd.depth.width(), rgbd.depth.height());
    let given =
        format!("the module refused its [1, 4, {h}, {w}] input (the `simgrasp` input preset");
    let reason = format!(
        "shape '[1, 192]' is invalid for input of size {}",
        4 * w * h
    );
    assert!(err.contains(&given) && err.contains(&reason), "{err}");
    assert!(!err.contains("Traceback"), "{err}");
    let junk = dir.path().join("junk.pt");
    std::fs::write(&junk, b"not a module").unwrap();
    let err = TorchScriptPredictor::load(&junk, DeviceRequest::Cpu)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("junk.pt") && err.contains("TorchScript"),
        "{err}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_simgrasp"))
        .args([
            "trial",
            "--scene",
            scenes_dir().join("box.ron").to_str().unwrap(),
            "--model",
            dir.path().to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("is not a checkpoint folder"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_committed_torchscript_file_proposes_a_grasp_that_lifts_the_box() {
    // tests/data/models/raised_blob.pt comes from `cargo run --release --example make_torchscript`.
    let model =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/models/raised_blob.pt");
    let predictor = TorchScriptPredictor::load(&model, DeviceRequest::Cpu).unwrap();
    let scene = simgrasp::scene::load_scene(&scenes_dir().join("box.ron")).unwrap();
    let rgbd = simgrasp::sim::capture::render_settled(&scene).unwrap();
    let grasps = predictor.predict(&rgbd).unwrap();
    assert_eq!(grasps.len(), 1);
    let analytic = AnalyticPredictor::default().predict(&rgbd).unwrap()[0];
    assert!(
        (grasps[0].x_px - analytic.x_px).hypot(grasps[0].y_px - analytic.y_px) < 10.0,
        "{:?} vs {analytic:?}",
        grasps[0]
    );
    let out = Command::new(env!("CARGO_BIN_EXE_simgrasp"))
        .args(["trial", "--scene"])
        .arg(scenes_dir().join("box.ron"))
        .arg("--model")
        .arg(&model)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("outcome: success"));
}
