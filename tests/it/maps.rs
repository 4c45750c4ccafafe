//! The grasp-map networks (GG-CNN, GR-ConvNet): their references' layer names and parameter
//! counts, overfitting eight samples, valid rectangles for random, real and NaN-holed depth; the
//! map decoding on hand-made maps (order, angle, width, the ±90° wrap); the TorchScript map
//! contract through `cornell-eval`, `trial` and `batch`; and `simgrasp train --arch ggcnn|grconvnet`.

use crate::common::{bundled_samples, scenes_dir};
use simgrasp::Grasp5;
use simgrasp::cornell::Dataset;
use simgrasp::grasp::{angle_difference_rad, is_hit};
use simgrasp::predict::learned::maps::GraspMaps;
use simgrasp::predict::learned::maps::decode::{DecodeConfig, WidthReading, decode_maps, gaussian};
use simgrasp::predict::learned::maps::input::{centre_crop, reference_planes};
use simgrasp::predict::learned::maps::targets::target_maps;
use simgrasp::predict::learned::{
    Adam, Arch, Backbone, CropFrame, Ggcnn, GrConvNet, ModelConfig, Network,
};
use simgrasp::predict::learned::{DepthReference, Modality};
use std::path::Path;
use std::process::Command;
use tch::nn::{ModuleT, VarStore};
use tch::{Device, Kind, Reduction, Tensor};

fn names(vs: &VarStore) -> Vec<String> {
    let mut names: Vec<String> = vs.variables().into_keys().collect();
    names.sort();
    names
}

fn trainable(vs: &VarStore) -> i64 {
    vs.trainable_variables()
        .iter()
        .map(Tensor::numel)
        .sum::<usize>() as i64
}

#[test]
fn the_networks_carry_their_references_names_and_sizes() {
    simgrasp::util::torch::init();
    let vs = VarStore::new(Device::Cpu);
    let _ = Ggcnn::new(&vs.root(), 1);
    let layers = [
        "conv1",
        "conv2",
        "conv3",
        "convt1",
        "convt2",
        "convt3",
        "pos_output",
        "cos_output",
        "sin_output",
        "width_output",
    ];
    let mut want: Vec<String> = layers
        .iter()
        .flat_map(|l| [format!("{l}.bias"), format!("{l}.weight")])
        .collect();
    want.sort();
    assert_eq!(names(&vs), want);
    // dougsm/ggcnn's layers, weights + biases, depth in: 1x32x9x9, 32x16x5x5, 16x8x3x3 down,
    // 8x8x3x3, 8x16x5x5, 16x32x9x9 up, four 32x1x2x2 heads.
    let by_hand = (32 * 81 + 32)
        + (32 * 16 * 25 + 16)
        + (16 * 8 * 9 + 8)
        + (8 * 8 * 9 + 8)
        + (8 * 16 * 25 + 16)
        + (16 * 32 * 81 + 32)
        + 4 * (32 * 4 + 1);
    assert_eq!(trainable(&vs), by_hand);
    assert_eq!(by_hand, 62_420);

    let vs = VarStore::new(Device::Cpu);
    let _ = GrConvNet::new(&vs.root(), 4, 32, 0.1);
    let all = names(&vs);
    for name in [
        "conv1.weight",
        "bn1.running_mean",
        "bn3.running_var",
        "res1.conv1.weight",
        "res5.bn2.bias",
        "conv4.weight",
        "bn5.weight",
        "conv6.bias",
        "width_output.weight",
    ] {
        assert!(all.iter().any(|n| n == name), "{name} missing from {all:?}");
    }
    // grconvnet3 at width 32 on RGB-D: convolutions (weights + biases) and batch norms (scale +
    // shift), conv4-6 transposed.
    let conv = |i: i64, o: i64, k: i64| i * o * k * k + o;
    let bn = |c: i64| 2 * c;
    let residual = 2 * conv(128, 128, 3) + 2 * bn(128);
    let by_hand = conv(4, 32, 9)
        + bn(32)
        + conv(32, 64, 4)
        + bn(64)
        + conv(64, 128, 4)
        + bn(128)
        + 5 * residual
        + conv(128, 64, 4)
        + bn(64)
        + conv(64, 32, 4)
        + bn(32)
        + conv(32, 32, 9)
        + 4 * conv(32, 1, 2);
    assert_eq!(trainable(&vs), by_hand);
    assert_eq!(by_hand, 1_900_900);
    // The maps come out the input's size.
    assert_eq!(Ggcnn::output_px(300), 300);
    assert_eq!(GrConvNet::output_px(224), 224);
}

/// Side of the eight overfitting samples (and of the networks' input: the crop is the image).
const SIDE: u32 = 96;

