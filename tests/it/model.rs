//! The tch grasp networks on the CPU: a tiny network really learns, checkpoints round-trip bit for
//! bit and resume where they stopped, torchvision-layout weights load (and bad files are refused),
//! and no input (random, real, NaN or zero depth) gives a NaN or an invalid rectangle.

use crate::common::bundled_samples;
use simgrasp::cornell::{Dataset, SplitKind};
use simgrasp::predict::Predictor;
use simgrasp::predict::learned::{
    Arch, Augment, Backbone, CropFrame, GraspNet, ModelConfig, NetPredictor, ResNet, Sgd,
    TrainConfig, encode, input_planes, load_backbone_weights, load_checkpoint, train,
};
use simgrasp::util::torch::DeviceRequest;
use std::collections::HashMap;
use std::path::Path;
use tch::nn::{ModuleT, VarStore};
use tch::{Device, Kind, Reduction, Tensor};

/// libtorch's random generator is one per process: tests that seed it and then draw from it
/// (initialisation, dropout) take turns, or another test's draws would change theirs.
static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

pub(crate) fn rng_turn() -> std::sync::MutexGuard<'static, ()> {
    TORCH_RNG
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn tiny(arch: Arch) -> ModelConfig {
    ModelConfig::new(arch, Backbone::Tiny)
}

fn stack(planes: &[Vec<f32>], s: i64) -> Tensor {
    let flat: Vec<f32> = planes.iter().flatten().copied().collect();
    Tensor::from_slice(&flat).view([planes.len() as i64, 4, s, s])
}

/// A fresh network of `model`'s shape holding the weights saved in `dir`'s checkpoint, copied in
/// by name (not through the crate's loader).
fn saved_net(dir: &Path, model: ModelConfig) -> (VarStore, GraspNet) {
    let vs = VarStore::new(Device::Cpu);
    let net = GraspNet::new(&vs.root(), model);
    let saved: HashMap<String, Tensor> =
        Tensor::read_safetensors(dir.join("checkpoint.safetensors"))
            .unwrap()
            .into_iter()
            .filter_map(|(n, t)| n.strip_prefix("model.").map(|n| (n.to_string(), t)))
            .collect();
    tch::no_grad(|| {
        for (name, mut var) in vs.variables() {
            var.copy_(&saved[&name]);
        }
    });
    (vs, net)
}

/// A small, quick training run on the four bundled images (two folds).
pub(crate) fn quick_config(out: &Path, epochs: usize, finetune: usize) -> TrainConfig {
    let mut config = TrainConfig::paper(tiny(Arch::Multimodal), out.to_path_buf());
    config.folds = 2;
    config.epochs = epochs;
    config.finetune_epochs = finetune;
    config.batch = 2;
    config.lr = 0.01;
    config.finetune_lr = 0.005;
    config.seed = 7;
    config.device = DeviceRequest::Cpu;
    config
}

fn saved_tensors(dir: &Path) -> HashMap<String, Vec<u8>> {
    Tensor::read_safetensors(dir.join("checkpoint.safetensors"))
        .unwrap()
        .into_iter()
        .filter(|(n, _)| n != "meta")
        .map(|(n, t)| {
            let bytes =
                Vec::<u8>::try_from(&t.contiguous().view([-1]).view_dtype(Kind::Uint8)).unwrap();
            (n, bytes)
        })
        .collect()
}

