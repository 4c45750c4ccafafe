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