/// Eight training samples: a 96 x 96 table at 0.7 m with one box, 48 x 24 px and 0.1 m high, at
/// a different place in each, upright or lying; its one positive grasps it across its short
/// side (opening 30 px, plate 36 px). Their inputs, target maps and positives.
fn eight_samples(config: &ModelConfig) -> (Vec<Vec<f32>>, Vec<Vec<f32>>, Vec<Grasp5>) {
    let (mut planes, mut targets, mut positives) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..8u32 {
        let (cx, cy) = (30 + 5 * k, 62 - 4 * k);
        let upright = k % 2 == 0;
        let (hw, hh) = if upright { (12, 24) } else { (24, 12) };
        let mut rgb = image::RgbImage::from_pixel(SIDE, SIDE, image::Rgb([150, 150, 140]));
        let mut depth = vec![0.7f32; (SIDE * SIDE) as usize];
        for y in cy - hh..cy + hh {
            for x in cx - hw..cx + hw {
                rgb.put_pixel(x, y, image::Rgb([200, 40, 30]));
                depth[(y * SIDE + x) as usize] = 0.6;
            }
        }
        let depth = simgrasp::DepthImage::from_vec(SIDE, SIDE, depth).unwrap();
        let angle = if upright {
            0.0
        } else {
            std::f64::consts::FRAC_PI_2
        };
        let g = Grasp5::new(f64::from(cx) - 0.5, f64::from(cy) - 0.5, angle, 30.0, 36.0);
        let frame = CropFrame::centred(SIDE, SIDE, config);
        planes.push(reference_planes(
            &rgb,
            &depth,
            &frame,
            config.modality,
            config.depth_reference,
        ));
        let s = config.input_px as usize;
        targets.push(target_maps(&[frame.grasp_to_input(&g)], s, s).to_planes());
        positives.push(g);
    }
    (planes, targets, positives)
}

fn batch(planes: &[Vec<f32>], channels: i64, s: i64) -> Tensor {
    let flat: Vec<f32> = planes.iter().flatten().copied().collect();
    Tensor::from_slice(&flat).view([planes.len() as i64, channels, s, s])
}

fn maps_of(output: &Tensor) -> Vec<GraspMaps> {
    let size = output.size();
    let (h, w) = (size[2] as usize, size[3] as usize);
    let values = Vec::<f32>::try_from(output.to_kind(Kind::Float).reshape([-1])).unwrap();
    values
        .chunks(4 * h * w)
        .map(|c| GraspMaps::from_planes(c, w, h).unwrap())
        .collect()
}

/// Trains `config`'s network on the eight samples with Adam; checks the loss falls by `factor`,
/// the trained network finds a labelled grasp on most training crops, and every input (random,
/// real, NaN-holed depth) decodes to finite, valid rectangles.
fn overfits(mut config: ModelConfig, steps: usize, lr: f64) {
    simgrasp::util::torch::init();
    tch::manual_seed(3);
    config.input_px = SIDE;
    config.crop_fraction = 1.0;
    let (planes, targets, positives) = eight_samples(&config);
    let (c, s) = (
        config.modality.channels() as i64,
        i64::from(config.input_px),
    );
    let x = batch(&planes, c, s);
    let y = batch(&targets, 4, s);
    let vs = VarStore::new(Device::Cpu);
    let net = Network::new(&vs.root(), config);
    let named = vs
        .trainable_variables()
        .into_iter()
        .enumerate()
        .map(|(i, t)| (format!("{i:04}"), t))
        .collect();
    let mut adam = Adam::new(named, lr);
    let mut losses = Vec::new();
    for _ in 0..steps {
        let loss = net.forward_t(&x, true).mse_loss(&y, Reduction::Mean);
        adam.zero_grad();
        loss.backward();
        adam.step();
        losses.push(loss.double_value(&[]));
    }
    // The loss of maps that are 0 everywhere: what a network that learnt nothing but the
    // background reaches. The trained one must beat it by a large factor.
    let background = y.square().mean(Kind::Float).double_value(&[]);
    let last = losses[steps - 1];
    assert!(
        last < background / 10.0 && last < losses[0] / 10.0,
        "{}: loss {} -> {last}, all-zero maps {background}",
        config.label(),
        losses[0]
    );
    // What it learnt: the best peak of each sample is its positive.
    let frame = CropFrame::centred(SIDE, SIDE, &config);
    let output = tch::no_grad(|| net.forward_t(&x, false));
    let mut hits = 0;
    for (maps, positive) in maps_of(&output).iter().zip(&positives) {
        let top = decode_maps(maps, &DecodeConfig::default(), 1);
        if let Some(g) = top.first() {
            let g = frame.grasp_to_image(&g.grasp);
            hits += usize::from(is_hit(&g, std::slice::from_ref(positive)));
        }
    }
    assert!(hits >= 7, "{}: {hits} of 8 samples hit", config.label());
    // Random, real and NaN-holed inputs all decode to finite, valid rectangles.
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    let rgbd = Dataset::load_rgbd(&dataset.entries()[0]).unwrap();
    let mut holed = rgbd.depth.clone();
    for (i, d) in holed.as_mut_slice().iter_mut().enumerate() {
        if i % 3 == 0 {
            *d = f32::NAN;
        }
    }
    let real = CropFrame::centred(rgbd.width(), rgbd.height(), &config);
    let inputs = [
        Tensor::rand([1, c, s, s], (Kind::Float, Device::Cpu)) * 2.0 - 1.0,
        batch(
            &[reference_planes(
                &rgbd.rgb,
                &rgbd.depth,
                &real,
                config.modality,
                config.depth_reference,
            )],
            c,
            s,
        ),
        batch(
            &[reference_planes(
                &rgbd.rgb,
                &holed,
                &real,
                config.modality,
                config.depth_reference,
            )],
            c,
            s,
        ),
    ];
    for input in &inputs {
        let out = tch::no_grad(|| net.forward_t(input, false));
        assert_eq!(out.size(), vec![1, 4, s, s]);
        for g in decode_maps(&maps_of(&out)[0], &DecodeConfig::default(), 10) {
            let g = real.grasp_to_image(&g.grasp);
            assert!(g.is_valid(), "{g:?}");
            let values = [g.x_px, g.y_px, g.angle_rad, g.opening_px, g.plate_px];
            assert!(values.iter().all(|v| v.is_finite()), "{g:?}");
        }
    }
}

