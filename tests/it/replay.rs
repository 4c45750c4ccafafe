//! Replays (`trial --video`, `trial --out`, `batch --videos`), the batch report page checked in
//! headless Chromium, and (with the `rerun` feature) Rerun recordings read back with Rerun's own
//! decoder.

use crate::common::{path, simgrasp};
use simgrasp::gripper::GripperModel;
use simgrasp::replay::{ReplayViews, ViewKind, frame_samples, render_replay};
use simgrasp::scene::load_scene;
use simgrasp::sim::{Shown, Trial, TrialMeshes, TrialSample};
use std::path::Path;

fn manifest(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The box's `top_down_centre` reference trial, recorded.
fn box_trial() -> (
    simgrasp::scene::LoadedScene,
    GripperModel,
    simgrasp::Pose7,
    simgrasp::sim::TrialResult,
    Vec<TrialSample>,
) {
    let scene = load_scene(&manifest("scenes/box.ron")).unwrap();
    let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
    let grasp = scene.reference("top_down_centre").unwrap().pose.pose7();
    let mut samples = Vec::new();
    let mut sink = |s| samples.push(s);
    let result = Trial::new(&scene, &gripper)
        .run(&grasp, Some(&mut sink))
        .unwrap();
    (scene, gripper, grasp, result, samples)
}

/// Decoded GIF frames, composited over each other as a viewer shows them.
fn gif_frames(bytes: &[u8]) -> Vec<image::RgbImage> {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(bytes).unwrap();
    let mut canvas = image::RgbImage::new(u32::from(decoder.width()), u32::from(decoder.height()));
    let mut frames = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        for y in 0..u32::from(f.height) {
            for x in 0..u32::from(f.width) {
                let i = ((y * u32::from(f.width) + x) * 4) as usize;
                if f.buffer[i + 3] > 0 {
                    let p = image::Rgb([f.buffer[i], f.buffer[i + 1], f.buffer[i + 2]]);
                    canvas.put_pixel(x + u32::from(f.left), y + u32::from(f.top), p);
                }
            }
        }
        frames.push(canvas.clone());
    }
    frames
}

/// Pixels where two renders differ.
fn differing(a: &image::RgbImage, b: &image::RgbImage) -> Vec<(u32, u32)> {
    a.enumerate_pixels()
        .filter(|(x, y, p)| b.get_pixel(*x, *y) != *p)
        .map(|(x, y, _)| (x, y))
        .collect()
}

#[test]
fn the_box_replay_has_a_frame_per_thirtieth_and_shows_the_gripper_and_the_lift() {
    let (scene, gripper, grasp, result, samples) = box_trial();
    assert!(result.success, "{}", result.reason);
    // Samples every 4 steps of 1/240 s (1/60 s) after the settle; a frame every second sample.
    let t = &scene.scene.trial;
    let settle_steps = (t.settle_s / t.dt_s).round() as usize;
    let record_every = ((1.0 / 60.0) / t.dt_s).round() as usize;
    let sample_count = (result.steps - settle_steps) / record_every;
    assert_eq!(samples.len(), sample_count);
    let expected_frames = sample_count.div_ceil(2);
    let meshes = TrialMeshes::new(&scene, &gripper).unwrap();
    let replay = render_replay(&meshes, &scene, &samples, &grasp, 0).unwrap();
    assert_eq!(replay.frames.len(), expected_frames);
    assert_eq!(frame_samples(&samples).len(), expected_frames);
    // Two 320 x 240 views side by side under the caption strip.
    assert_eq!(replay.frames[0].dimensions(), (640, 240 + 22));
    let decoded = gif_frames(&replay.gif().unwrap());
    assert_eq!(decoded.len(), expected_frames);

    let views = ReplayViews::new(&meshes, &scene, &samples, &grasp, 0);
    let (first, last) = (&samples[0], samples.last().unwrap());
    let render = |s: &TrialSample, objects: bool, gripper: bool| {
        views
            .render(s, ViewKind::Side, Shown { objects, gripper })
            .unwrap()
            .rgb
    };
    // The gripper is in the side view: the same view without it differs over many pixels.
    let with = render(last, true, true);
    let without = render(last, true, false);
    let gripper_px = differing(&with, &without).len();
    assert!(gripper_px > 2000, "{gripper_px}");
    // The object is higher in the last frame: its pixels (where the view with it differs from
    // the view without it) move up the image by about the projected rise of its centre.
    let object_rows = |s: &TrialSample| {
        let px = differing(&render(s, true, false), &render(s, false, false));
        assert!(px.len() > 500, "{}", px.len());
        px.iter().map(|p| f64::from(p.1)).sum::<f64>() / px.len() as f64
    };
    let (v_first, v_last) = (object_rows(first), object_rows(last));
    let camera = views.camera(ViewKind::Side);
    let centre = |s: &TrialSample| nalgebra::Point3::from(s.objects[0].position_m);
    let projected_shift = camera.project_world(&centre(first)).unwrap().1
        - camera.project_world(&centre(last)).unwrap().1;
    assert!(projected_shift > 20.0, "{projected_shift}");
    let shift = v_first - v_last;
    assert!(
        (shift - projected_shift).abs() < 0.25 * projected_shift,
        "the object's pixels rose {shift:.1} px, its centre's projection {projected_shift:.1} px"
    );
}

