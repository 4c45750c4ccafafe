//! The command line as a user meets it: help, the main job on the bundled samples, its files, and
//! exit code 2 with a message naming the file and line for bad input.

use crate::common::{bundled_samples, path, simgrasp, write_png, write_sample};
use simgrasp::Grasp5;
use std::path::Path;
use std::process::{Command, Output};

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn help_explains_the_commands() {
    let top = simgrasp(&["--help"]);
    assert!(top.status.success());
    let text = String::from_utf8_lossy(&top.stdout);
    let mut commands = vec![
        "cornell-eval",
        "trial",
        "render",
        "batch",
        "merge",
        "ceiling",
        "synth",
        "info",
    ];
    // The learned predictors' commands exist in builds with libtorch only.
    if cfg!(feature = "torch") {
        commands.extend(["train", "predict"]);
    } else {
        assert!(
            !text.contains("\n  train ") && !text.contains("\n  predict "),
            "{text}"
        );
    }
    for command in commands {
        assert!(text.contains(command), "{command} missing from:\n{text}");
        let sub = simgrasp(&[command, "--help"]);
        assert!(sub.status.success(), "{command} --help");
    }
    // --model is offered where a learned predictor can run, and only there.
    let batch = String::from_utf8_lossy(&simgrasp(&["batch", "--help"]).stdout).into_owned();
    assert_eq!(
        batch.contains("--model"),
        cfg!(feature = "torch"),
        "{batch}"
    );
    let sub = simgrasp(&["cornell-eval", "--help"]);
    let text = String::from_utf8_lossy(&sub.stdout);
    for flag in [
        "--dataset",
        "--split",
        "--folds",
        "--seed",
        "--predictor",
        "--predictions",
        "--top",
        "--out",
        "--json",
    ] {
        assert!(text.contains(flag), "{flag} missing from:\n{text}");
    }
    assert!(text.contains("30 degrees"), "{text}");
}