#[test]
fn ggcnn_overfits_eight_samples() {
    // At 96 px (a multiple of 12) instead of 300: the layers are the same.
    overfits(ModelConfig::new(Arch::Ggcnn, Backbone::Tiny), 100, 1e-2);
}

#[test]
fn grconvnet_overfits_eight_samples() {
    let mut config = ModelConfig::new(Arch::Grconvnet, Backbone::Tiny);
    config.channel_width = 8;
    config.dropout = 0.0;
    overfits(config, 200, 3e-3);
}

/// Maps of `w` x `h` with Gaussian quality bumps (x, y, height, angle, opening): each bump's
/// angle and opening fill the pixels nearest it.
fn bumps(w: usize, h: usize, peaks: &[(usize, usize, f32, f64, f64)]) -> GraspMaps {
    let mut maps = GraspMaps::zeros(w, h);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let d2 = |p: &(usize, usize, f32, f64, f64)| {
                (x as f64 - p.0 as f64).powi(2) + (y as f64 - p.1 as f64).powi(2)
            };
            let nearest = peaks.iter().min_by(|a, b| d2(a).total_cmp(&d2(b))).unwrap();
            maps.quality[i] = peaks
                .iter()
                .map(|p| p.2 * (-d2(p) / (2.0 * 4.0 * 4.0)).exp() as f32)
                .fold(0.0, f32::max);
            maps.cos2[i] = (2.0 * nearest.3).cos() as f32;
            maps.sin2[i] = (2.0 * nearest.3).sin() as f32;
            maps.width[i] = (nearest.4 / simgrasp::predict::learned::maps::WIDTH_SCALE_PX) as f32;
        }
    }
    maps
}

#[test]
fn decoding_gives_the_peaks_in_order_with_their_angle_and_width() {
    let (a, b) = (30f64.to_radians(), -60f64.to_radians());
    let maps = bumps(200, 150, &[(130, 90, 0.6, b, 75.0), (60, 50, 0.9, a, 45.0)]);
    let grasps = decode_maps(&maps, &DecodeConfig::default(), 5);
    assert_eq!(grasps.len(), 2, "{grasps:?}");
    let (g0, g1) = (grasps[0].grasp, grasps[1].grasp);
    assert_eq!((g0.x_px, g0.y_px), (60.0, 50.0));
    assert_eq!((g1.x_px, g1.y_px), (130.0, 90.0));
    assert!(grasps[0].quality > grasps[1].quality);
    assert!(angle_difference_rad(g0.angle_rad, a) < 1e-4, "{g0:?}");
    assert!(angle_difference_rad(g1.angle_rad, b) < 1e-4, "{g1:?}");
    assert!((g0.opening_px - 45.0).abs() < 1e-3 && (g0.plate_px - 22.5).abs() < 1e-3);
    assert!((g1.opening_px - 75.0).abs() < 1e-3 && (g1.plate_px - 37.5).abs() < 1e-3);
    // Only the better one when one is asked for.
    assert_eq!(decode_maps(&maps, &DecodeConfig::default(), 1).len(), 1);
}

#[test]
fn the_conditional_reading_recovers_the_opening_from_blurred_maps() {
    // A ball's labels: twelve rectangles through one centre, opening 60 px, at every 15 degrees.
    // Their targets blurred (sigma 10 px, a network that cannot draw the labels' small patch sharply) are what
    // a squared loss drives a network to: the width map is the quality map times 60 / 150.
    let labels: Vec<Grasp5> = (0..12)
        .map(|k| Grasp5::new(100.0, 80.0, f64::from(k * 15).to_radians(), 60.0, 30.0))
        .collect();
    let t = target_maps(&labels, 200, 160);
    let blur = |m: &[f32]| gaussian(m, 200, 160, 10.0);
    let maps = GraspMaps {
        quality: blur(&t.quality),
        cos2: blur(&t.cos2),
        sin2: blur(&t.sin2),
        width: blur(&t.width),
        ..t
    };
    let top = |reading| decode_maps(&maps, &DecodeConfig::reading(reading), 1)[0].grasp;
    let conditional = top(WidthReading::Conditional);
    assert_eq!((conditional.x_px, conditional.y_px), (100.0, 80.0));
    assert!(
        (conditional.opening_px - 60.0).abs() < 1e-3,
        "{conditional:?}"
    );
    assert!(
        (conditional.plate_px - 30.0).abs() < 1e-3,
        "{conditional:?}"
    );
    // The reference reading: 60 px scaled by the quality there, filtered as the width is (1 px).
    let quality_at_peak = f64::from(gaussian(&maps.quality, 200, 160, 1.0)[80 * 200 + 100]);
    let reference = top(WidthReading::Reference);
    assert!(
        quality_at_peak < 0.95,
        "the blur must matter: {quality_at_peak}"
    );
    assert!(
        (reference.opening_px - 60.0 * quality_at_peak).abs() < 1e-3,
        "{reference:?} against {}",
        60.0 * quality_at_peak
    );
    // DecodeConfig's default is the reference post-processing.
    assert_eq!(
        DecodeConfig::default().width_reading,
        WidthReading::Reference
    );
}