#[test]
fn a_tiny_network_overfits_eight_samples() {
    simgrasp::util::torch::init();
    let _turn = rng_turn();
    tch::manual_seed(1);
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    // Without dropout, so memorising is possible at all.
    let mut config = tiny(Arch::Multimodal);
    config.dropout = 0.0;
    // Eight samples: each bundled image with two crops, and one of its positives as the target.
    let mut planes = Vec::new();
    let mut targets = Vec::new();
    for entry in dataset.entries() {
        let rgbd = Dataset::load_rgbd(entry).unwrap();
        for (k, angle) in [0.0f64, 0.5].iter().enumerate() {
            let mut frame = CropFrame::centred(rgbd.width(), rgbd.height(), &config);
            frame.angle_rad = *angle;
            planes.push(input_planes(&rgbd.rgb, &rgbd.depth, &frame));
            let target = frame.grasp_to_input(&entry.positives[k % entry.positives.len()]);
            targets.extend(encode(&target, config.encoding, config.input_px));
        }
    }
    assert_eq!(planes.len(), 8);
    let x = stack(&planes, 224);
    let y = Tensor::from_slice(&targets).view([8, config.encoding.outputs()]);
    let vs = VarStore::new(Device::Cpu);
    let net = GraspNet::new(&vs.root(), config);
    let params = vs
        .variables()
        .into_iter()
        .filter(|(_, t)| t.requires_grad())
        .collect();
    let mut sgd = Sgd::new(params, 0.05, 0.9, 1e-6);
    let mut losses = Vec::new();
    for _ in 0..60 {
        let loss = net.forward_t(&x, true).mse_loss(&y, Reduction::Mean);
        sgd.zero_grad();
        loss.backward();
        sgd.step();
        losses.push(loss.double_value(&[]));
    }
    let eval = tch::no_grad(|| net.forward_t(&x, false)).mse_loss(&y, Reduction::Mean);
    let (first, last, eval) = (losses[0], losses[59], eval.double_value(&[]));
    assert!(
        last < first / 10.0,
        "loss fell only from {first} to {last}: {losses:?}"
    );
    // In inference mode too (batch norm's running statistics), if less sharply.
    assert!(
        eval < first / 4.0,
        "inference-mode loss {eval} against {first}"
    );
}

#[test]
fn checkpoints_round_trip_and_a_resumed_run_matches_an_unbroken_one() {
    simgrasp::util::torch::init();
    let _turn = rng_turn();
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let broken = dir.path().join("broken");
    let a = train(&dataset, &quick_config(&whole, 2, 1), &mut |_| {}).unwrap();
    assert_eq!(a.state.epochs_done, 3);
    assert_eq!(a.state.history.len(), 3);
    assert_eq!(a.state.history[2].stage, 2);
    // Stopped after the first epoch, then started again with the full schedule.
    let b1 = train(&dataset, &quick_config(&broken, 1, 0), &mut |_| {}).unwrap();
    assert_eq!(b1.state.epochs_done, 1);
    let mut first_epoch = None;
    let b = train(&dataset, &quick_config(&broken, 2, 1), &mut |e| {
        if let simgrasp::predict::learned::TrainEvent::Started { first_epoch: f, .. } = e {
            first_epoch = Some(f);
        }
    })
    .unwrap();
    assert_eq!(first_epoch, Some(1));
    assert_eq!(b.state.epochs_done, 3);
    for (x, y) in a.state.history.iter().zip(&b.state.history) {
        assert_eq!(x.train_loss.to_bits(), y.train_loss.to_bits());
        assert_eq!(
            x.val_loss.map(f64::to_bits),
            y.val_loss.map(f64::to_bits),
            "{:?} vs {:?}",
            a.state.history,
            b.state.history
        );
    }
    let (ta, tb) = (saved_tensors(&whole), saved_tensors(&broken));
    assert_eq!(ta.len(), tb.len());
    assert!(ta.keys().any(|k| k.starts_with("optim.")));
    for (name, bytes) in &ta {
        assert!(tb[name] == *bytes, "{name} differs after resuming");
    }
    // Round trip: the loaded checkpoint holds exactly the saved variables and the same record.
    let loaded = load_checkpoint(&whole).unwrap();
    assert_eq!(loaded.meta, a);
    let vs = VarStore::new(Device::Cpu);
    let _net = GraspNet::new(&vs.root(), a.model);
    for (name, var) in vs.variables() {
        assert_eq!(loaded.model[&name].size(), var.size(), "{name}");
    }
    // A finished run asked again does nothing more.
    let again = train(&dataset, &quick_config(&whole, 2, 1), &mut |_| {}).unwrap();
    assert_eq!(again.state.history.len(), 3);
    assert_eq!(saved_tensors(&whole), ta);
    // A slimmed checkpoint holds no optimiser state; training it on says that the optimiser
    // starts again.
    let slim = dir.path().join("slim");
    let mut slimmed = quick_config(&slim, 1, 0);
    slimmed.slim = true;
    train(&dataset, &slimmed, &mut |_| {}).unwrap();
    assert!(!saved_tensors(&slim).keys().any(|k| k.starts_with("optim.")));
    let mut notes = Vec::new();
    let on = train(&dataset, &quick_config(&slim, 1, 1), &mut |e| {
        if let simgrasp::predict::learned::TrainEvent::Note(text) = e {
            notes.push(text);
        }
    })
    .unwrap();
    assert_eq!(on.state.epochs_done, 2);
    assert!(
        notes.iter().any(|n| n.contains("holds no optimiser state")),
        "{notes:?}"
    );
    // Another network in the same folder is refused, naming the difference.
    let mut other = quick_config(&whole, 2, 1);
    other.model.backbone = Backbone::Resnet18;
    let err = train(&dataset, &other, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("another run"), "{err}");
}