#[test]
fn trial_writes_its_replay_with_video_and_with_out() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("box.gif");
    let out = simgrasp(&[
        "trial",
        "--scene",
        path(&manifest("scenes/box.ron")),
        "--reference",
        "top_down_centre",
        "--video",
        path(&video),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, _, _, _, samples) = box_trial();
    assert_eq!(
        gif_frames(&std::fs::read(&video).unwrap()).len(),
        samples.len().div_ceil(2)
    );
    let loop_dir = dir.path().join("loop");
    let out = simgrasp(&[
        "trial",
        "--scene",
        path(&manifest("scenes/box.ron")),
        "--out",
        path(&loop_dir),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(loop_dir.join("trial.json")).unwrap())
            .unwrap();
    // One replay per attempt that ran a trial, and none for the others.
    for a in report["attempts"].as_array().unwrap() {
        let gif = loop_dir.join(format!("replay_{}.gif", a["rank"]));
        assert_eq!(gif.exists(), !a["trial"].is_null(), "{}", gif.display());
    }
    assert!(loop_dir.join("replay_1.gif").exists());
}

/// Loads `page` in headless Chromium and returns the `<html>` element's self-check attributes.
fn chromium_check(page: &Path) -> std::collections::BTreeMap<String, String> {
    let browser = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            std::process::Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
        .expect("headless Chromium is needed for this test: run scripts/setup.sh (it installs Debian's chromium)");
    let profile = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--virtual-time-budget=5000",
            &format!("--user-data-dir={}", profile.path().display()),
            "--dump-dom",
        ])
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom.find("<html").expect("a DOM");
    let tag = &dom[start..start + dom[start..].find('>').unwrap()];
    let mut attributes = std::collections::BTreeMap::new();
    for part in tag.split(" data-").skip(1) {
        if let Some((k, v)) = part.split_once("=\"") {
            attributes.insert(k.to_string(), v.trim_end_matches('"').to_string());
        }
    }
    attributes
}