#[test]
fn info_reports_libtorch_and_the_renderers_driver() {
    let out = simgrasp(&["info"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("simgrasp ") && text.contains("libtorch"),
        "{text}"
    );
    // The same adapter this process opens, with its driver's name and version.
    let a = simgrasp::perception::render::Renderer::shared()
        .unwrap()
        .adapter();
    assert!(!a.driver.is_empty());
    let line = format!(
        "renderer: {} ({}, {}; {})",
        a.name, a.backend, a.device_type, a.driver
    );
    assert!(text.lines().any(|l| l == line), "{line:?} not in:\n{text}");
}

#[test]
fn cornell_eval_writes_predictions_overlays_and_json() {
    let out_dir = tempfile::tempdir().unwrap();
    let json = out_dir.path().join("report-copy.json");
    let samples = bundled_samples();
    let out = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&samples),
        "--out",
        path(out_dir.path()),
        "--json",
        path(&json),
        "--top",
        "2",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("fold accuracy") && table.contains("analytic"),
        "{table}"
    );
    for id in ["pcd0100", "pcd0132", "pcd0154", "pcd0165"] {
        let pred = out_dir.path().join(format!("{id}pred.txt"));
        let text = std::fs::read_to_string(&pred).unwrap();
        assert!(
            !text.is_empty(),
            "{id}: the analytic predictor found nothing"
        );
        assert_eq!(text.lines().count() % 4, 0);
    }
    let overlays = std::fs::read_dir(out_dir.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with("overlay.png")
        })
        .count();
    assert_eq!(overlays, 4);
    let sheet = image::open(out_dir.path().join("overlays.png")).unwrap();
    assert!(sheet.width() > 640);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let same: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.path().join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["accuracy"], same["accuracy"]);
    assert_eq!(report["images_scored"], 4);
    assert_eq!(report["top_k"], 2);
    assert_eq!(report["labels"]["dropped_non_finite"], 1);
    assert_eq!(report["folds"].as_array().unwrap().len(), 5);
    let images = report["images"].as_array().unwrap();
    assert_eq!(images.len(), 4);
    assert_eq!(images[0]["id"], "pcd0100");
    // Each image's iou and angle, computed again from the written predictions and the labels:
    // the top prediction against the positives it hits (the best of them), else all positives.
    let dataset = simgrasp::cornell::Dataset::open(&samples).unwrap();
    for image in images {
        let id = image["id"].as_str().unwrap();
        let entry = dataset.entries().iter().find(|e| e.name == id).unwrap();
        let predictions =
            simgrasp::cornell::read_rectangles(&out_dir.path().join(format!("{id}pred.txt")))
                .unwrap()
                .rectangles;
        let top = &predictions[0];
        let scored: Vec<(f64, f64)> = entry
            .positives
            .iter()
            .map(|p| {
                let angle = simgrasp::grasp::angle_difference_rad(top.angle_rad, p.angle_rad);
                (simgrasp::grasp::jaccard(top, p), angle.to_degrees())
            })
            .collect();
        let hits: Vec<&(f64, f64)> = scored
            .iter()
            .filter(|(j, a)| {
                *j > simgrasp::grasp::JACCARD_THRESHOLD && *a < simgrasp::grasp::ANGLE_TOLERANCE_DEG
            })
            .collect();
        let pool: Vec<&(f64, f64)> = if hits.is_empty() {
            scored.iter().collect()
        } else {
            hits
        };
        // Highest Jaccard; among equal ones (no overlap at all: 0) the smallest angle, then the
        // first in the file.
        let best = pool
            .iter()
            .fold(None::<&&(f64, f64)>, |b, c| match b {
                Some(b) if (c.0, -c.1) <= (b.0, -b.1) => Some(b),
                _ => Some(c),
            })
            .unwrap();
        let iou = image["iou"].as_f64().unwrap();
        let angle = image["angle_diff_deg"].as_f64().unwrap();
        // The files hold vertices to a thousandth of a pixel: each moves by at most 0.0005 px,
        // which changes a 40 x 20 px rectangle's areas by at most about perimeter x 0.0005 =
        // 0.06 px^2 of 800 (1e-4 of the Jaccard) and its angle by about 0.0005 / 20 rad (0.0015
        // degrees).
        assert!((iou - best.0).abs() < 1e-4, "{id}: iou {iou} vs {}", best.0);
        assert!(
            (angle - best.1).abs() < 0.01,
            "{id}: angle {angle} vs {}",
            best.1
        );
    }

    // The run's own predictions, scored back, give the same hits (the report goes outside the
    // folder --predictions reads: an output inside an input folder is refused).
    let rescored_dir = tempfile::tempdir().unwrap();
    let json = rescored_dir.path().join("rescored.json");
    let again = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&samples),
        "--predictions",
        path(out_dir.path()),
        "--top",
        "2",
        "--json",
        path(&json),
    ]);
    assert!(again.status.success(), "{}", stderr(&again));
    let rescored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(rescored["accuracy"], report["accuracy"]);
    assert!(rescored["fps"].is_null());
}

#[test]
fn center_predictor_and_object_split_run() {
    let samples = bundled_samples();
    let out = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&samples),
        "--predictor",
        "center",
        "--split",
        "object",
        "--folds",
        "2",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("center") && table.contains("contiguous id blocks"),
        "{table}"
    );
}