#[test]
fn torchvision_layout_weights_load_and_bad_files_are_refused() {
    simgrasp::util::torch::init();
    let _turn = rng_turn();
    tch::manual_seed(3);
    let dir = tempfile::tempdir().unwrap();
    // A file as torchvision's resnet18().state_dict() would be: backbone keys at the top level,
    // plus the classifier and the batch-norm counters.
    let source = VarStore::new(Device::Cpu);
    let _ = ResNet::new(source.root(), Backbone::Resnet18);
    let mut tensors: Vec<(String, Tensor)> = source.variables().into_iter().collect();
    assert!(
        tensors
            .iter()
            .any(|(n, _)| n == "layer2.0.downsample.1.running_var")
    );
    tensors.push((
        "fc.weight".into(),
        Tensor::zeros([1000, 512], (Kind::Float, Device::Cpu)),
    ));
    tensors.push((
        "fc.bias".into(),
        Tensor::zeros([1000], (Kind::Float, Device::Cpu)),
    ));
    tensors.push(("bn1.num_batches_tracked".into(), Tensor::from(7i64)));
    let good = dir.path().join("resnet18.safetensors");
    Tensor::write_safetensors(&tensors, &good).unwrap();

    let vs = VarStore::new(Device::Cpu);
    let _net = GraspNet::new(
        &vs.root(),
        ModelConfig::new(Arch::Multimodal, Backbone::Resnet18),
    );
    let loaded = load_backbone_weights(&vs, Arch::Multimodal, &good).unwrap();
    assert_eq!(loaded.ignored, 3);
    let vars = vs.variables();
    let original = &source.variables()["layer3.1.conv2.weight"];
    for stream in ["rgb", "depth"] {
        let copied = &vars[&format!("{stream}.layer3.1.conv2.weight")];
        assert!(copied.equal(original), "{stream} not loaded");
    }

    let without: Vec<_> = tensors
        .iter()
        .filter(|(n, _)| n != "layer4.1.bn2.running_mean")
        .map(|(n, t)| (n.clone(), t.shallow_clone()))
        .collect();
    let missing = dir.path().join("missing.safetensors");
    Tensor::write_safetensors(&without, &missing).unwrap();
    let err = load_backbone_weights(&vs, Arch::Multimodal, &missing)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("missing.safetensors") && err.contains("layer4.1.bn2.running_mean"),
        "{err}"
    );

    let misshapen: Vec<_> = tensors
        .iter()
        .map(|(n, t)| {
            let t = if n == "conv1.weight" {
                Tensor::zeros([64, 3, 3, 3], (Kind::Float, Device::Cpu))
            } else {
                t.shallow_clone()
            };
            (n.clone(), t)
        })
        .collect();
    let bad = dir.path().join("misshapen.safetensors");
    Tensor::write_safetensors(&misshapen, &bad).unwrap();
    let err = load_backbone_weights(&vs, Arch::Multimodal, &bad)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("conv1.weight is [64, 3, 3, 3], expected [64, 3, 7, 7]"),
        "{err}"
    );
    // The wrong backbone's weights are refused too.
    let tiny_vs = VarStore::new(Device::Cpu);
    let _ = GraspNet::new(&tiny_vs.root(), tiny(Arch::UnimodalRgb));
    assert!(load_backbone_weights(&tiny_vs, Arch::UnimodalRgb, &good).is_err());
}

