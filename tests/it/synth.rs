//! `simgrasp synth`: a tiny physics-labelled set is a Cornell dataset the loader reads back
//! unchanged, its labels are honest (every cpos rectangle re-tried in physics lifts, every cneg
//! does not), and it is the same for a seed whether made in one go, resumed, or on one thread.

use crate::common::scenes_dir;
use simgrasp::capture::render_settled;
use simgrasp::cornell::Dataset;
use simgrasp::grasp::{Projection, ProjectionConfig, project};
use simgrasp::gripper_model::GripperModel;
use simgrasp::scene::load_scene_dir;
use simgrasp::sim::Trial;
use simgrasp::synth::{SynthConfig, image_scene, read_manifest, run_synth};
use std::collections::BTreeMap;
use std::path::Path;

fn library() -> (Vec<simgrasp::scene::LoadedScene>, Vec<GripperModel>) {
    let library = load_scene_dir(&scenes_dir()).unwrap();
    let grippers = simgrasp::gripper_model::load_grippers(&library).unwrap();
    (library, grippers)
}

fn config(library: &[simgrasp::scene::LoadedScene], images: usize) -> SynthConfig {
    SynthConfig {
        images,
        candidates: 8,
        seed: 11,
        library: library.iter().map(|s| s.scene.name.clone()).collect(),
        view: simgrasp::scene::View::Top,
        content_hash: None,
    }
}

/// Every file of a set except the manifest (whose line order follows the threads), by path.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().unwrap() != "synth.jsonl" {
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
        let (index, scene) = image_scene(&library, record.seed).unwrap();
        assert_eq!(library[index].scene.name, record.scene);
        let rgbd = render_settled(&scene).unwrap();
        let read_back = Dataset::load_rgbd(entry).unwrap();
        assert_eq!(read_back.rgb, rgbd.rgb, "{}: colour differs", entry.name);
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
    let summary = run_synth(
        &library,
        &grippers,
        resumed.path(),
        &config(&library, 6),
        &projection,
        &|| {},
    )
    .unwrap();
    assert_eq!((summary.made, summary.images), (1, 6));
    assert_eq!(files(whole.path()), files(resumed.path()));
    // Another seed in the same folder is refused.
    let mut other = config(&library, 6);
    other.seed = 12;
    let err = run_synth(
        &library,
        &grippers,
        resumed.path(),
        &other,
        &projection,
        &|| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("another seed"), "{err}");
    // Fewer images than the set holds is refused, and leaves synth.json as it was.
    let settings = std::fs::read(resumed.path().join("synth.json")).unwrap();
    let fewer = config(&library, 2);
    let err = run_synth(
        &library,
        &grippers,
        resumed.path(),
        &fewer,
        &projection,
        &|| {},
    )
    .unwrap_err()
    .to_string();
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
    let err = run_synth(
        &library,
        &grippers,
        resumed.path(),
        &config(&library, 6),
        &other_projection,
        &|| {},
    )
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
    let err = run_synth(
        &library,
        &grippers,
        resumed.path(),
        &config(&library, 6),
        &projection,
        &|| {},
    )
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
        "4",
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
    let counts = simgrasp::eval::Agreement {
        hit_lifted: count("hit_lifted"),
        hit_not_lifted: count("hit_not_lifted"),
        miss_lifted: count("miss_lifted"),
        miss_not_lifted: count("miss_not_lifted"),
    };
    let expected = simgrasp::charts::agreement_chart("METRIC VS PHYSICS", &counts);
    let written = image::open(out.join("agreement.png")).unwrap().to_rgb8();
    assert!(
        written == expected,
        "agreement.png is not the chart of the reported counts"
    );
    for png in ["lift_by_scene.png", "folds.png"] {
        assert!(image::open(out.join(png)).is_ok(), "{png}");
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
