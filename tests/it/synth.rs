//! `simgrasp synth`: a tiny physics-labelled set is a Cornell dataset the loader reads back
//! unchanged, its labels are honest (every cpos rectangle re-tried in physics lifts, every cneg
//! does not), and it is the same for a seed whether made in one go, resumed, or on one thread.

use crate::common::{path, scenes_dir, simgrasp};
use simgrasp::cornell::Dataset;
use simgrasp::grasp::{Projection, ProjectionConfig, project};
use simgrasp::gripper::GripperModel;
use simgrasp::runs::synth::{SynthConfig, image_scene, read_manifest, run_synth};
use simgrasp::scene::load_scene_dir;
use simgrasp::sim::Trial;
use simgrasp::sim::capture::render_settled;
use std::collections::BTreeMap;
use std::path::Path;

fn library() -> (Vec<simgrasp::scene::LoadedScene>, Vec<GripperModel>) {
    let library = load_scene_dir(&scenes_dir()).unwrap();
    let grippers = simgrasp::gripper::load_grippers(&library).unwrap();
    (library, grippers)
}

fn config(library: &[simgrasp::scene::LoadedScene], images: usize) -> SynthConfig {
    let names = library.iter().map(|s| s.scene.name.clone()).collect();
    SynthConfig::new(images, 8, 11, names)
}

/// Every file of a set, by path (the manifest too: a finished set keeps it by id).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let key = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(key, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn a_tiny_set_reads_back_and_its_labels_are_honest() {
    let (library, grippers) = library();
    let dir = tempfile::tempdir().unwrap();
    let config = config(&library, 3);
    let projection = ProjectionConfig::default();
    let summary = run_synth(
        &library,
        &grippers,
        dir.path(),
        &config,
        &projection,
        &|| {},
    )
    .unwrap();
    assert_eq!((summary.images, summary.made), (3, 3));
    let dataset = Dataset::open(dir.path()).unwrap();
    assert_eq!(dataset.entries().len(), 3);
    let records = read_manifest(&dir.path().join("synth.jsonl")).unwrap();
    assert_eq!(records.len(), 3);
    for entry in dataset.entries() {
        let record = records.iter().find(|r| r.id == entry.id).unwrap();
        assert_eq!(entry.positives.len(), record.positives);
        assert_eq!(entry.negatives.len(), record.negatives);
        // Rejections are negatives with a reason; the kinds account for every candidate tried.
        assert_eq!(record.rejections.values().sum::<usize>(), record.rejected);
        assert!(record.rejected <= record.negatives);
        let by_kind: usize = record.by_kind.values().map(|k| k.tried).sum();
        let lifted: usize = record.by_kind.values().map(|k| k.lifted).sum();
        assert_eq!((by_kind, lifted), (record.tried, record.positives));
        assert!(
            !entry.positives.is_empty(),
            "{} has no positive",
            entry.name
        );
        assert_eq!(entry.size_px, (640, 480));
        assert!(entry.rgb_path.parent().unwrap().ends_with("01"));
        assert!(
            dir.path()
                .join(format!("01/{}camera.json", entry.name))
                .is_file()
        );
        // The object id is the library scene, so object-wise folds keep a scene together.
        match dataset.objects() {
            simgrasp::cornell::ObjectIds::Mapped { by_image, .. } => {
                assert_eq!(by_image[&entry.id], record.object_id.to_string())
            }
            other => panic!("no object mapping read: {other:?}"),
        }
        // Re-try every label in its scene.
        let (index, scene) =
            image_scene(&library, record.seed, config.randomisation.as_ref()).unwrap();
        assert_eq!(library[index].scene.name, record.scene);
        // The record says what the randomisation drew, and the scene's camera is there: its
        // height above the table top, its tilt (the optical axis from straight down) and the
        // named sensor's focal length.
        let domain = record
            .domain
            .as_ref()
            .expect("a randomised set records its draws");
        let world_from_camera = scene.camera.world_from_camera;
        let eye = world_from_camera.translation.vector;
        let table_top = scene.scene.table.height_m;
        assert!((eye.z - table_top - domain.camera_height_m).abs() < 1e-9);
        let axis = world_from_camera.rotation * nalgebra::Vector3::z();
        let tilt_deg = (-axis.z).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(
            (tilt_deg - domain.camera_tilt_deg).abs() < 1e-6,
            "{}: tilt {tilt_deg} against {}",
            entry.name,
            domain.camera_tilt_deg
        );
        let model = config
            .randomisation
            .as_ref()
            .unwrap()
            .cameras
            .iter()
            .find(|c| c.name == domain.camera)
            .expect("a listed camera");
        assert_eq!(scene.camera.intrinsics.fx, model.fx);
        assert_eq!(scene.scene.lighting, domain.lighting);
        // The image is the rendering through the draw's sensor model with its sensor seed.
        let ideal = render_settled(&scene).unwrap();
        let rgbd = domain
            .sensor
            .apply(&ideal, simgrasp::runs::synth::sensor_seed(record.seed))
            .unwrap();
        assert_ne!(
            rgbd.rgb, ideal.rgb,
            "{}: the colour model changed nothing",
            entry.name
        );
        assert!(
            rgbd.depth.valid_count() < ideal.depth.valid_count(),
            "{}: the depth model lost no reading",
            entry.name
        );
        let read_back = Dataset::load_rgbd(entry).unwrap();
        assert_eq!(read_back.rgb, rgbd.rgb, "{}: colour differs", entry.name);
        let same_bits = |a: &simgrasp::DepthImage, b: &simgrasp::DepthImage| {
            a.as_slice()
                .iter()
                .zip(b.as_slice())
                .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
        };
        assert!(
            same_bits(&read_back.depth, &rgbd.depth),
            "{}: depth differs",
            entry.name
        );
        let gripper = &grippers[index];
        let trial = Trial::new(&scene, gripper);
        let geometry = gripper.geometry();
        for (rects, lifts) in [(&entry.positives, true), (&entry.negatives, false)] {
            for r in rects {
                // A negative may be a rectangle the projection rejects: it counts as failed.
                let lifted = match project(r, &rgbd, &geometry, &projection).unwrap() {
                    Projection::Grasp(g) => trial.run(&g.pose, None).unwrap().success,
                    Projection::Rejected(_) => false,
                };
                assert_eq!(lifted, lifts, "{}: {r:?}", entry.name);
            }
        }
    }
}