#[test]
fn the_angle_wraps_across_ninety_degrees() {
    // Around the peak the angle alternates between +88 and -88 degrees pixel by pixel: the same
    // grasp direction, 4 degrees apart across the wrap. Averaging the angles would give 0; the
    // filtered cos 2θ and sin 2θ give ±90.
    let mut maps = bumps(100, 100, &[(50, 50, 0.9, 0.0, 60.0)]);
    for y in 0..100 {
        for x in 0..100 {
            let angle = if (x + y) % 2 == 0 { 88f64 } else { -88f64 }.to_radians();
            maps.cos2[y * 100 + x] = (2.0 * angle).cos() as f32;
            maps.sin2[y * 100 + x] = (2.0 * angle).sin() as f32;
        }
    }
    let g = decode_maps(&maps, &DecodeConfig::default(), 1)[0].grasp;
    assert!(
        angle_difference_rad(g.angle_rad, 90f64.to_radians()) < 1f64.to_radians(),
        "{g:?}"
    );
}

fn simgrasp_cmd() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_simgrasp"));
    c.env("RUST_LOG", "warn");
    c
}

fn committed_map_module() -> std::path::PathBuf {
    // Made by `cargo run --release --example make_map_torchscript`.
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/models/raised_maps_ggcnn.pt")
}

/// Where the committed module's quality peaks on an image, computed here from its definition:
/// the centroid of the 300 px centre crop's pixels at least 1 cm nearer than the crop's mean.
fn raised_centroid(rgbd: &simgrasp::Rgbd) -> (f64, f64) {
    let frame = centre_crop(rgbd.width(), rgbd.height(), 300);
    let planes = reference_planes(
        &rgbd.rgb,
        &rgbd.depth,
        &frame,
        Modality::Depth,
        DepthReference::Mean,
    );
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for (i, d) in planes.iter().enumerate() {
        if *d < -0.01 {
            sx += (i % 300) as f64;
            sy += (i / 300) as f64;
            n += 1.0;
        }
    }
    frame.to_image(sx / n, sy / n)
}

#[test]
fn the_committed_map_module_runs_through_eval_trial_and_batch() {
    let dir = tempfile::tempdir().unwrap();
    let model = committed_map_module();
    // cornell-eval: every image's top rectangle at the raised pixels' centroid, angle 0, 60 px.
    let json = dir.path().join("eval.json");
    let out = simgrasp_cmd()
        .args(["cornell-eval", "--dataset"])
        .arg(bundled_samples())
        .arg("--model")
        .arg(&model)
        .args(["--input-preset", "ggcnn", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(
        report["predictor"],
        "torchscript[ggcnn]:raised_maps_ggcnn.pt"
    );
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    for image in report["images"].as_array().unwrap() {
        let entry = dataset
            .entries()
            .iter()
            .find(|e| e.name == image["id"].as_str().unwrap())
            .unwrap();
        let (cx, cy) = raised_centroid(&Dataset::load_rgbd(entry).unwrap());
        let top = &image["top"];
        let (x, y) = (top["x_px"].as_f64().unwrap(), top["y_px"].as_f64().unwrap());
        assert!(
            (x - cx).hypot(y - cy) < 3.0,
            "{} at ({x}, {y}), centroid ({cx}, {cy})",
            image["id"]
        );
        assert!(top["angle_rad"].as_f64().unwrap().abs() < 1e-6);
        assert!((top["opening_px"].as_f64().unwrap() - 60.0).abs() < 1e-3);
        assert!((top["plate_px"].as_f64().unwrap() - 30.0).abs() < 1e-3);
    }
    // trial on the box: the rectangle tried is the box top's centroid, and it lifts the box.
    let scene = simgrasp::scene::load_scene(&scenes_dir().join("box.ron")).unwrap();
    let rgbd = simgrasp::sim::capture::render_settled(&scene).unwrap();
    let (cx, cy) = raised_centroid(&rgbd);
    let trial_json = dir.path().join("trial.json");
    let out = simgrasp_cmd()
        .args(["trial", "--scene"])
        .arg(scenes_dir().join("box.ron"))
        .arg("--model")
        .arg(&model)
        .args(["--input-preset", "ggcnn", "--json"])
        .arg(&trial_json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trial: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trial_json).unwrap()).unwrap();
    let tried = &trial["attempts"][0]["rectangle"];
    let (x, y) = (
        tried["x_px"].as_f64().unwrap(),
        tried["y_px"].as_f64().unwrap(),
    );
    assert!(
        (x - cx).hypot(y - cy) < 3.0,
        "tried ({x}, {y}), centroid ({cx}, {cy}): {trial}"
    );
    assert_eq!(trial["lifted"], true);
    // batch: one unperturbed trial per scene, under the predictor's name.
    let results = dir.path().join("batch.jsonl");
    let out = simgrasp_cmd()
        .args(["batch", "--scenes"])
        .arg(scenes_dir())
        .args(["--trials-per-scene", "1", "--perturb", "none", "--model"])
        .arg(&model)
        .args(["--input-preset", "ggcnn", "--results"])
        .arg(&results)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&results).unwrap();
    assert!(
        text.contains("torchscript[ggcnn]:raised_maps_ggcnn.pt"),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("| box | 1 | 100.0%"));
}

