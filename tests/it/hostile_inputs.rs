//! The hostile-user cases of the reliability issue, one named regression test each: a scene
//! number out of its documented range, a trial that would run for hours, an image too big to
//! render, a mesh that bounds no solid. Each is refused when the scene loads (exit 2), naming the
//! file and the field.

use crate::common::{gripper_urdf, write_box_scene};
use simgrasp::scene::{LIMITS, MAX_TRIAL_STEPS, load_scene};

/// The error of the box scene after `edit`, as text (the scene is written to a temporary folder,
/// `scene.ron`).
fn refusal(edit: impl Fn(String) -> String) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    let text = edit(std::fs::read_to_string(&path).unwrap());
    std::fs::write(&path, text).unwrap();
    let err = load_scene(&path).unwrap_err();
    assert!(err.is_user_input(), "exit 2: {err}");
    let text = err.to_string();
    assert!(text.contains("scene.ron"), "names the file: {text}");
    text
}

fn with_trial(body: &str) -> String {
    refusal(|t| t.replace("trial: ()", &format!("trial: ({body})")))
}

#[test]
fn unbounded_trial_settings_are_refused_by_name() {
    for (body, field) in [
        ("settle_s: 1e7", "trial.settle_s"),
        ("hold_s: 1e12", "trial.hold_s"),
        ("dt_s: 1e-7", "trial.dt_s"),
        ("solver_iterations: 1000000000", "trial.solver_iterations"),
        ("lift_height_m: 1e9", "trial.lift_height_m"),
        ("approach_distance_m: 1e9", "trial.approach_distance_m"),
        ("close_time_s: NaN", "trial.close_time_s"),
    ] {
        let err = with_trial(body);
        assert!(
            err.contains(&format!("{field}: must be a finite number in")),
            "{body}: {err}"
        );
    }
}

#[test]
fn settings_each_in_range_but_too_many_steps_together_are_refused() {
    // 60 s settle + the default approach (0.06 m at 0.15 m/s), close (0.5 s) and lift (1.5 x 0.2 m
    // at 0.25 m/s) + 60 s hold, at dt 1e-4: 122.1 s, 1,221,000 steps and 3 for rounding.
    let steps = 1_221_003;
    assert!(steps > MAX_TRIAL_STEPS);
    let err = with_trial("settle_s: 60.0, hold_s: 60.0, dt_s: 0.0001");
    assert!(
        err.contains(&format!("take {steps} physics steps")) && err.contains("at most 1000000"),
        "{err}"
    );
    // Issue 49, case 10: each value in its range and the steps under their cap (122,103), but
    // 1000 solver iterations on the box and the gripper's three bodies ran for minutes.
    let steps = ((60.0 + 0.06 / 0.15 + 0.5 + 1.5 * 0.2 / 0.25 + 60.0) / 0.001_f64).ceil() + 3.0;
    let work = steps * 1000.0 * 4.0;
    assert!(work > simgrasp::scene::MAX_TRIAL_WORK);
    let err = with_trial("solver_iterations: 1000, settle_s: 60.0, hold_s: 60.0, dt_s: 0.001");
    assert!(
        err.contains(&format!("{work:.0} units of work per trial ({steps:.0} steps x solver_iterations 1000 x 4 bodies")),
        "{err}"
    );
    // The default settings are well inside the cap.
    let dir = tempfile::tempdir().unwrap();
    let ok = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    assert!(load_scene(&ok).is_ok());
}

#[test]
fn cameras_too_big_for_the_renderer_fail_at_load_naming_the_scene() {
    let err = refusal(|t| t.replace("width: 640, height: 480", "width: 16384, height: 4200"));
    assert!(
        err.contains("camera.width: must be a finite number in [1, 8192], found 16384"),
        "{err}"
    );
    let err = refusal(|t| t.replace("width: 640", "width: 100000"));
    assert!(err.contains("camera.width"), "{err}");
    let err = refusal(|t| t.replace("fx: 525.0", "fx: 1e-6"));
    assert!(
        err.contains("camera.fx: must be a finite number in [1, 100000], found 1e-6"),
        "{err}"
    );
}