fn assert_bad_input(args: &[&str], needles: &[&str]) {
    let out = simgrasp(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    let message = stderr(&out);
    assert!(!message.contains("panicked"), "{message}");
    for needle in needles {
        assert!(message.contains(needle), "{needle:?} not in: {message}");
    }
}

#[test]
fn bad_input_exits_2_naming_the_file_and_line() {
    assert_bad_input(
        &["cornell-eval", "--dataset", "/nonexistent/cornell"],
        &["/nonexistent/cornell", "no such folder"],
    );

    let empty = tempfile::tempdir().unwrap();
    assert_bad_input(
        &["cornell-eval", "--dataset", path(empty.path())],
        &["no images found"],
    );

    let dir = tempfile::tempdir().unwrap();
    write_sample(
        dir.path(),
        100,
        40,
        30,
        &[Grasp5::new(20.0, 15.0, 0.0, 10.0, 5.0)],
    );
    std::fs::write(
        dir.path().join("pcd0100cpos.txt"),
        "10 10\n20 ten\n20 20\n10 20\n",
    )
    .unwrap();
    assert_bad_input(
        &["cornell-eval", "--dataset", path(dir.path())],
        &["pcd0100cpos.txt:2:", "`ten`", "not a number"],
    );

    let dir = tempfile::tempdir().unwrap();
    write_sample(dir.path(), 100, 40, 30, &[]);
    write_png(&dir.path().join("pcd0100r.png"), 40, 31);
    assert_bad_input(
        &["cornell-eval", "--dataset", path(dir.path())],
        &["pcd0100r.png is 40x31", "pcd0100d.tiff is 40x30"],
    );

    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("pcd0100r.png"), 8, 6);
    std::fs::write(dir.path().join("pcd0100cpos.txt"), "").unwrap();
    std::fs::write(
        dir.path().join("pcd0100.txt"),
        "this is not a point cloud\n",
    )
    .unwrap();
    assert_bad_input(
        &["cornell-eval", "--dataset", path(dir.path())],
        &["pcd0100.txt:1:", "PCD"],
    );

    let samples = bundled_samples();
    assert_bad_input(
        &["cornell-eval", "--dataset", path(&samples), "--top", "0"],
        &["--top"],
    );
    assert_bad_input(
        &[
            "cornell-eval",
            "--dataset",
            path(&samples),
            "--predictor",
            "center",
            "--predictions",
            "x",
        ],
        &["cannot be used with"],
    );
    assert_bad_input(
        &[
            "cornell-eval",
            "--dataset",
            path(&samples),
            "--predictions",
            "/nonexistent/preds",
        ],
        &["/nonexistent/preds"],
    );

    let preds = tempfile::tempdir().unwrap();
    std::fs::write(preds.path().join("pcd0100pred.txt"), "1 1\n2 2\n3 3\n").unwrap();
    assert_bad_input(
        &[
            "cornell-eval",
            "--dataset",
            path(&samples),
            "--predictions",
            path(preds.path()),
        ],
        &["pcd0100pred.txt:1:", "3 vertex line"],
    );
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn trial_runs_a_reference_and_writes_identical_json_twice() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    let record = dir.path().join("record.jsonl");
    let mug = scene("mug.ron");
    let out = simgrasp(&[
        "trial",
        "--scene",
        &mug,
        "--reference",
        "around_the_body",
        "--json",
        path(&a),
        "--record",
        path(&record),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("outcome: success") && text.contains("as expected"),
        "{text}"
    );
    let out = simgrasp(&[
        "trial",
        "--scene",
        &mug,
        "--reference",
        "around_the_body",
        "--json",
        path(&b),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (ja, jb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ja, jb, "two runs must write the same bytes");
    let json: serde_json::Value = serde_json::from_slice(&ja).unwrap();
    assert_eq!(json["scene"], "mug");
    assert_eq!(json["outcome"], "success");
    assert_eq!(json["success"], true);
    assert!(json["lift_height_m"].as_f64().unwrap() > 0.15);
    for key in ["slip_m", "peak_grip_force_n", "final_grip_force_n", "steps"] {
        assert!(json[key].is_number(), "{key}");
    }
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&record)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() > 100, "{}", lines.len());
    let phases: std::collections::BTreeSet<&str> =
        lines.iter().map(|l| l["phase"].as_str().unwrap()).collect();
    assert_eq!(phases, ["approach", "close", "hold", "lift"].into());
    let last = lines.last().unwrap();
    assert!(last["objects"][0]["position_m"][2].as_f64().unwrap() > 0.85);
}

#[test]
fn trial_takes_grasps_in_both_forms_and_exits_0_whatever_the_outcome() {
    let bx = scene("box.ron");
    let rpy = simgrasp(&[
        "trial",
        "--scene",
        &bx,
        "--grasp",
        "0,0,0.79,3.141592653589793,0,0,0.08",
    ]);
    assert!(rpy.status.success(), "{}", stderr(&rpy));
    assert!(String::from_utf8_lossy(&rpy.stdout).contains("outcome: success"));
    // The same pose as a quaternion (a half turn about X: qx = 1).
    let quat = simgrasp(&[
        "trial",
        "--scene",
        &bx,
        "--grasp-quat",
        "0,0,0.79,1,0,0,0,0.08",
    ]);
    assert!(quat.status.success(), "{}", stderr(&quat));
    assert!(String::from_utf8_lossy(&quat.stdout).contains("outcome: success"));
    let missed = simgrasp(&[
        "trial",
        "--scene",
        &bx,
        "--grasp",
        "-0.2,0,0.79,3.14159,0,0,0.08",
    ]);
    assert_eq!(missed.status.code(), Some(0), "{}", stderr(&missed));
    assert!(String::from_utf8_lossy(&missed.stdout).contains("outcome: missed"));
}

#[test]
fn trial_bad_input_exits_2() {
    let bx = scene("box.ron");
    assert_bad_input(
        &["trial", "--scene", &bx, "--grasp", "0,0,0.79"],
        &["--grasp", "expected 7 numbers"],
    );
    assert_bad_input(
        &["trial", "--scene", &bx, "--reference", "nope"],
        &["no reference grasp `nope`", "top_down_centre"],
    );
    assert_bad_input(
        &[
            "trial",
            "--scene",
            "/nonexistent/scene.ron",
            "--reference",
            "x",
        ],
        &["/nonexistent/scene.ron"],
    );
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.ron");
    std::fs::write(&broken, "Scene(\n  name: 3,\n)\n").unwrap();
    assert_bad_input(
        &["trial", "--scene", path(&broken), "--reference", "x"],
        &["broken.ron:2:"],
    );
    // A seed without a perturbation seeds nothing; policies are named choices; a recording needs
    // a given grasp; a view the scene lacks is named.
    assert_bad_input(
        &[
            "trial",
            "--scene",
            &bx,
            "--reference",
            "top_down_centre",
            "--seed",
            "3",
        ],
        &["--perturb"],
    );
    assert_bad_input(
        &["trial", "--scene", &bx, "--perturb", "wild"],
        &["wild", "none", "standard"],
    );
    assert_bad_input(
        &[
            "trial",
            "--scene",
            &bx,
            "--record",
            path(&dir.path().join("r.jsonl")),
        ],
        &["--record"],
    );
    assert_bad_input(
        &[
            "batch",
            "--scenes",
            &bx,
            "--results",
            "r.jsonl",
            "--shard",
            "3/2",
        ],
        &["3/2", "I/N"],
    );
    // An output path that cannot be written is refused before the trial runs, naming it.
    assert_bad_input(
        &[
            "trial",
            "--scene",
            &bx,
            "--reference",
            "top_down_centre",
            "--record",
            path(&dir.path().join("broken.ron/r.jsonl")),
        ],
        &["broken.ron/r.jsonl", "does not exist"],
    );
}

#[test]
fn render_writes_the_four_files_and_the_cornell_pair() {
    let dir = tempfile::tempdir().unwrap();
    let out = simgrasp(&[
        "render",
        "--scene",
        &scene("mug.ron"),
        "--view",
        "tilted",
        "--out",
        path(dir.path()),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let rgb = image::open(dir.path().join("rgb.png")).unwrap();
    assert_eq!((rgb.width(), rgb.height()), (640, 480));
    let depth =
        simgrasp::perception::depth_tiff::read_depth_tiff(&dir.path().join("depth.tiff")).unwrap();
    // The table, and beyond it the room's floor: from the tilted view (0.63 m above the table,
    // looking 54 degrees down) the top corners' rays meet the floor 2.46 m along, inside the
    // 4 m room and the 3 m far plane, so every pixel reads.
    assert_eq!(depth.valid_count(), 640 * 480);
    assert!((depth.get(0, 0) - 2.46).abs() < 0.02, "{}", depth.get(0, 0));
    let mm = image::open(dir.path().join("depth.png"))
        .unwrap()
        .into_luma16();
    let (cx, cy) = (320, 300);
    assert_eq!(
        i32::from(mm.get_pixel(cx, cy)[0]),
        (depth.get(cx, cy) * 1000.0).round() as i32
    );
    let camera: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("camera.json")).unwrap())
            .unwrap();
    for key in ["width", "height", "fx", "fy", "cx", "cy", "near_m", "far_m"] {
        assert!(camera[key].is_number(), "{key}");
    }
    assert_eq!(camera["world_from_camera"].as_array().unwrap().len(), 4);
    assert_eq!(
        camera["world_from_camera"][3],
        serde_json::json!([0.0, 0.0, 0.0, 1.0])
    );

    // The Cornell pair, scored by cornell-eval beside a hand-written label file.
    let cornell = tempfile::tempdir().unwrap();
    let out = simgrasp(&[
        "render",
        "--scene",
        &scene("box.ron"),
        "--out",
        path(cornell.path()),
        "--cornell-id",
        "100",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    std::fs::write(
        cornell.path().join("pcd0100cpos.txt"),
        "300 250\n340 250\n340 230\n300 230\n",
    )
    .unwrap();
    let eval = simgrasp(&["cornell-eval", "--dataset", path(cornell.path())]);
    assert!(eval.status.success(), "{}", stderr(&eval));
    assert!(
        String::from_utf8_lossy(&eval.stdout).contains("1 images"),
        "{}",
        String::from_utf8_lossy(&eval.stdout)
    );
}

#[test]
fn sensor_models_are_seeded_in_render_and_trial() {
    let (a, b, c, ideal) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    // `--depth-noise` is the old name of `--depth-sensor`.
    for (dir, depth_flag, seed) in [
        (&a, "--depth-noise", "1"),
        (&b, "--depth-sensor", "1"),
        (&c, "--depth-sensor", "2"),
    ] {
        let out = simgrasp(&[
            "render",
            "--scene",
            &scene("ball.ron"),
            "--out",
            path(dir.path()),
            depth_flag,
            "--rgb-sensor",
            "--seed",
            seed,
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let out = simgrasp(&[
        "render",
        "--scene",
        &scene("ball.ron"),
        "--out",
        path(ideal.path()),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let read = |d: &tempfile::TempDir, f: &str| std::fs::read(d.path().join(f)).unwrap();
    for file in ["depth.tiff", "rgb.png"] {
        assert_eq!(read(&a, file), read(&b, file), "{file}: same seed");
        assert_ne!(read(&a, file), read(&c, file), "{file}: another seed");
        assert_ne!(read(&a, file), read(&ideal, file), "{file}: as rendered");
    }
    assert_bad_input(
        &[
            "render",
            "--scene",
            &scene("ball.ron"),
            "--out",
            path(a.path()),
            "--seed",
            "3",
        ],
        &["--depth-sensor"],
    );
    // The loop's predictor sees the modelled image: the trial writes it.
    let noisy = tempfile::tempdir().unwrap();
    let out = simgrasp(&[
        "trial",
        "--scene",
        &scene("ball.ron"),
        "--out",
        path(noisy.path()),
        "--depth-sensor",
        "--rgb-sensor",
        "--sensor-seed",
        "1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // The trial's scene is render's default view unperturbed: the same image as render's seed 1.
    assert_eq!(read(&noisy, "rgb.png"), read(&a, "rgb.png"));
    assert_eq!(read(&noisy, "depth.tiff"), read(&a, "depth.tiff"));
}

#[test]
fn gl_fallback_renders_the_same_scene_and_no_adapter_says_what_to_install() {
    let (vk, gl) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let clutter = scene("clutter.ron");
    let run = |dir: &tempfile::TempDir, backend: &str| {
        Command::new(env!("CARGO_BIN_EXE_simgrasp"))
            .args(["render", "--scene", &clutter, "--out", path(dir.path())])
            .env("SIMGRASP_RENDER_BACKEND", backend)
            .output()
            .unwrap()
    };
    let out = run(&vk, "vulkan");
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(&gl, "gl");
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("(Gl,"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let read = |d: &tempfile::TempDir| {
        simgrasp::perception::depth_tiff::read_depth_tiff(&d.path().join("depth.tiff")).unwrap()
    };
    let (a, b) = (read(&vk), read(&gl));
    let differ = a
        .as_slice()
        .iter()
        .zip(b.as_slice())
        .filter(|(x, y)| {
            x.is_finite() != y.is_finite() || (x.is_finite() && (*x - *y).abs() > 1e-4)
        })
        .count();
    // Rasterisation rules may differ on a few silhouette pixels, never in the depth of a surface.
    assert!(differ < 200, "{differ} pixels differ between Vulkan and GL");
    // The colour images are the same: lavapipe and llvmpipe share Mesa's rasteriser and run the
    // same shader, so no pixel may differ by more than 2 of 255 levels in any channel (measured:
    // none differs at all on the clutter scene).
    let colour = |d: &tempfile::TempDir| image::open(d.path().join("rgb.png")).unwrap().to_rgb8();
    let (a, b) = (colour(&vk), colour(&gl));
    assert_eq!(a.dimensions(), b.dimensions());
    let differ = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 2))
        .count();
    assert_eq!(
        differ, 0,
        "{differ} colour pixels differ between Vulkan and GL"
    );

    let none = Command::new(env!("CARGO_BIN_EXE_simgrasp"))
        .args(["render", "--scene", &clutter, "--out", path(vk.path())])
        .env("SIMGRASP_RENDER_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .output()
        .unwrap();
    assert_eq!(none.status.code(), Some(1));
    let message = stderr(&none);
    assert!(
        message.contains("no graphics adapter") && message.contains("mesa-vulkan-drivers"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");
}

/// The README's main job: `trial --scene scenes/mug.ron` runs the committed learned predictor with
/// a screen of five. Its best rectangle on the mug as written is a few pixels narrower than the
/// 80 mm body, so the projection refuses it; the next is the same rectangle opened to the widest
/// the gripper executes (the URDF's two 50 mm finger travels, less the 1 mm the widening leaves),
/// and that one lifts the mug.
#[cfg(feature = "torch")]
#[test]
fn the_main_job_screens_the_learned_predictors_rectangles_and_lifts_the_mug() {
    let dir = tempfile::tempdir().unwrap();
    let mug = scene("mug.ron");
    let run = |name: &str, more: &[&str]| {
        let json = dir.path().join(name);
        let mut args = vec!["trial", "--scene", &mug, "--json", path(&json)];
        args.extend_from_slice(more);
        let out = simgrasp(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let default = run("default.json", &[]);
    assert_eq!(
        default,
        run(
            "explicit.json",
            &["--predictor", "learned", "--screen", "5"]
        )
    );
    assert_eq!(default["predictor"], "ggcnn-rgbd:ggcnn-rgbd-synth");
    assert_eq!(default["lifted"], true);
    let tried = &default["attempts"][0];
    assert_eq!(tried["rank"], 2);
    let refused = tried["screened"].as_array().unwrap();
    assert_eq!(refused.len(), 1);
    assert_eq!(refused[0]["rank"], 1);
    assert_eq!(refused[0]["rejection"]["kind"], "jaws_blocked");
    let (narrow, wide) = (&refused[0]["rectangle"], &tried["rectangle"]);
    for key in ["x_px", "y_px", "angle_rad", "plate_px"] {
        assert_eq!(narrow[key], wide[key], "{key}");
    }
    assert!(wide["opening_px"].as_f64() > narrow["opening_px"].as_f64());
    let opening_m = tried["projection"]["pose"]["opening_m"].as_f64().unwrap();
    assert!((opening_m - 0.099).abs() < 5e-4, "{opening_m}");
}

/// The default predictor's checkpoint is found in the tree the binary runs from (a checkout, or
/// deploy/Dockerfile's image) before the tree it was built from: a copy of the binary beside a
/// broken copy of the checkpoint reads that copy, and says so (exit 2).
#[cfg(feature = "torch")]
#[test]
fn the_learned_checkpoint_is_looked_for_beside_the_binary_first() {
    let root = tempfile::tempdir().unwrap();
    let bin_dir = root.path().join("target/release");
    let model = root.path().join("models/ggcnn-rgbd-synth");
    std::fs::create_dir_all(&bin_dir).unwrap();
    std::fs::create_dir_all(&model).unwrap();
    let bin = bin_dir.join("simgrasp");
    std::fs::copy(env!("CARGO_BIN_EXE_simgrasp"), &bin).unwrap();
    std::fs::write(model.join("checkpoint.json"), "{ not json").unwrap();
    let out = Command::new(&bin)
        .args(["trial", "--scene", &scene("mug.ron")])
        .output()
        .unwrap();
    let message = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{message}");
    assert!(message.contains(path(&model)), "{message}");
    assert!(!message.contains("panicked"), "{message}");
}

#[test]
fn trial_without_a_grasp_runs_the_whole_loop() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("loop.json");
    let out = simgrasp(&[
        "trial",
        "--scene",
        &scene("box.ron"),
        "--predictor",
        "analytic",
        "--top",
        "2",
        "--out",
        path(dir.path()),
        "--json",
        path(&json),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("#1: rectangle")
            && text.contains("#2: rectangle")
            && text.contains("lifted: yes"),
        "{text}"
    );
    for file in [
        "rgb.png",
        "depth.tiff",
        "depth.png",
        "camera.json",
        "overlay.png",
        "height_1.png",
        "height_2.png",
        "trial.json",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} missing");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["lifted"], true);
    assert_eq!(report["predictor"], "analytic");
    let first = &report["attempts"][0];
    assert_eq!(first["rank"], 1);
    assert_eq!(first["trial"]["outcome"], "success");
    // The projected grasp reruns alone, through --grasp-quat, to the same outcome and figures.
    let g = &first["projection"]["pose"];
    let p = g["position_m"].as_array().unwrap();
    let q = g["orientation_xyzw"].as_array().unwrap();
    let text = format!(
        "{},{},{},{},{},{},{},{}",
        p[0], p[1], p[2], q[0], q[1], q[2], q[3], g["opening_m"]
    );
    let single = dir.path().join("single.json");
    let again = simgrasp(&[
        "trial",
        "--scene",
        &scene("box.ron"),
        "--grasp-quat",
        &text,
        "--json",
        path(&single),
    ]);
    assert!(again.status.success(), "{}", stderr(&again));
    let rerun: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&single).unwrap()).unwrap();
    for key in [
        "outcome",
        "lift_height_m",
        "slip_m",
        "final_grip_force_n",
        "steps",
    ] {
        assert_eq!(rerun[key], first["trial"][key], "{key}");
    }
    assert_bad_input(
        &[
            "trial",
            "--scene",
            &scene("box.ron"),
            "--reference",
            "top_down_centre",
            "--top",
            "2",
        ],
        &["cannot be used with"],
    );
}