#[test]
fn a_map_module_of_the_wrong_shape_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("three_maps.pt");
    simgrasp::util::torch::init();
    let example = Tensor::zeros([1, 1, 300, 300], (Kind::Float, Device::Cpu));
    let mut f = |inputs: &[Tensor]| vec![inputs[0].repeat([1, 3, 1, 1])];
    tch::CModule::create_by_tracing("ThreeMaps", "forward", &[example], &mut f)
        .unwrap()
        .save(&bad)
        .unwrap();
    let out = simgrasp_cmd()
        .args(["trial", "--scene"])
        .arg(scenes_dir().join("box.ron"))
        .arg("--model")
        .arg(&bad)
        .args(["--input-preset", "ggcnn"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("three_maps.pt") && stderr.contains("[1, 3, 300, 300]"),
        "{stderr}"
    );
    // A preset is for TorchScript files: a checkpoint folder records its own input.
    let out = simgrasp_cmd()
        .args(["trial", "--scene"])
        .arg(scenes_dir().join("box.ron"))
        .arg("--model")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/synth-tiny"))
        .args(["--input-preset", "grconvnet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--input-preset"));
}

#[test]
fn a_map_network_trained_where_candidates_were_tried_keeps_the_rule_and_reads_its_width_as_is() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("tried");
    let out = simgrasp_cmd()
        .args(["train", "--dataset"])
        .arg(bundled_samples())
        .args(["--arch", "ggcnn", "--quality-loss", "tried", "--folds", "2"])
        .args(["--epochs", "1", "--finetune-epochs", "1", "--batch", "2"])
        .args(["--device", "cpu", "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("checkpoint.json")).unwrap())
            .unwrap();
    assert_eq!(meta["model"]["quality_loss"], "tried");
    // The width counts where grasps lifted, so the map is the opening and is read as it is.
    assert_eq!(meta["model"]["width_loss"], "grasps");
    let _turn = crate::model::rng_turn();
    let predictor = simgrasp::predict::learned::NetPredictor::load(
        &out_dir,
        simgrasp::util::torch::DeviceRequest::Cpu,
        false,
    )
    .unwrap();
    use simgrasp::predict::Predictor;
    assert!(
        predictor.fingerprint().ends_with(":width-reference:fp32"),
        "{}",
        predictor.fingerprint()
    );
}

#[test]
fn train_makes_map_checkpoints_that_predict() {
    let dir = tempfile::tempdir().unwrap();
    // GR-ConvNet also trains its width where grasps are only, so it is read as it is.
    for (arch, extra, width_loss, reading) in [
        ("ggcnn", vec![], "everywhere", "conditional"),
        (
            "grconvnet",
            vec!["--channel-width", "8", "--width-loss", "grasps"],
            "grasps",
            "reference",
        ),
    ] {
        let out_dir = dir.path().join(arch);
        let out = simgrasp_cmd()
            .args(["train", "--dataset"])
            .arg(bundled_samples())
            .args([
                "--arch",
                arch,
                "--folds",
                "2",
                "--epochs",
                "2",
                "--finetune-epochs",
                "1",
            ])
            .args(["--batch", "2", "--device", "cpu", "--out"])
            .arg(&out_dir)
            .args(&extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let meta: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out_dir.join("checkpoint.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(meta["model"]["arch"], arch);
        assert_eq!(meta["training"]["optimizer"], "adam");
        assert_eq!(meta["state"]["history"].as_array().unwrap().len(), 3);
        assert_eq!(meta["model"]["width_loss"], width_loss);
        // (Loading builds a network from libtorch's global generator before restoring the
        // weights: in turn with the tests that seed it, tests/it/model.rs.)
        let load = |dir: &Path| {
            let _turn = crate::model::rng_turn();
            simgrasp::predict::learned::NetPredictor::load(
                dir,
                simgrasp::util::torch::DeviceRequest::Cpu,
                false,
            )
            .unwrap()
        };
        let predictor = load(&out_dir);
        use simgrasp::predict::Predictor;
        assert!(
            predictor
                .fingerprint()
                .ends_with(&format!(":width-{reading}:fp32")),
            "{}",
            predictor.fingerprint()
        );
        let rgbd =
            Dataset::load_rgbd(&Dataset::open(&bundled_samples()).unwrap().entries()[0]).unwrap();
        // Three epochs on four images leave the quality map under the 0.2 a peak must exceed
        // everywhere (read here from the network's own maps; the Gaussian a peak is found on is
        // a weighted mean, never above the largest value): no rectangle.
        let (maps, _) = predictor.maps(&rgbd).unwrap().unwrap();
        let q_max = maps.quality.iter().fold(f32::MIN, |a, &b| a.max(b));
        assert!(q_max <= 0.2, "{arch}: quality {q_max}");
        let none = predictor.predict(&rgbd).unwrap();
        assert!(none.is_empty(), "{arch}: {none:?}");
        // The same checkpoint with its quality head set to 1 everywhere (weights 0, bias 1):
        // every pixel is a peak of equal height, so the peaks are taken in raster order at
        // least 21 px apart (more than the default 20) and 20 px from the border: (20, 20),
        // (41, 20), ... across the first row while they fit, then (20, 41)..., the first 10
        // (MAP_GRASPS). The maps cover the centre crop: GG-CNN 300 px of the 480 rows unresized
        // (input pixel u is image column 170 + u), GR-ConvNet 320 px resized to 224 (image
        // column 319.5 + (u - 111.5) x 320 / 224).
        let flat = out_dir.with_extension("flat");
        std::fs::create_dir(&flat).unwrap();
        let tensors: Vec<(String, Tensor)> =
            Tensor::read_safetensors(out_dir.join("checkpoint.safetensors"))
                .unwrap()
                .into_iter()
                .map(|(name, t)| match name.as_str() {
                    "model.pos_output.weight" => (name, t.zeros_like()),
                    "model.pos_output.bias" => (name, t.ones_like()),
                    _ => (name, t),
                })
                .collect();
        Tensor::write_safetensors(&tensors, flat.join("checkpoint.safetensors")).unwrap();
        std::fs::copy(
            out_dir.join("checkpoint.json"),
            flat.join("checkpoint.json"),
        )
        .unwrap();
        let flat_predictor = load(&flat);
        let (side, input, crop) = if arch == "ggcnn" {
            (300usize, 300.0, 300.0)
        } else {
            (224, 224.0, 320.0)
        };
        let mut expected = Vec::new();
        'rows: for v in (20..side - 20).step_by(21) {
            for u in (20..side - 20).step_by(21) {
                if expected.len() == simgrasp::predict::learned::MAP_GRASPS {
                    break 'rows;
                }
                let image = |p: usize, centre: f64| {
                    centre + (p as f64 - (input - 1.0) / 2.0) * crop / input
                };
                expected.push((image(u, 319.5), image(v, 239.5)));
            }
        }
        assert_eq!(expected.len(), 10);
        let got = flat_predictor.predict(&rgbd).unwrap();
        let centres: Vec<(f64, f64)> = got.iter().map(|g| (g.x_px, g.y_px)).collect();
        assert_eq!(centres.len(), 10, "{arch}: {centres:?}");
        for (g, e) in centres.iter().zip(&expected) {
            assert!(
                (g.0 - e.0).abs() < 1e-9 && (g.1 - e.1).abs() < 1e-9,
                "{arch}: {centres:?} vs {expected:?}"
            );
        }
        for g in &got {
            assert!(g.is_valid(), "{g:?}");
        }
    }
    // Rules that do not apply to map networks are refused, naming the flag.
    let out = simgrasp_cmd()
        .args(["train", "--dataset"])
        .arg(bundled_samples())
        .args([
            "--arch",
            "ggcnn",
            "--positive",
            "nearest",
            "--folds",
            "2",
            "--out",
        ])
        .arg(dir.path().join("nearest"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("positive"));
}

#[test]
fn a_state_dict_with_the_reference_names_imports_unchanged() {
    simgrasp::util::torch::init();
    let dir = tempfile::tempdir().unwrap();
    tch::manual_seed(11);
    let mut config = ModelConfig::new(Arch::Grconvnet, Backbone::Tiny);
    config.channel_width = 8;
    let vs = VarStore::new(Device::Cpu);
    let net = Network::new(&vs.root(), config);
    // What Python's `safetensors.torch.save_file(net.state_dict(), ...)` writes: the plain
    // names, batch norm's counters included.
    let mut entries: Vec<(String, Tensor)> = vs.variables().into_iter().collect();
    entries.push((
        "bn1.num_batches_tracked".into(),
        Tensor::from_slice(&[7i64]),
    ));
    let state = dir.path().join("grconvnet8.safetensors");
    Tensor::write_safetensors(&entries, &state).unwrap();
    let ckpt = dir.path().join("imported");
    let out = simgrasp_cmd()
        .args([
            "model",
            "import",
            "--arch",
            "grconvnet",
            "--channel-width",
            "8",
            "--state-dict",
        ])
        .arg(&state)
        .arg("--out")
        .arg(&ckpt)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let predictor = simgrasp::predict::learned::NetPredictor::load(
        &ckpt,
        simgrasp::util::torch::DeviceRequest::Cpu,
        false,
    )
    .unwrap();
    let x = simgrasp::predict::learned::seeded_inputs(2, 4, 224, 5);
    let direct = tch::no_grad(|| net.forward_t(&x, false)).flatten(1, -1);
    let imported = Tensor::from_slice2(&predictor.raw_outputs(&x).unwrap());
    assert_eq!(imported.size(), direct.size());
    let diff = (imported - direct).abs().max().double_value(&[]);
    assert!(diff < 1e-6, "{diff}");
    // A state dict of another network names the first variable it lacks.
    let partial: Vec<(String, Tensor)> = entries
        .into_iter()
        .filter(|(n, _)| n != "res2.conv1.weight")
        .collect();
    Tensor::write_safetensors(&partial, &state).unwrap();
    let out = simgrasp_cmd()
        .args([
            "model",
            "import",
            "--arch",
            "grconvnet",
            "--channel-width",
            "8",
            "--state-dict",
        ])
        .arg(&state)
        .arg("--out")
        .arg(dir.path().join("partial"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("res2.conv1.weight"));
}

/// `--half` on the CPU runs bfloat16: the committed GG-CNN's four maps on two real depth crops
/// agree with float32's within bfloat16's rounding, and they are not float32's numbers (the
/// network did run in bfloat16). The bound, to first order: seven layers, each rounding its input
/// and its weights to an 8-bit mantissa (up to 2^-9 relative each), 14 x 2^-9 = 2.7% of the maps'
/// scale; 3% of their largest value (measured 2026-12-20: 1.4% with the epoch-7 checkpoint, 2.4%
/// with the epoch-32 one).
#[test]
fn half_precision_on_the_cpu_is_bfloat16_within_its_rounding_of_float32() {
    use simgrasp::predict::Predictor;
    simgrasp::util::torch::init();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/ggcnn-synth");
    let load = |half| {
        simgrasp::predict::learned::NetPredictor::load(
            &model,
            simgrasp::util::torch::DeviceRequest::Cpu,
            half,
        )
        .unwrap()
    };
    let (full, half) = (load(false), load(true));
    assert!(
        full.fingerprint().ends_with(":fp32"),
        "{}",
        full.fingerprint()
    );
    assert!(
        half.fingerprint().ends_with(":bf16"),
        "{}",
        half.fingerprint()
    );
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    let mut planes = Vec::new();
    for entry in &dataset.entries()[..2] {
        let rgbd = Dataset::load_rgbd(entry).unwrap();
        let frame = centre_crop(rgbd.width(), rgbd.height(), 300);
        planes.extend(reference_planes(
            &rgbd.rgb,
            &rgbd.depth,
            &frame,
            Modality::Depth,
            DepthReference::Mean,
        ));
    }
    let x = Tensor::from_slice(&planes).view([2, 1, 300, 300]);
    let a = Tensor::from_slice2(&full.raw_outputs(&x).unwrap());
    let b = Tensor::from_slice2(&half.raw_outputs(&x).unwrap());
    assert_eq!(a.size(), vec![2, 4 * 300 * 300]);
    assert_eq!(a.size(), b.size());
    let largest = a.abs().max().double_value(&[]);
    let diff = (&a - &b).abs();
    let (worst, mean) = (
        diff.max().double_value(&[]),
        diff.mean(Kind::Float).double_value(&[]),
    );
    assert!(worst <= 0.03 * largest, "{worst} of {largest}");
    assert!(mean > 1e-6 * largest, "the same numbers as float32: {mean}");
}

#[test]
fn an_rgbd_ggcnn_started_from_a_depth_one_computes_what_the_depth_one_did() {
    simgrasp::util::torch::init();
    let dir = tempfile::tempdir().unwrap();
    let depth_dir = dir.path().join("depth");
    let mut depth = ModelConfig::new(Arch::Ggcnn, Backbone::Tiny);
    depth.modality = Modality::Depth;
    simgrasp::predict::learned::init_checkpoint(&depth_dir, depth, 3).unwrap();
    let rgbd = ModelConfig {
        modality: Modality::Rgbd,
        ..depth
    };
    tch::manual_seed(4);
    let vs = VarStore::new(Device::Cpu);
    let net = Network::new(&vs.root(), rgbd);
    let record = simgrasp::predict::learned::init_from_checkpoint(&vs, &rgbd, &depth_dir).unwrap();
    assert_eq!(record.widened, ["conv1.weight"]);
    assert_eq!(record.epochs_done, 0);
    // The colour channels of the first layer start at zero, the depth channel as it was.
    let conv1 = vs.variables()["conv1.weight"].shallow_clone();
    assert_eq!(conv1.size(), [32, 4, 9, 9]);
    assert_eq!(conv1.narrow(1, 1, 3).abs().max().double_value(&[]), 0.0);
    // So on any image the RGB-D network's maps are the depth network's maps of its depth plane.
    let x = Tensor::rand([2, 4, 300, 300], (Kind::Float, Device::Cpu));
    let ours = tch::no_grad(|| net.forward_t(&x, false));
    let reference = simgrasp::predict::learned::NetPredictor::load(
        &depth_dir,
        simgrasp::util::torch::DeviceRequest::Cpu,
        false,
    )
    .unwrap();
    let theirs = reference.raw_outputs(&x.narrow(1, 0, 1)).unwrap();
    let ours: Vec<f32> = Vec::<f32>::try_from(ours.flatten(0, -1)).unwrap();
    let theirs: Vec<f32> = theirs.concat();
    assert_eq!(ours.len(), theirs.len());
    let largest = theirs.iter().fold(0f32, |m, v| m.max(v.abs()));
    let worst = ours
        .iter()
        .zip(&theirs)
        .fold(0f32, |m, (a, b)| m.max((a - b).abs()));
    assert!(worst <= 1e-5 * largest.max(1.0), "{worst} of {largest}");

    // Through `train`: a GR-ConvNet cannot start from a GG-CNN (exit 2, naming the flag); a
    // GG-CNN run records its source and keeps the record when it resumes without the flag.
    let train = |out: &Path, arch: &str, epochs: &str, init: bool| {
        let mut c = simgrasp_cmd();
        c.args(["train", "--dataset"])
            .arg(bundled_samples())
            .args(["--arch", arch, "--modality", "rgbd", "--folds", "2"])
            .args(["--epochs", epochs, "--finetune-epochs", "0", "--batch", "2"])
            .args(["--device", "cpu", "--seed", "5", "--out"])
            .arg(out);
        if init {
            c.arg("--init-from").arg(&depth_dir);
        }
        c.output().unwrap()
    };
    let refused = train(&dir.path().join("grc"), "grconvnet", "1", true);
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("init-from") && stderr.contains("ggcnn"),
        "{stderr}"
    );
    let out = dir.path().join("warm");
    for (epochs, init) in [("1", true), ("2", false)] {
        let run = train(&out, "ggcnn", epochs, init);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("checkpoint.json")).unwrap())
                .unwrap();
        let init = &meta["training"]["init_from"];
        assert_eq!(init["checkpoint"], depth_dir.display().to_string());
        assert_eq!(init["widened"], serde_json::json!(["conv1.weight"]));
        assert_eq!(meta["state"]["epochs_done"], epochs.parse::<u64>().unwrap());
    }
}

#[test]
fn predict_draws_the_four_maps_of_a_map_network() {
    let dir = tempfile::tempdir().unwrap();
    let sample = bundled_samples().join("01");
    // `predict` of the first bundled sample with `model`, its maps drawn to `maps`.
    let predict = |model: &Path, extra: &[&str], maps: &Path| {
        simgrasp_cmd()
            .args(["predict", "--model"])
            .arg(model)
            .args(extra)
            .arg("--rgb")
            .arg(sample.join("pcd0100r.png"))
            .arg("--depth")
            .arg(sample.join("pcd0100d.tiff"))
            .arg("--overlay")
            .arg(dir.path().join("overlay.png"))
            .arg("--maps")
            .arg(maps)
            .output()
            .unwrap()
    };
    let figure_path = dir.path().join("maps.png");
    let out = predict(
        &committed_map_module(),
        &["--input-preset", "ggcnn"],
        &figure_path,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let figure = image::open(&figure_path).unwrap().to_rgb8();
    let caption = simgrasp::predict::learned::maps::figure::CAPTION_PX;
    // Four 300 px panels (the ggcnn preset's crop) under their captions.
    assert_eq!(figure.dimensions(), (4 * 300, 300 + caption));
    // The module's opening is 60 px everywhere: 0.4 of the 150 px scale, viridis 0.4 (a fifth of
    // the way from the table's 0.375 entry, (44, 113, 142), to its 0.5 one, (33, 144, 141)).
    for (x, y) in [(900, caption), (1050, caption + 150), (1199, caption + 299)] {
        assert_eq!(figure.get_pixel(x, y).0, [42, 119, 142], "at ({x}, {y})");
    }
    // The quality panel is greenest (viridis' green rises with the value) at the module's peak:
    // the centroid of what stands 1 cm above the crop's mean depth, worked out here.
    let (mut best, mut at) = (0u8, (0u32, 0u32));
    for y in 0..300 {
        for x in 0..300 {
            let g = figure.get_pixel(300 + x, caption + y)[1];
            if g > best {
                (best, at) = (g, (x, y));
            }
        }
    }
    let rgbd = Dataset::load_rgbd(
        Dataset::open(&bundled_samples())
            .unwrap()
            .entries()
            .iter()
            .find(|e| e.name == "pcd0100")
            .unwrap(),
    )
    .unwrap();
    let (cx, cy) = raised_centroid(&rgbd);
    let (u, v) = centre_crop(rgbd.width(), rgbd.height(), 300).to_input(cx, cy);
    assert!(
        (f64::from(at.0) - u).hypot(f64::from(at.1) - v) < 3.0,
        "greenest at {at:?}, centroid ({u}, {v})"
    );
    // A rectangle regressor has no maps: refused, naming the flag.
    let regressor = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/synth-tiny");
    let out = predict(&regressor, &[], &dir.path().join("none.png"));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--maps"));
    assert!(!dir.path().join("none.png").exists());
}
