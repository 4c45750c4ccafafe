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
                // Both computed here (tests/it/common.rs), not with `grasp::jaccard`.
                (
                    crate::common::independent_jaccard(top, p),
                    crate::common::independent_angle_diff_deg(top.angle_rad, p.angle_rad),
                )
            })
            .collect();
        let hits: Vec<&(f64, f64)> = scored
            .iter()
            // The Cornell rule's thresholds, written here: Jaccard above 0.25, within 30 degrees.
            .filter(|(j, a)| *j > 0.25 && *a < 30.0)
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

    // The analytic predictor's hits on the four, pinned by hand from their overlays (looked at on
    // 2026-12-24): pcd0100's top rectangle lies across the remote at a positive's angle, a hit;
    // pcd0132's and pcd0154's lie on the cardboard box off the table's far corner, nowhere near
    // the object; pcd0165's lies on the brush's head, beside the handle's positives. The misses'
    // reasons, measured here from the files: every positive's centre over 150 px from the first
    // two's, and no positive reaching the third's columns (its plates span about 245-271 px across,
    // the handle's positives start at 279 px).
    let hits: Vec<bool> = images.iter().map(|i| i["hit"].as_bool().unwrap()).collect();
    assert_eq!(hits, [true, false, false, false], "the hand count");
    assert_eq!(report["hits"], 1);
    let centre = |g: &simgrasp::Grasp5| (g.x_px, g.y_px);
    let columns = |g: &simgrasp::Grasp5| {
        let xs: Vec<f64> = crate::common::corners(g).iter().map(|c| c.0).collect();
        (
            xs.iter().copied().fold(f64::INFINITY, f64::min),
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    for id in ["pcd0132", "pcd0154", "pcd0165"] {
        let entry = dataset.entries().iter().find(|e| e.name == id).unwrap();
        let top = simgrasp::cornell::read_rectangles(&out_dir.path().join(format!("{id}pred.txt")))
            .unwrap()
            .rectangles[0];
        for p in &entry.positives {
            if id == "pcd0165" {
                let (ours, theirs) = (columns(&top), columns(p));
                assert!(
                    ours.1 < theirs.0 || theirs.1 < ours.0,
                    "{id}: {ours:?} {theirs:?}"
                );
            } else {
                let ((x, y), (px, py)) = (centre(&top), centre(p));
                assert!(((x - px).powi(2) + (y - py).powi(2)).sqrt() > 150.0, "{id}");
            }
        }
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

/// The `center` predictor with an object-wise split, every figure derived by hand. No z.txt: the
/// folds are contiguous blocks of the sorted ids, 2 of the 4 each (pcd0100 and pcd0132, then
/// pcd0154 and pcd0165). The rectangle is 50 x 25 px at (319.5, 239.5), horizontal, so it spans
/// rows 227 to 252; every positive of the four label files lies below row 252 (read here), so no
/// Jaccard index is above 0: no hits. With no overlap anywhere the metric reports the positive of
/// smallest angle difference, which is computed here from each file's p0 -> p1.
#[test]
fn center_predictor_and_object_split_run() {
    let samples = bundled_samples();
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("report.json");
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
        "--json",
        path(&json),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("center") && table.contains("contiguous id blocks"),
        "{table}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["object_grouping"], "contiguous-ids");
    assert_eq!(
        report["folds"],
        serde_json::json!([
            {"accuracy": 0.0, "fold": 0, "hits": 0, "images": 2},
            {"accuracy": 0.0, "fold": 1, "hits": 0, "images": 2}
        ])
    );
    assert_eq!(report["hits"], 0);
    let images = report["images"].as_array().unwrap();
    assert_eq!(images.len(), 4);
    for (image, (id, fold)) in images.iter().zip([
        ("pcd0100", 0),
        ("pcd0132", 0),
        ("pcd0154", 1),
        ("pcd0165", 1),
    ]) {
        assert_eq!(image["id"], id);
        assert_eq!(image["fold"], fold, "{id}");
        // The label file read here: four "x y" lines a rectangle, NaN ones skipped.
        let text = std::fs::read_to_string(samples.join(format!("01/{id}cpos.txt"))).unwrap();
        let numbers: Vec<f64> = text
            .split_whitespace()
            .map(|w| w.parse::<f64>().unwrap())
            .collect();
        let mut smallest_deg = f64::INFINITY;
        for r in numbers
            .chunks(8)
            .filter(|r| r.iter().all(|v| v.is_finite()))
        {
            let top_row = r
                .iter()
                .skip(1)
                .step_by(2)
                .fold(f64::INFINITY, |a, &b| a.min(b));
            assert!(top_row > 252.0, "{id}: a positive reaches the centre rows");
            let angle = (-(r[3] - r[1])).atan2(r[2] - r[0]);
            smallest_deg = smallest_deg.min(crate::common::independent_angle_diff_deg(0.0, angle));
        }
        assert_eq!(image["hit"], false, "{id}");
        assert_eq!(image["iou"], 0.0, "{id}");
        let angle = image["angle_diff_deg"].as_f64().unwrap();
        assert!(
            (angle - smallest_deg).abs() < 1e-9,
            "{id}: {angle} vs {smallest_deg}"
        );
    }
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
    // mug.ron keeps the default trial: lift 0.20 m at 0.25 m/s, hold 1 s, dt 1/240 s, settle
    // 0.5 s, approach 0.06 m at 0.15 m/s, fingers at 0.08 m/s, slip threshold 0.02 m. The palm
    // rises the commanded 0.20 m and the mug with it, less what it slid down in the hand: rise +
    // slip = 0.20 m. The tolerance, 1 mm, covers the palm's tracking of its lifted target (the
    // record's last tool height below) and the slip's sideways part (under 0.5 mm of a 13 mm
    // slip changes its length by under 0.01 mm); a slip of 2 cm or more would not be a success.
    let lift = json["lift_height_m"].as_f64().unwrap();
    let slip = json["slip_m"].as_f64().unwrap();
    assert!((lift + slip - 0.20).abs() < 1e-3, "{lift} + {slip}");
    assert!(slip < 0.02, "{slip}");
    // Closed on the mug's body, 80 mm across (mug.ron), within the 0.5 mm a touch is counted at.
    let closed = json["closed_opening_m"].as_f64().unwrap();
    assert!((closed - 0.080).abs() < 5e-4, "{closed}");
    // Held still at the end: the two pads carry the 0.3 kg mug by friction (pad 1.0 and mug 0.6,
    // combined by the minimum): 2 x 0.6 x F >= 0.3 x 9.81, F >= 2.45 N. The peak is the largest
    // of the per-step readings the final one is the last of.
    let peak = json["peak_grip_force_n"].as_f64().unwrap();
    let last_grip = json["final_grip_force_n"].as_f64().unwrap();
    assert!(last_grip >= 0.3 * 9.81 / (2.0 * 0.6), "{last_grip}");
    assert!(peak >= last_grip, "{peak} < {last_grip}");
    // Steps: settle 0.5 s x 240 = 120, approach 0.06 / (0.15 / 240) = 96, the lift's 1.5 x 0.2 /
    // (0.25 / 240) = 288 and the hold's 240: 744, plus closing. Closing takes at least the 7.5 mm
    // each finger travels (0.095 m open to the 0.080 m body) at 0.08 / 240 m a step (23 steps)
    // and the 12 still steps that end it, and at most close_time_s 0.5 s (120 steps). The run
    // took 782 (38 closing; 781 at the softer contacts before 2026-12-25), the same in both runs
    // above.
    let steps = json["steps"].as_u64().unwrap();
    assert!((744 + 35..=744 + 120).contains(&steps), "{steps}");
    assert_eq!(steps, 782);
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&record)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // A sample at every step count divisible by 4 (60 a simulated second) after the 120
    // settling steps: 124, 128, ..., 780, which is 165.
    assert_eq!(lines.len(), 165);
    let phases: std::collections::BTreeSet<&str> =
        lines.iter().map(|l| l["phase"].as_str().unwrap()).collect();
    assert_eq!(phases, ["approach", "close", "hold", "lift"].into());
    // The record's own heights: the mug rose from where it stood at the first sample (step 124,
    // 4 steps after settling: it moves by micrometres) by the reported lift, and the tool ended
    // the commanded 0.20 m above the grasp's 0.78 m (within 0.5 mm).
    let z = |l: &serde_json::Value| l["objects"][0]["position_m"][2].as_f64().unwrap();
    let (first, last) = (&lines[0], lines.last().unwrap());
    assert!((z(last) - z(first) - lift).abs() < 1e-5, "{lift}");
    let tool_z = last["tool"]["position_m"][2].as_f64().unwrap();
    assert!((tool_z - (0.78 + 0.20)).abs() < 5e-4, "{tool_z}");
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
    // mug.ron's tilted camera, copied from the file by hand.
    for (key, value) in [
        ("width", 640.0),
        ("height", 480.0),
        ("fx", 525.0),
        ("fy", 525.0),
        ("cx", 319.5),
        ("cy", 239.5),
        ("near_m", 0.1),
        ("far_m", 3.0),
    ] {
        assert_eq!(camera[key].as_f64(), Some(value), "{key}");
    }
    // Its pose from LookAt(eye (0, -0.45, 1.35), target (0, 0, 0.72)), world up +Z, as OpenCV
    // axes: z along (0, 0.45, -0.63) / 0.7742, x = +X (the view has no sideways part), y = z x x.
    let m = camera["world_from_camera"].as_array().unwrap();
    assert_eq!(m.len(), 4);
    assert_eq!(m[3], serde_json::json!([0.0, 0.0, 0.0, 1.0]));
    let at = |r: usize, c: usize| m[r][c].as_f64().unwrap();
    let norm = 0.45f64.hypot(0.63);
    let (zy, zz) = (0.45 / norm, -0.63 / norm);
    let expected = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, zz, zy, -0.45],
        [0.0, -zy, zz, 1.35],
    ];
    for (r, row) in expected.iter().enumerate() {
        for (c, want) in row.iter().enumerate() {
            assert!(
                (at(r, c) - want).abs() < 1e-9,
                "[{r}][{c}] {} vs {want}",
                at(r, c)
            );
        }
    }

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
    // box.ron's top camera looks straight down from 1.32 m at the box's centre, on its axis: the
    // box's top (0.82 m) is 0.50 m away at the image centre, and 0.05 x 525 / 0.50 = 52.5 px
    // wide.
    let pair_depth =
        simgrasp::perception::depth_tiff::read_depth_tiff(&cornell.path().join("pcd0100d.tiff"))
            .unwrap();
    assert!(
        (pair_depth.get(320, 240) - 0.50).abs() < 1e-4,
        "{}",
        pair_depth.get(320, 240)
    );
    let json = dir.path().join("pair.json");
    let eval = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(cornell.path()),
        "--json",
        path(&json),
    ]);
    assert!(eval.status.success(), "{}", stderr(&eval));
    assert!(
        String::from_utf8_lossy(&eval.stdout).contains("1 images"),
        "{}",
        String::from_utf8_lossy(&eval.stdout)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["images_scored"], 1);
    assert_eq!(report["labels"]["positive"], 1);
    // The top prediction sits on the box (its image centre is the principal point) and opens
    // wider than the box's 52.5 px; scored here against the label written above (40 x 20 px at
    // (320, 240), closing along x).
    let image = &report["images"][0];
    let top: Grasp5 = serde_json::from_value(image["top"].clone()).unwrap();
    assert!(
        (top.x_px - 319.5).abs() < 0.5 && (top.y_px - 239.5).abs() < 0.5,
        "{top:?}"
    );
    assert!(top.opening_px > 52.5, "{top:?}");
    let label = Grasp5::new(320.0, 240.0, 0.0, 40.0, 20.0);
    let iou = crate::common::independent_jaccard(&top, &label);
    let angle = crate::common::independent_angle_diff_deg(top.angle_rad, 0.0);
    assert!(
        (image["iou"].as_f64().unwrap() - iou).abs() < 1e-9,
        "{image}"
    );
    assert!(
        (image["angle_diff_deg"].as_f64().unwrap() - angle).abs() < 1e-9,
        "{image}"
    );
    assert_eq!(image["hit"], iou > 0.25 && angle < 30.0, "{image}");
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

#[test]
fn a_bench_ceiling_refuses_a_predictor_and_a_zero_count() {
    let refused: [(&[&str], &[&str]); 3] = [
        (
            &["--ceiling", "5", "--predictor", "analytic"],
            &["cannot be used with --ceiling", "--predictor"],
        ),
        (
            &["--ceiling", "5", "--model", "models/ggcnn-synth"],
            &["cannot be used with --ceiling", "--model"],
        ),
        (&["--ceiling", "0"], &["--ceiling"]),
    ];
    for (flags, needles) in refused {
        let mut args = vec![
            "bench",
            "--scenario",
            "isolated",
            "--objects",
            "/nonexistent/objects",
        ];
        args.extend_from_slice(flags);
        assert_bad_input(&args, needles);
    }
}