#[test]
fn the_batch_page_loads_in_chromium_with_every_image_and_no_script_error() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    for s in ["box.ron", "clutter.ron"] {
        std::fs::copy(manifest(&format!("scenes/{s}")), scenes.join(s)).unwrap();
    }
    let robots = dir.path().join("robots");
    std::fs::create_dir_all(&robots).unwrap();
    std::fs::copy(
        manifest("robots/parallel_gripper.urdf"),
        robots.join("parallel_gripper.urdf"),
    )
    .unwrap();
    let results = dir.path().join("r.jsonl");
    let page = dir.path().join("report.html");
    let videos = dir.path().join("videos");
    let out = simgrasp(&[
        "batch",
        "--scenes",
        path(&scenes),
        "--trials-per-scene",
        "3",
        "--predictor",
        "analytic",
        "--results",
        path(&results),
        "--html",
        path(&page),
        "--videos",
        path(&videos),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let records = simgrasp::runs::batch::read_results(&results).unwrap();
    let failed: Vec<_> = records.iter().filter(|r| !r.success).collect();
    assert!(
        !failed.is_empty(),
        "the analytic predictor misses in clutter"
    );
    // The chart, then per failed trial its input and (when a trial ran) its replay.
    let replays = failed
        .iter()
        .filter(|r| r.rejection.is_none() && r.grasp.is_some())
        .count();
    let checked = chromium_check(&page);
    assert_eq!(
        checked.get("check").map(String::as_str),
        Some("done"),
        "{checked:?}"
    );
    assert_eq!(checked["script-errors"], "0");
    assert_eq!(checked["broken-images"], "0");
    assert_eq!(checked["images"], (1 + failed.len() + replays).to_string());
    for r in &failed {
        let stem = simgrasp::runs::batch::media_stem(r);
        assert!(videos.join(format!("{stem}_input.png")).exists(), "{stem}");
    }
    // merge --html finds the same pictures in the folder batch --videos wrote: the same page.
    let merged = dir.path().join("merged.html");
    let out = simgrasp(&[
        "merge",
        path(&results),
        "--html",
        path(&merged),
        "--videos",
        path(&videos),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&page).unwrap()
    );

    // The check can fail: a broken image and a script error are both caught.
    let text = std::fs::read_to_string(&page).unwrap();
    let broken = text.replacen("base64,", "base64,AAAA", 1).replacen(
        "</body>",
        "<script>undefined_function();</script></body>",
        1,
    );
    let bad = dir.path().join("bad.html");
    std::fs::write(&bad, broken).unwrap();
    let checked = chromium_check(&bad);
    assert_eq!(checked["broken-images"], "1", "{checked:?}");
    assert_eq!(checked["script-errors"], "1", "{checked:?}");
}

#[cfg(feature = "rerun")]
#[test]
fn a_rerun_recording_is_read_back_with_its_entities_and_time_points() {
    let (scene, gripper, grasp, _, samples) = box_trial();
    let meshes = TrialMeshes::new(&scene, &gripper).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("box.rrd");
    simgrasp::replay::record_rerun(
        &file,
        &simgrasp::replay::RerunTrial {
            name: "box",
            meshes: &meshes,
            scene: &scene,
            input: None,
            grasp: &grasp,
            samples: &samples,
            focus: 0,
        },
    )
    .unwrap();
    assert!(std::fs::metadata(&file).unwrap().len() > 1000);
    let read = simgrasp::replay::read_rerun(&file).unwrap();
    let times: Vec<i64> = samples
        .iter()
        .map(|s| (s.t_s * 1e9).round() as i64)
        .collect();
    for entity in [
        "/world/objects/box",
        "/world/gripper/palm",
        "/world/gripper/finger_left",
        "/world/gripper/finger_right",
        "/plots/grip_force_n",
        "/plots/object_height_m",
        "/plots/finger_opening_m",
    ] {
        let (_, t) = read
            .get(entity)
            .unwrap_or_else(|| panic!("{entity} missing: {:?}", read.keys()));
        assert_eq!(t.len(), times.len(), "{entity}");
        for (a, b) in t.iter().zip(&times) {
            assert!((a - b).abs() <= 1, "{entity}: {a} vs {b}");
        }
    }
    for entity in ["/world/table", "/world/camera", "/world/grasp"] {
        assert!(
            read.get(entity).is_some_and(|(s, _)| *s),
            "{entity} not static"
        );
    }
    // Phase changes: approach, close, lift, hold.
    assert_eq!(read["/phase"].1.len(), 4);
}