#[test]
fn every_input_decodes_to_valid_rectangles_and_depth_gaps_give_no_nan() {
    simgrasp::util::torch::init();
    let _turn = rng_turn();
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("ckpt");
    train(&dataset, &quick_config(&ckpt, 1, 0), &mut |_| {}).unwrap();
    let predictor = NetPredictor::load(&ckpt, DeviceRequest::Cpu, false).unwrap();
    assert!(predictor.name().starts_with("multimodal-tiny"));
    // Real images.
    let mut images: Vec<simgrasp::perception::rgbd::Rgbd> = dataset
        .entries()
        .iter()
        .map(|e| Dataset::load_rgbd(e).unwrap())
        .collect();
    // Random colour with random, NaN, zero and constant depth.
    let mut rng = simgrasp::util::rng::SplitMix64::new(5);
    for depth_case in 0..4 {
        let (w, h) = (320u32, 240u32);
        let rgb = image::RgbImage::from_fn(w, h, |_, _| {
            image::Rgb([
                rng.below(256) as u8,
                rng.below(256) as u8,
                rng.below(256) as u8,
            ])
        });
        let depth: Vec<f32> = (0..w * h)
            .map(|_| match depth_case {
                0 => 0.3 + rng.unit_f64() as f32,
                1 => f32::NAN,
                2 => 0.0,
                _ => 0.7,
            })
            .collect();
        images.push(simgrasp::perception::rgbd::Rgbd {
            rgb,
            depth: simgrasp::DepthImage::from_vec(w, h, depth).unwrap(),
            depth_kind: simgrasp::perception::rgbd::DepthKind::CameraZ,
            camera: None,
        });
    }
    let batched = predictor.predict_batch(&images).unwrap();
    for (rgbd, grasps) in images.iter().zip(&batched) {
        assert_eq!(grasps.len(), 1);
        let g = grasps[0];
        assert!(g.is_valid(), "{g:?}");
        assert!(g.x_px.is_finite() && g.y_px.is_finite() && g.angle_rad.is_finite());
        // One at a time gives the same rectangle as in a batch.
        let single = predictor.predict(rgbd).unwrap()[0];
        assert!(
            (single.x_px - g.x_px).abs() < 1e-3 && (single.angle_rad - g.angle_rad).abs() < 1e-4
        );
    }
    // The features themselves stay finite for NaN and zero depth, in every architecture.
    for arch in [Arch::Multimodal, Arch::UnimodalRgd, Arch::Graspability] {
        let config = tiny(arch);
        let vs = VarStore::new(Device::Cpu);
        let net = GraspNet::new(&vs.root(), config);
        let planes: Vec<Vec<f32>> = images[images.len() - 3..]
            .iter()
            .map(|r| {
                input_planes(
                    &r.rgb,
                    &r.depth,
                    &CropFrame::centred(r.width(), r.height(), &config),
                )
            })
            .collect();
        let features = tch::no_grad(|| net.features_t(&stack(&planes, 224), false));
        assert!(
            bool::try_from(features.isfinite().all()).unwrap(),
            "{arch:?}"
        );
        let out = tch::no_grad(|| net.forward_t(&stack(&planes, 224), false));
        assert_eq!(out.size(), vec![3, config.outputs()]);
    }
}