#[test]
fn non_finite_camera_and_table_numbers_are_named_not_blamed_on_the_view() {
    let err = refusal(|t| t.replace("eye_m: (0.0, -0.45, 1.35)", "eye_m: (0.0, NaN, 1.35)"));
    assert!(
        err.contains("camera.pose.eye_m.1: must be a finite number"),
        "{err}"
    );
    assert!(!err.contains("does not see the table"), "{err}");
    let err = refusal(|t| t.replace("height_m: 0.72", "height_m: inf"));
    assert!(
        err.contains("table.height_m: must be a finite number in [0, 10], found inf"),
        "{err}"
    );
    let err = refusal(|t| t.replace("cy: 239.5", "cy: NaN"));
    assert!(err.contains("camera.cy: must be a finite number"), "{err}");
}

#[test]
fn a_box_too_big_for_f32_and_a_colour_out_of_range_are_refused() {
    let err = refusal(|t| t.replace("size_m: (0.05, 0.05, 0.05)", "size_m: (1e40, 0.05, 0.05)"));
    assert!(
        err.contains("objects[0].shape.size_m.0: must be a finite number in (0, 10], found 1e40"),
        "{err}"
    );
    let err = refusal(|t| {
        t.replace(
            "friction: 0.6),",
            "friction: 0.6, colour: (0.5, 0.5, NaN)),",
        )
    });
    assert!(
        err.contains("table.colour.2: must be a finite number in [0, 1], found NaN"),
        "{err}"
    );
    // A NaN written for a field that may be left out is refused, not taken for "left out".
    let err = refusal(|t| t.replace("colour: (0.8, 0.4, 0.2)", "colour: (NaN, 0.4, 0.2)"));
    assert!(
        err.contains("objects[0].colour.0: must be a finite number in [0, 1], found NaN"),
        "{err}"
    );
    let err = refusal(|t| t.replace("mass_kg: 0.2", "mass_kg: NaN"));
    assert!(
        err.contains("objects[0].mass_kg: must be a finite number in (0, 1000], found NaN"),
        "{err}"
    );
}

