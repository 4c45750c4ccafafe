//! `simgrasp check`: the loader's errors for every scene named, and warnings (overlaps, objects
//! off the table or in the air) measured against hand-placed boxes.

use crate::common::{gripper_urdf, path, scenes_dir, simgrasp, write_box_scene};
use simgrasp::runs::check::check_scene_file;

/// The box scene (a 5 cm cube resting on the table top at 0.72 m) with `extra` objects added.
fn scene_with(dir: &std::path::Path, extra: &str) -> std::path::PathBuf {
    let path = write_box_scene(dir, 0.05, 0.2, 0.6, &gripper_urdf(), "");
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "colour: (0.8, 0.4, 0.2))],",
        &format!("colour: (0.8, 0.4, 0.2)){extra}],"),
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn cube(name: &str, x: f64, z: f64) -> String {
    format!(
        ", (name: \"{name}\", shape: Box(size_m: (0.05, 0.05, 0.05)), pose: (position_m: ({x}, 0.0, {z})), mass_kg: 0.1, friction: 0.6, colour: (0.5, 0.5, 0.5))"
    )
}

#[test]
fn the_bundled_scenes_check_clean() {
    let out = simgrasp(&["check", path(&scenes_dir())]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let scenes = crate::common::scene_file_count();
    assert_eq!(
        stdout.lines().filter(|l| l.starts_with("ok ")).count(),
        scenes
    );
    assert!(
        stdout.contains(&format!(
            "{scenes} scene(s) checked: 0 failed to load, 0 warning(s)"
        )),
        "{stdout}"
    );
}

#[test]
fn overlaps_sinking_off_table_and_floating_objects_are_warned_with_their_size() {
    let dir = tempfile::tempdir().unwrap();
    // Resting cubes 5 cm wide: one 3 cm beside the first (2 cm overlap), one sunk 10 mm into the
    // table, one past the table's edge at x = 0.5 (the table spans +-0.4 m; 7.5 cm from its edge),
    // one 55 mm up in the air.
    let extra = [
        cube("overlapping", 0.03, 0.745),
        cube("sunk", -0.2, 0.735),
        cube("off_table", 0.5, 0.745),
        cube("floating", 0.2, 0.8),
    ]
    .concat();
    let check = check_scene_file(&scene_with(dir.path(), &extra)).unwrap();
    let w = &check.warnings;
    let has = |needle: &str| w.iter().any(|x| x.contains(needle));
    assert!(
        has("objects[0] `box` and objects[1] `overlapping` overlap by 20.0 mm"),
        "{w:#?}"
    );
    assert!(
        has("objects[2] `sunk` sinks 10.0 mm into the table"),
        "{w:#?}"
    );
    assert!(
        has("objects[3] `off_table` is off the table: its centre (0.5, 0)"),
        "{w:#?}"
    );
    assert!(
        has("objects[3] `off_table` starts in the air: 75.0 mm"),
        "{w:#?}"
    );
    assert!(
        has("objects[4] `floating` starts in the air: 55.0 mm"),
        "{w:#?}"
    );
    assert_eq!(w.len(), 5, "{w:#?}");
    // Touching is not overlapping: a cube stacked exactly on the first, one beside it touching.
    let dir = tempfile::tempdir().unwrap();
    let touching = [cube("stacked", 0.0, 0.795), cube("beside", 0.05, 0.745)].concat();
    let check = check_scene_file(&scene_with(dir.path(), &touching)).unwrap();
    assert_eq!(check.warnings, Vec::<String>::new());
}

#[test]
fn warnings_exit_0_and_a_scene_that_fails_to_load_exits_2_after_checking_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let warned = scene_with(dir.path(), &cube("floating", 0.2, 0.8));
    let out = simgrasp(&["check", path(&warned)]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("warning") && stdout.contains("`floating` starts in the air"),
        "{stdout}"
    );
    let bad_dir = tempfile::tempdir().unwrap();
    let bad = write_box_scene(
        bad_dir.path(),
        0.05,
        0.2,
        0.6,
        &gripper_urdf(),
        "hold_s: 1e12",
    );
    let out = simgrasp(&["check", path(&bad), path(&scenes_dir().join("mug.ron"))]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{stdout}");
    assert!(
        stdout.contains("trial.hold_s: must be a finite number in [0, 60], found 1e12"),
        "{stdout}"
    );
    assert!(
        stdout.contains("ok      ") && stdout.contains("mug.ron"),
        "the mug is still checked: {stdout}"
    );
    assert!(
        stdout.contains("2 scene(s) checked: 1 failed to load"),
        "{stdout}"
    );
}

/// Issue 49's fifth case: two scene files with one `name:` in a library are refused when the
/// library loads (a batch would key half their trials over the other's) and by `check`, exit 2,
/// naming both files.
#[test]
fn two_scenes_with_one_name_are_refused_naming_both_files() {
    let dir = tempfile::tempdir().unwrap();
    let first = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    let a = dir.path().join("a.ron");
    let b = dir.path().join("b.ron");
    std::fs::rename(&first, &a).unwrap();
    std::fs::copy(&a, &b).unwrap();
    let error = simgrasp::scene::load_scene_dir(dir.path())
        .err()
        .unwrap()
        .to_string();
    assert!(
        error.contains("b.ron") && error.contains("a.ron"),
        "{error}"
    );
    assert!(error.contains("`test_box` is also the name of"), "{error}");
    // The results outside the scenes' folder (an output inside an input folder is refused).
    let elsewhere = tempfile::tempdir().unwrap();
    let results = elsewhere.path().join("r.jsonl");
    for args in [
        vec!["check", path(dir.path())],
        vec![
            "batch",
            "--scenes",
            path(dir.path()),
            "--results",
            path(&results),
        ],
    ] {
        let out = simgrasp(&args);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        let said = format!("{stdout}{stderr}");
        assert!(said.contains("is also the name of"), "{args:?}: {said}");
        assert!(
            said.contains("a.ron") && said.contains("b.ron"),
            "{args:?}: {said}"
        );
    }
    assert!(!results.exists());
}