#[test]
fn graspability_and_unimodal_networks_train_and_validate() {
    simgrasp::util::torch::init();
    let _turn = rng_turn();
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for arch in [Arch::Graspability, Arch::UnimodalRgb] {
        let mut config = quick_config(&dir.path().join(arch.as_str()), 1, 0);
        config.model = tiny(arch);
        config.split = SplitKind::Object;
        config.augment = Augment {
            rotation_deg: 10.0,
            shift: 0.0,
        };
        let meta = train(&dataset, &config, &mut |_| {}).unwrap();
        let accuracy = meta.state.history[0].val_accuracy.unwrap();
        // The held-out fold, dealt again from the dataset: the accuracy is a count over it.
        let folds = dataset
            .folds(config.split, config.folds, config.seed)
            .unwrap();
        let held_out: Vec<_> = folds
            .members(config.fold)
            .into_iter()
            .map(|i| &dataset.entries()[i])
            .collect();
        // Object-wise with no z.txt: contiguous blocks of the sorted ids, fold 0 the first two.
        let names: Vec<&str> = held_out.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["pcd0100", "pcd0132"]);
        if arch == Arch::Graspability {
            // One case per labelled rectangle of the held-out images, classified by the saved
            // weights copied into a fresh network: right when the graspable logit wins on a
            // positive or loses on a negative.
            let (_vs, net) = saved_net(&dir.path().join(arch.as_str()), config.model);
            let (mut right, mut cases) = (0usize, 0usize);
            for e in &held_out {
                let rgbd = Dataset::load_rgbd(e).unwrap();
                for (rects, good) in [(&e.positives, true), (&e.negatives, false)] {
                    for r in rects {
                        let frame = CropFrame::around(r, &config.model);
                        let x = stack(
                            &[input_planes(&rgbd.rgb, &rgbd.depth, &frame)],
                            config.model.input_px as i64,
                        );
                        let out = tch::no_grad(|| net.forward_t(&x, false));
                        let logits = Vec::<f32>::try_from(out.view([-1])).unwrap();
                        right += usize::from((logits[1] > logits[0]) == good);
                        cases += 1;
                    }
                }
            }
            // The cases counted by hand from the label files (4 lines a rectangle):
            // pcd0100cpos 16 lines and cneg 12, pcd0132cpos 12 and cneg 12: 4 + 3 + 3 + 3 = 13.
            assert_eq!(cases, 13);
            assert_eq!(accuracy, right as f64 / 13.0);
        } else {
            // The saved network, loaded as a predictor and scored with the rectangle metric as
            // tests/it/common.rs computes it, not with `grasp::is_hit`.
            let predictor =
                NetPredictor::load(&dir.path().join(arch.as_str()), DeviceRequest::Cpu, false)
                    .unwrap();
            let hits = held_out
                .iter()
                .filter(|e| {
                    let rgbd = Dataset::load_rgbd(e).unwrap();
                    predictor
                        .predict(&rgbd)
                        .unwrap()
                        .first()
                        .is_some_and(|g| crate::common::independent_hit(g, &e.positives))
                })
                .count();
            assert_eq!(accuracy, hits as f64 / 2.0);
        }
    }
    let err = NetPredictor::load(&dir.path().join("graspability"), DeviceRequest::Cpu, false)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("graspability"), "{err}");
}

#[test]
fn a_checkpoint_written_before_the_wall_s_rename_still_loads() {
    // models/synth-tiny was written when the epoch's wall time was called `seconds`.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/synth-tiny");
    let raw: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("checkpoint.json")).unwrap())
            .unwrap();
    let written: Vec<f64> = raw["state"]["history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["seconds"].as_f64().unwrap())
        .collect();
    assert!(!written.is_empty());
    let loaded = load_checkpoint(&dir).unwrap();
    let read: Vec<f64> = loaded.meta.state.history.iter().map(|e| e.wall_s).collect();
    assert_eq!(read, written);
}