#[test]
fn synth_is_deterministic_and_resumes() {
    let (library, grippers) = library();
    let projection = ProjectionConfig::default();
    // Six images on two threads, against the same set made two, then four more on one thread.
    let whole = tempfile::tempdir().unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    two.install(|| {
        run_synth(
            &library,
            &grippers,
            whole.path(),
            &config(&library, 6),
            &projection,
            &|| {},
        )
    })
    .unwrap();
    // Interrupted after two images, then run to the end, on one thread.
    let resumed = tempfile::tempdir().unwrap();
    run_synth(
        &library,
        &grippers,
        resumed.path(),
        &config(&library, 2),
        &projection,
        &|| {},
    )
    .unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let counted = std::sync::atomic::AtomicUsize::new(0);
    let summary = pool
        .install(|| {
            run_synth(
                &library,
                &grippers,
                resumed.path(),
                &config(&library, 6),
                &projection,
                &|| {
                    counted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                },
            )
        })
        .unwrap();
    assert_eq!((summary.made, summary.images), (4, 6));
    assert_eq!(counted.into_inner(), 4);
    let (a, b) = (files(whole.path()), files(resumed.path()));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(b[name] == *bytes, "{name} differs");
    }
    // The same set in three shards (two images each, one thread each), merged: the same bytes.
    let shards = tempfile::tempdir().unwrap();
    let dirs: Vec<std::path::PathBuf> = (0..3)
        .map(|index| {
            let dir = shards.path().join(format!("shard{index}"));
            let sharded = SynthConfig {
                shard: Some(simgrasp::runs::shard::Shard { index, count: 3 }),
                ..config(&library, 6)
            };
            let summary = pool
                .install(|| run_synth(&library, &grippers, &dir, &sharded, &projection, &|| {}))
                .unwrap();
            assert_eq!((summary.made, summary.images), (2, 2));
            dir
        })
        .collect();
    // Shard 1 holds positions 1 and 4: pcd0101 and pcd0104.
    let ids: Vec<u64> = read_manifest(&dirs[1].join("synth.jsonl"))
        .unwrap()
        .iter()
        .map(|r| u64::from(r.id))
        .collect();
    assert_eq!(ids, vec![101, 104]);
    let merged = shards.path().join("merged");
    let summary = simgrasp::runs::synth::merge_synth(&merged, &dirs).unwrap();
    assert_eq!((summary.shards, summary.images), (3, 6));
    assert_eq!(
        files(&merged),
        a,
        "the merged shards are not the whole set's bytes"
    );
    // A shard left out, given twice, or unfinished is refused by name; nothing is written.
    let refused = |dirs: &[std::path::PathBuf]| {
        let out = shards.path().join("refused");
        let err = simgrasp::runs::synth::merge_synth(&out, dirs)
            .unwrap_err()
            .to_string();
        assert!(!out.exists(), "{err}");
        err
    };
    assert!(refused(&dirs[..2]).contains("shard 2/3 not given"));
    let twice = [dirs[0].clone(), dirs[1].clone(), dirs[1].clone()];
    assert!(refused(&twice).contains("holds shard 1/3, as"));
    // Issue 49, case 4: an image whose file is gone (its record kept) was merged without it.
    let gone = dirs[0].join("01/pcd0100cneg.txt");
    let bytes = std::fs::read(&gone).unwrap();
    std::fs::remove_file(&gone).unwrap();
    let err = refused(&dirs);
    assert!(
        err.contains("1 file(s) of images its synth.jsonl lists are missing (01/pcd0100cneg.txt)"),
        "{err}"
    );
    std::fs::write(&gone, bytes).unwrap();
    let manifest = dirs[2].join("synth.jsonl");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, text.lines().next().unwrap().to_string() + "\n").unwrap();
    let err = refused(&dirs);
    assert!(
        err.contains("shard 2/3 is not finished") && err.contains("pcd0105"),
        "{err}"
    );
    // Rerun, the shard makes its missing image only; resuming it as another shard is refused.
    let sharded = |index| SynthConfig {
        shard: Some(simgrasp::runs::shard::Shard { index, count: 3 }),
        ..config(&library, 6)
    };
    let again = run_synth(
        &library,
        &grippers,
        &dirs[2],
        &sharded(2),
        &projection,
        &|| {},
    )
    .unwrap();
    assert_eq!(again.made, 1);
    let err = run_synth(
        &library,
        &grippers,
        &dirs[2],
        &sharded(1),
        &projection,
        &|| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("holds shard 2/3 and this run is shard 1/3"),
        "{err}"
    );
    assert!(refused(std::slice::from_ref(&merged)).contains("a whole set, not a shard"));
    // A run killed while writing its last record: the line torn in half and that image's files
    // gone. The next run cuts the torn line, makes that image again, and the set is the same bytes.
    let manifest = resumed.path().join("synth.jsonl");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let last = text.lines().last().unwrap().to_string();
    let id = serde_json::from_str::<serde_json::Value>(&last).unwrap()["id"]
        .as_u64()
        .unwrap();
    let kept = &text[..text.len() - last.len() - 1];
    std::fs::write(&manifest, format!("{kept}{}", &last[..last.len() / 2])).unwrap();
    let stem = format!("pcd{id:04}");
    let mut removed = 0;
    for name in files(resumed.path()).keys() {
        if name.contains(&stem) {
            std::fs::remove_file(resumed.path().join(name)).unwrap();
            removed += 1;
        }
    }
    assert!(removed >= 4, "{removed} files of {stem}");
    // The runs below all go to the resumed folder; the refused ones must leave it as it is.
    let into_resumed = |config: &SynthConfig, projection: &ProjectionConfig| {
        run_synth(
            &library,
            &grippers,
            resumed.path(),
            config,
            projection,
            &|| {},
        )
    };
    let summary = into_resumed(&config(&library, 6), &projection).unwrap();
    assert_eq!((summary.made, summary.images), (1, 6));
    assert_eq!(files(whole.path()), files(resumed.path()));
    // Another seed in the same folder is refused.
    let mut other = config(&library, 6);
    other.seed = 12;
    let err = into_resumed(&other, &projection).unwrap_err().to_string();
    assert!(err.contains("another seed"), "{err}");
    // Fewer images than the set holds is refused, and leaves synth.json as it was.
    let settings = std::fs::read(resumed.path().join("synth.json")).unwrap();
    let fewer = config(&library, 2);
    let err = into_resumed(&fewer, &projection).unwrap_err().to_string();
    assert!(err.contains("beyond --images 2"), "{err}");
    assert_eq!(
        std::fs::read(resumed.path().join("synth.json")).unwrap(),
        settings
    );
    // Other projection settings (or an edited scene or gripper: the same hash) are refused.
    let other_projection = ProjectionConfig {
        clearance_m: projection.clearance_m * 2.0,
        ..projection
    };
    let err = into_resumed(&config(&library, 6), &other_projection)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("synth.json")
            && err.contains("other scene, mesh, gripper or projection settings"),
        "{err}"
    );
    // A set from before synth.json carried the hash is refused by name, not extended.
    let mut old: serde_json::Value = serde_json::from_slice(&settings).unwrap();
    assert!(
        old.as_object_mut()
            .unwrap()
            .remove("content_hash")
            .is_some()
    );
    std::fs::write(resumed.path().join("synth.json"), old.to_string()).unwrap();
    let err = into_resumed(&config(&library, 6), &projection)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("made before synth.json recorded its scenes' content"),
        "{err}"
    );
}