#[test]
fn a_mesh_with_coincident_or_collinear_vertices_is_refused_at_load() {
    for (name, obj) in [
        (
            "collinear.obj",
            "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 1 3 4\n",
        ),
        ("coincident.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let path = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
        std::fs::write(dir.path().join(name), obj).unwrap();
        let text = std::fs::read_to_string(&path).unwrap().replace(
            "Box(size_m: (0.05, 0.05, 0.05))",
            &format!("Mesh(path: \"{name}\", scale: 0.05)"),
        );
        std::fs::write(&path, text).unwrap();
        let err = load_scene(&path).unwrap_err();
        assert!(err.is_user_input(), "exit 2: {err}");
        let err = err.to_string();
        assert!(err.contains(name) && err.contains("zero area"), "{err}");
    }
}

/// The range table in docs/scenes.md is the loader's: every row of [`LIMITS`] appears there as
/// written, and the table has no other rows.
#[test]
fn the_documented_range_table_is_the_one_the_loader_uses() {
    let docs =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenes.md")).unwrap();
    let section = docs
        .split("\n## ")
        .find(|s| s.starts_with("Number ranges"))
        .expect("docs/scenes.md has a `## Number ranges` section");
    let rows: Vec<&str> = section.lines().filter(|l| l.starts_with("| `")).collect();
    for limit in LIMITS {
        let row = format!("| `{}` | {} |", limit.field, limit.describe());
        assert!(
            rows.iter().any(|r| r.starts_with(&row)),
            "docs/scenes.md lacks the row {row}"
        );
    }
    assert_eq!(
        rows.len(),
        LIMITS.len(),
        "docs/scenes.md has rows the loader does not check"
    );
}

/// A small Cornell-layout dataset of three 200x160 images with one positive rectangle each: 16 x 8
/// px at the centre, which the `center` predictor's 15.6 x 7.8 px rectangle hits (Jaccard 0.95).
fn three_image_dataset(dir: &std::path::Path) {
    let truth = simgrasp::Grasp5::new(100.0, 80.0, 0.0, 16.0, 8.0);
    for id in 100..103 {
        crate::common::write_sample(dir, id, 200, 160, &[truth]);
    }
}

#[test]
fn one_image_without_finite_depth_is_a_counted_miss_not_the_end_of_the_run() {
    let dir = tempfile::tempdir().unwrap();
    three_image_dataset(dir.path());
    let nan = simgrasp::DepthImage::from_vec(200, 160, vec![f32::NAN; 200 * 160]).unwrap();
    simgrasp::perception::depth_tiff::write_depth_tiff(&dir.path().join("pcd0101d.tiff"), &nan)
        .unwrap();
    let out = tempfile::tempdir().unwrap();
    let json = out.path().join("report.json");
    let run = crate::common::simgrasp(&[
        "cornell-eval",
        "--dataset",
        crate::common::path(dir.path()),
        "--predictor",
        "center",
        "--json",
        crate::common::path(&json),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("pcd0101d.tiff") && stderr.contains("no finite depth"),
        "{stderr}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["images_scored"], 3);
    assert_eq!(
        report["images_without_depth"],
        serde_json::json!(["pcd0101"])
    );
    assert_eq!(report["images_without_prediction"], 1);
    // The image without depth is a miss; the other two hit.
    assert_eq!(image_hits(&report), [true, false, true]);
}

#[test]
fn a_point_cloud_header_asking_for_800_gb_is_exit_2_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    three_image_dataset(dir.path());
    std::fs::remove_file(dir.path().join("pcd0102d.tiff")).unwrap();
    std::fs::write(
        dir.path().join("pcd0102.txt"),
        "FIELDS x y z index rgb\nCOUNT 1 1 1 1 100000000000\nDATA ascii\n0 0 1 0 0\n",
    )
    .unwrap();
    let run = crate::common::simgrasp(&[
        "cornell-eval",
        "--dataset",
        crate::common::path(dir.path()),
        "--predictor",
        "analytic",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("pcd0102.txt:2:") && stderr.contains("more than 4096 numbers"),
        "{stderr}"
    );
}

/// The bundled gripper's URDF after `edit` (which must change it), parsed as `robots/edited.urdf`.
fn urdf_refusal(edit: impl Fn(&str) -> String) -> String {
    let text = std::fs::read_to_string(gripper_urdf()).unwrap();
    let edited = edit(&text);
    assert_ne!(edited, text, "the edit changes the URDF");
    assert!(simgrasp::gripper::GripperModel::parse(&text, &gripper_urdf()).is_ok());
    let err = simgrasp::gripper::GripperModel::parse(&edited, &gripper_urdf()).unwrap_err();
    assert!(err.is_user_input(), "exit 2: {err}");
    let err = err.to_string();
    assert!(
        err.contains("parallel_gripper.urdf"),
        "names the file: {err}"
    );
    err
}

#[test]
fn urdf_values_are_checked_where_they_are() {
    // A NaN joint origin is named as such (it used to read as "joint limits leave no range").
    let err = urdf_refusal(|t| {
        t.replacen(
            r#"<origin xyz="0 0 0.015""#,
            r#"<origin xyz="0 NaN 0.015""#,
            1,
        )
    });
    assert!(
        err.contains("joint `finger_left_joint`: origin") && err.contains("must be finite"),
        "{err}"
    );
    // A NaN collision origin.
    let err = urdf_refusal(|t| {
        t.replacen(
            r#"<origin xyz="-0.006 0 0.03""#,
            r#"<origin xyz="-0.006 0 NaN""#,
            3,
        )
    });
    assert!(
        err.contains("link `finger_left`") && err.contains("must be finite"),
        "{err}"
    );
    // One link the child of two joints.
    let err =
        urdf_refusal(|t| t.replace(r#"<child link="tool"/>"#, r#"<child link="finger_left"/>"#));
    assert!(
        err.contains(
            "link `finger_left` is the child of two joints (`finger_left_joint` and `tool_joint`)"
        ),
        "{err}"
    );
    // A mimic multiplier of 0: the mimicking finger would never move.
    let err = urdf_refusal(|t| t.replace(r#"multiplier="1""#, r#"multiplier="0""#));
    assert!(
        err.contains("<mimic> multiplier 0") && err.contains("not 0"),
        "{err}"
    );
    // A link defined twice.
    let err = urdf_refusal(|t| {
        t.replace(
            r#"<link name="tool"/>"#,
            r#"<link name="tool"/><link name="tool"/>"#,
        )
    });
    assert!(err.contains("link `tool` is defined twice"), "{err}");
    // Issue 49, case 9: a joint whose parent is its child was accepted.
    let self_parent = |t: &str| {
        t.replace(
            "<parent link=\"palm\"/>\n    <child link=\"tool\"/>",
            "<parent link=\"tool\"/>\n    <child link=\"tool\"/>",
        )
    };
    let err = urdf_refusal(self_parent);
    assert!(
        err.contains("link `tool` is its own ancestor (through joint `tool_joint`)"),
        "{err}"
    );
}

#[test]
fn an_object_urdf_colour_outside_0_to_1_is_refused() {
    let source =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/objects/screwdriver");
    let dir = tempfile::tempdir().unwrap();
    for entry in walk(&source) {
        let target = dir.path().join(entry.strip_prefix(&source).unwrap());
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(&entry, &target).unwrap();
    }
    let urdf = dir.path().join("screwdriver.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    assert!(simgrasp::scene::read_urdf_object(&urdf).is_ok());
    for rgba in ["NaN 0.2 0.1 1", "5 0.2 0.1 1", "0.8 0.2 0.1 -1"] {
        std::fs::write(&urdf, text.replace("0.8 0.2 0.1 1", rgba)).unwrap();
        let err = simgrasp::scene::read_urdf_object(&urdf).unwrap_err();
        assert!(err.is_user_input());
        let err = err.to_string();
        assert!(
            err.contains("screwdriver.urdf") && err.contains("must be four numbers from 0 to 1"),
            "{rgba}: {err}"
        );
    }
}

/// Every file under `dir`.
fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files = vec![];
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(walk(&path));
        } else {
            files.push(path);
        }
    }
    files
}

#[test]
fn a_degenerate_finger_pad_mesh_is_refused_naming_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let source = crate::common::small_gripper_urdf();
    let source_dir = source.parent().unwrap();
    std::fs::create_dir_all(dir.path().join("meshes")).unwrap();
    for entry in std::fs::read_dir(source_dir.join("meshes")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(
            entry.path(),
            dir.path().join("meshes").join(entry.file_name()),
        )
        .unwrap();
    }
    let urdf = dir.path().join("small_gripper.urdf");
    std::fs::copy(&source, &urdf).unwrap();
    assert!(simgrasp::gripper::GripperModel::load(&urdf).is_ok());
    // Every vertex of the pad's OBJ on one line.
    std::fs::write(
        dir.path().join("meshes/finger.obj"),
        "v 0 0 0\nv 0.01 0 0\nv 0.02 0 0\nf 1 2 3\n",
    )
    .unwrap();
    let err = simgrasp::gripper::GripperModel::load(&urdf).unwrap_err();
    assert!(err.is_user_input());
    let err = err.to_string();
    assert!(
        err.contains("finger.obj") && err.contains("zero area"),
        "{err}"
    );
}

#[test]
fn batch_output_and_baseline_paths_are_checked_before_any_trial_runs() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("r.jsonl");
    let box_scene = crate::common::scenes_dir().join("box.ron");
    for (flag, value, needle) in [
        ("--json", "/nonexistent/d/x.json", "/nonexistent/d"),
        (
            "--baseline",
            "/nonexistent/baseline.json",
            "/nonexistent/baseline.json",
        ),
    ] {
        let run = crate::common::simgrasp(&[
            "batch",
            "--scenes",
            crate::common::path(&box_scene),
            "--trials-per-scene",
            "2",
            "--results",
            crate::common::path(&results),
            flag,
            value,
        ]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{flag}: {stderr}");
        assert!(stderr.contains(needle), "{stderr}");
        // No trial ran: nothing was appended.
        assert!(
            !results.exists() || std::fs::read_to_string(&results).unwrap().is_empty(),
            "{flag}"
        );
    }
}

#[test]
fn an_io_error_states_its_cause_once() {
    let run = crate::common::simgrasp(&[
        "trial",
        "--scene",
        "/nonexistent/scene.ron",
        "--reference",
        "x",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert_eq!(
        stderr.matches("No such file or directory").count(),
        1,
        "{stderr}"
    );
    assert_eq!(
        stderr.matches("/nonexistent/scene.ron").count(),
        1,
        "{stderr}"
    );
}

/// Three 200 x 160 images scored with the `center` predictor, whose hits are counted by hand: its
/// rectangle is 200 x 50/640 = 15.625 by 200 x 25/640 = 7.8125 px at (99.5, 79.5), horizontal.
/// On pcd0100 and pcd0102 the positive is 16 x 8 px at (100, 80), horizontal: they share
/// [92, 107.3125] x [76, 83.40625] = 15.3125 x 7.40625 = 113.41 px^2 of 122.07 + 128 - 113.41 =
/// 136.66, a Jaccard of 0.830 at 0 degrees: a hit. On pcd0101 it is at (40, 40), its x range
/// [32, 48] far from [91.7, 107.3]: no overlap, a miss. Hits 2 of 3, accuracy 2/3.
#[test]
fn cornell_eval_checks_fail_with_exit_1_and_pass_on_the_measured_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set");
    std::fs::create_dir(&set).unwrap();
    let centred = simgrasp::Grasp5::new(100.0, 80.0, 0.0, 16.0, 8.0);
    let aside = simgrasp::Grasp5::new(40.0, 40.0, 0.0, 16.0, 8.0);
    for (id, truth) in [(100, centred), (101, aside), (102, centred)] {
        crate::common::write_sample(&set, id, 200, 160, &[truth]);
    }
    let json = dir.path().join("r.json");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "cornell-eval",
            "--dataset",
            crate::common::path(&set),
            "--predictor",
            "center",
            "--json",
            crate::common::path(&json),
        ];
        args.extend_from_slice(extra);
        crate::common::simgrasp(&args)
    };
    let first = run(&[]);
    assert_eq!(
        first.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["hits"], 2);
    assert_eq!(report["accuracy"].as_f64().unwrap(), 2.0 / 3.0);
    assert_eq!(image_hits(&report), [true, false, true]);
    let iou = report["images"][0]["iou"].as_f64().unwrap();
    let by_hand = (15.3125 * 7.40625) / (15.625 * 7.8125 + 128.0 - 15.3125 * 7.40625);
    assert!((iou - by_hand).abs() < 1e-12, "{iou} vs {by_hand}");
    // The checks against the hand count: exactly 2 passes, 1 and 3 fail naming the count.
    assert_eq!(run(&["--expect-hits", "2"]).status.code(), Some(0));
    for wrong in ["1", "3"] {
        let out = run(&["--expect-hits", wrong]);
        assert_eq!(out.status.code(), Some(1), "--expect-hits {wrong}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(&format!("expected exactly {wrong}")),
            "{stderr}"
        );
    }
    // A floor of exactly 2/3 passes; 0.67, just above it, fails.
    assert_eq!(
        run(&["--min-accuracy", &format!("{}", 2.0 / 3.0)])
            .status
            .code(),
        Some(0)
    );
    let above = run(&["--min-accuracy", "0.67"]);
    assert_eq!(above.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&above.stderr).contains("is below the floor"));
}

/// The realism settings (textures, the room, the lights) are refused by name like every other
/// number, and so is a room too small for its table or a light with no direction.
#[test]
fn realism_settings_out_of_range_are_refused_by_name() {
    let extra = |fields: &str| {
        refusal(|t| t.replace("    gripper:", &format!("    {fields}\n    gripper:")))
    };
    for (fields, expected) in [
        (
            "room: (floor_texture: (contrast: 2.0)),",
            "room.floor_texture.contrast: must be a finite number in [0, 1], found 2",
        ),
        (
            "lighting: (key_intensity: -1.0),",
            "lighting.key_intensity: must be a finite number in [0, 10], found -1",
        ),
        (
            "lighting: (fill_direction: (0.0, 0.0, 0.0)),",
            "lighting.fill_direction: must be a direction, not zero",
        ),
        (
            "room: (size_m: (0.5, 3.0)),",
            "room.size_m: the floor (0.5 x 3 m) must hold the table (0.8 x 0.8 m)",
        ),
    ] {
        let err = extra(fields);
        assert!(err.contains(expected), "{fields}: {err}");
    }
    let err = refusal(|t| {
        t.replace(
            "friction: 0.6),\n",
            "friction: 0.6, texture: (pattern: Wood, scale_m: 0.0)),\n",
        )
    });
    assert!(
        err.contains("table.texture.scale_m: must be a finite number in (0, 10], found 0"),
        "{err}"
    );
    let err = refusal(|t| {
        t.replace(
            "colour: (0.8, 0.4, 0.2))",
            "colour: (0.8, 0.4, 0.2), texture: (pattern: Cloth, contrast: NaN))",
        )
    });
    assert!(
        err.contains("objects[0].texture.contrast: must be a finite number in [0, 1]"),
        "{err}"
    );
}

/// Each image's `hit` in a `cornell-eval --json` report, in its order.
fn image_hits(report: &serde_json::Value) -> Vec<bool> {
    report["images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["hit"].as_bool().unwrap())
        .collect()
}