/// models/synth-tiny with its `meta` record's model settings edited by `edit`, in a new folder.
fn tampered_checkpoint(edit: impl Fn(&mut serde_json::Value)) -> tempfile::TempDir {
    let source =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/synth-tiny/checkpoint.safetensors");
    let tensors = Tensor::read_safetensors(&source).unwrap();
    let edited: Vec<(String, Tensor)> = tensors
        .into_iter()
        .map(|(name, t)| {
            if name != "meta" {
                return (name, t);
            }
            let bytes = Vec::<u8>::try_from(&t).unwrap();
            let mut meta: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            edit(&mut meta);
            (name, Tensor::from_slice(meta.to_string().as_bytes()))
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    Tensor::write_safetensors(&edited, dir.path().join("checkpoint.safetensors")).unwrap();
    dir
}

#[test]
fn checkpoint_settings_out_of_range_are_refused_naming_the_field() {
    // Unedited, the copy loads: only the edit makes it fail.
    assert!(load_checkpoint(tampered_checkpoint(|_| {}).path()).is_ok());
    for (field, value, want) in [
        (
            "input_px",
            serde_json::json!(0),
            "model.input_px must be a whole number in [32, 2048], found 0",
        ),
        (
            "crop_fraction",
            serde_json::json!(0.0),
            "model.crop_fraction must be a number in (0, 1], found 0",
        ),
        (
            "dropout",
            serde_json::json!(1.0),
            "model.dropout must be a number in [0, 1), found 1",
        ),
    ] {
        let dir = tampered_checkpoint(|m| m["model"][field] = value.clone());
        let Err(err) = load_checkpoint(dir.path()) else {
            panic!("{field} = {value} was accepted");
        };
        assert!(err.is_user_input());
        let err = err.to_string();
        assert!(
            err.contains("checkpoint.safetensors") && err.contains(want),
            "{err}"
        );
    }
}

#[test]
fn seeded_checkpoints_and_probes_give_what_a_direct_forward_pass_gives() {
    let _rng = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let dirs: Vec<tempfile::TempDir> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    let model = ModelConfig::new(Arch::Multimodal, Backbone::Tiny);
    for (dir, seed) in dirs.iter().zip([5, 5, 6]) {
        simgrasp::predict::learned::init_checkpoint(dir.path(), model, seed).unwrap();
    }
    let bytes =
        |d: &tempfile::TempDir| std::fs::read(d.path().join("checkpoint.safetensors")).unwrap();
    assert_eq!(bytes(&dirs[0]), bytes(&dirs[1]), "one seed, one checkpoint");
    assert_ne!(
        bytes(&dirs[0]),
        bytes(&dirs[2]),
        "another seed, other weights"
    );
    let report =
        simgrasp::predict::learned::probe(dirs[0].path(), DeviceRequest::Cpu, false, 3, 1, 1, true)
            .unwrap();
    assert_eq!(
        (report.batch, report.outputs.len(), report.outputs[0].len()),
        (3, 3, 5)
    );
    assert_eq!(report.device, "Cpu");
    // The timed passes and then the step are disjoint parts of the call: together they cannot
    // be longer than the call timed here around a second probe (the passes' time is the timed
    // images, batch 3 x 2 repeats, over the images per second), and a step of a real network
    // takes some time. Without the step asked for, none is reported.
    let start = std::time::Instant::now();
    let timed =
        simgrasp::predict::learned::probe(dirs[0].path(), DeviceRequest::Cpu, false, 3, 1, 2, true)
            .unwrap();
    let call_s = start.elapsed().as_secs_f64();
    let step_s = timed.train_step_s.unwrap();
    let passes_s = 3.0 * 2.0 / timed.images_per_s;
    assert!(step_s > 0.0, "{timed:?}");
    assert!(
        step_s + passes_s <= call_s,
        "{step_s} + {passes_s} of {call_s}"
    );
    assert_eq!(timed.outputs, report.outputs, "seeded inputs, one network");
    let untimed = simgrasp::predict::learned::probe(
        dirs[0].path(),
        DeviceRequest::Cpu,
        false,
        3,
        1,
        1,
        false,
    )
    .unwrap();
    assert_eq!(untimed.train_step_s, None);
    // Issue 49, case 12: --batch 100000 allocated 60 GB of inputs and aborted; 1,025 is refused
    // before the checkpoint is read (the limit is 1,024 images).
    let probe = |batch| {
        simgrasp::predict::learned::probe(
            dirs[0].path(),
            DeviceRequest::Cpu,
            false,
            batch,
            1,
            1,
            false,
        )
    };
    let err = probe(1025).unwrap_err();
    assert!(err.is_user_input());
    assert!(
        err.to_string()
            .contains("--batch: 1025 is more than a probe takes (1024)"),
        "{err}"
    );
    // The same numbers from the file's tensors copied into a fresh network by hand.
    let (_vs, net) = saved_net(dirs[0].path(), model);
    let x = simgrasp::predict::learned::seeded_inputs(3, model.input_channels(), model.input_px, 1);
    let direct = tch::no_grad(|| net.forward_t(&x, false));
    let direct: Vec<Vec<f32>> = Vec::<Vec<f32>>::try_from(&direct).unwrap();
    assert_eq!(report.outputs, direct);
}