#[test]
fn the_command_line_makes_a_set_and_scores_it_both_ways() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set");
    let out = dir.path().join("eval");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_simgrasp"))
            .args(args)
            .env("RUST_LOG", "warn")
            .output()
            .unwrap()
    };
    let scenes = scenes_dir();
    let made = run(&[
        "synth",
        "--scenes",
        scenes.to_str().unwrap(),
        "--images",
        "2",
        "--candidates",
        "6",
        "--out",
        set.to_str().unwrap(),
        "--seed",
        // Seed 6 draws its two images from two scenes (block and box), so the object-wise split
        // into 2 folds leaves neither empty (checked below from the set's manifest).
        "6",
    ]);
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    assert!(String::from_utf8_lossy(&made.stdout).contains("2 images"));
    let scored = run(&[
        "cornell-eval",
        "--dataset",
        set.to_str().unwrap(),
        "--split",
        "object",
        "--folds",
        "2",
        "--physics",
        scenes.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&scored.stdout);
    assert!(
        scored.status.success(),
        "{}",
        String::from_utf8_lossy(&scored.stderr)
    );
    assert!(
        stdout.contains("| rectangle metric | lifted | not lifted |"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let a = &report["physics"]["agreement"];
    let total: u64 = [
        "hit_lifted",
        "hit_not_lifted",
        "miss_lifted",
        "miss_not_lifted",
    ]
    .iter()
    .map(|k| a[k].as_u64().unwrap())
    .sum();
    assert_eq!(total, 2);
    // The 2 x 2 chart written is the chart of the counts reported.
    let count = |k: &str| a[k].as_u64().unwrap() as usize;
    let counts = simgrasp::runs::eval::Agreement {
        hit_lifted: count("hit_lifted"),
        hit_not_lifted: count("hit_not_lifted"),
        miss_lifted: count("miss_lifted"),
        miss_not_lifted: count("miss_not_lifted"),
    };
    let expected = counts.chart().unwrap();
    let written = image::open(out.join("agreement.png")).unwrap().to_rgb8();
    assert!(
        written == expected,
        "agreement.png is not the chart of the reported counts"
    );
    // The lift by scene: one row per scene the set's manifest says its images came from, with
    // their count, and lifted counts that add up to the table's lifted ones.
    let mut manifest: Vec<String> = std::fs::read_to_string(set.join("synth.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["scene"].as_str().unwrap().to_string()
        })
        .collect();
    manifest.sort();
    let by_scene: Vec<(String, usize, usize)> =
        serde_json::from_value(report["physics"]["by_scene"].clone()).unwrap();
    let mut from_manifest: Vec<(String, usize)> = Vec::new();
    for scene in manifest {
        match from_manifest.last_mut() {
            Some((s, n)) if *s == scene => *n += 1,
            _ => from_manifest.push((scene, 1)),
        }
    }
    assert_eq!(from_manifest.len(), 2, "{from_manifest:?}");
    let rows: Vec<(String, usize)> = by_scene.iter().map(|(s, n, _)| (s.clone(), *n)).collect();
    assert_eq!(rows, from_manifest);
    assert_eq!(
        by_scene.iter().map(|r| r.2).sum::<usize>(),
        counts.hit_lifted + counts.miss_lifted
    );
    // Both other charts are the charts of the reported numbers, drawn again here from the JSON
    // with the titles and labels the report documents.
    let predictor = report["predictor"].as_str().unwrap();
    let lift_chart = simgrasp::util::draw::bar_chart(&simgrasp::util::draw::BarChart {
        title: "Lift success by scene".into(),
        value_label: "lift success (%), whiskers: 95% Wilson interval".into(),
        series: vec![predictor.to_string()],
        groups: by_scene
            .iter()
            .map(|(s, n, k)| {
                (
                    s.clone(),
                    vec![Some(simgrasp::util::stats::proportion(*k, *n))],
                )
            })
            .collect(),
    })
    .unwrap();
    let folds: Vec<f64> = report["folds"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["accuracy"].as_f64())
        .collect();
    assert_eq!(folds.len(), 2);
    let fold_chart = simgrasp::util::draw::box_plot(
        "Accuracy per fold (2 folds, object-wise)",
        "rectangle-metric accuracy (%)",
        &[(predictor.chars().take(24).collect(), folds)],
    )
    .unwrap();
    for (png, expected) in [("lift_by_scene.png", lift_chart), ("folds.png", fold_chart)] {
        let written = image::open(out.join(png)).unwrap().to_rgb8();
        assert!(
            written == expected,
            "{png} is not the chart of the reported numbers"
        );
    }
    // A set scored against the wrong library is refused with the scene names.
    let other = dir.path().join("lib");
    std::fs::create_dir(&other).unwrap();
    std::fs::copy(scenes.join("box.ron"), other.join("box.ron")).unwrap();
    let wrong = run(&[
        "cornell-eval",
        "--dataset",
        set.to_str().unwrap(),
        "--physics",
        other.to_str().unwrap(),
    ]);
    assert_ne!(wrong.status.code(), Some(0));
}

/// `cornell-eval --physics` tries each image's top prediction in the image's scene, projected with
/// the image as written (through the set's sensor models): so every image's first positive label,
/// given back as its prediction, lifts, as it did when `synth` tried it.
#[test]
fn physics_scoring_retries_labels_as_synth_tried_them() {
    let (library, grippers) = library();
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set");
    let config = config(&library, 6);
    assert!(config.sensor.is_active());
    run_synth(
        &library,
        &grippers,
        &set,
        &config,
        &ProjectionConfig::default(),
        &|| {},
    )
    .unwrap();
    let predictions = dir.path().join("pred");
    std::fs::create_dir(&predictions).unwrap();
    let dataset = Dataset::open(&set).unwrap();
    for entry in dataset.entries() {
        let first = simgrasp::cornell::format_rectangles(&entry.positives[..1]);
        std::fs::write(predictions.join(format!("{}pred.txt", entry.name)), first).unwrap();
    }
    let out = dir.path().join("eval");
    let scenes = scenes_dir();
    let scored = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&set),
        "--predictions",
        path(&predictions),
        "--physics",
        path(&scenes),
        "--out",
        path(&out),
    ]);
    assert!(
        scored.status.success(),
        "{}",
        String::from_utf8_lossy(&scored.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let images = report["physics"]["images"].as_array().unwrap();
    assert_eq!(images.len(), 6);
    let not_lifted: Vec<String> = images
        .iter()
        .filter(|i| i["lifted"] != true)
        .map(|i| format!("{}: {}", i["id"], i["outcome"]))
        .collect();
    assert!(not_lifted.is_empty(), "{not_lifted:?}");
}
