//! Scene files: every bundled scene loads, and a scene that does not parse or validate gets an error
//! with its line and column, or the field and the reason.

use crate::common::{gripper_urdf, scenes_dir, write_box_scene};
use simgrasp::scene::{Shape, load_scene};

#[test]
fn bundled_scenes_load_with_their_meshes_and_cameras() {
    let mug = load_scene(&scenes_dir().join("mug.ron")).unwrap();
    assert!(matches!(mug.scene.objects[0].shape, Shape::Mesh { .. }));
    assert!(mug.meshes[0].as_ref().unwrap().path.is_file());
    assert!(mug.gripper_urdf.is_file());
    // The camera looks down at the table: its optical axis has a downward component.
    assert!(mug.camera.optical_axis_world().z < -0.5);
    let defaults = simgrasp::scene::TrialConfig::default();
    assert_eq!(mug.scene.trial, defaults);
    assert_eq!(defaults.lift_height_m, 0.20);
    assert_eq!(defaults.hold_s, 1.0);
}

fn error_for(text_edit: impl Fn(String) -> String) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    let text = text_edit(std::fs::read_to_string(&path).unwrap());
    std::fs::write(&path, text).unwrap();
    load_scene(&path).unwrap_err().to_string()
}

/// The physics regression suite: every library scene has a reference grasp expected to succeed
/// and one expected to fail (other scenes need none).
#[test]
fn every_library_scene_has_a_success_and_a_failure_reference() {
    let library = simgrasp::scene::load_scene_dir(&scenes_dir()).unwrap();
    // The ten of 2026-12-17 and the two sensitive ones of issue 48 (carton, block).
    assert_eq!(library.len(), 12);
    for scene in &library {
        let refs = &scene.scene.reference_grasps;
        let successes = refs
            .iter()
            .filter(|g| g.expected == simgrasp::grasp::outcome::OutcomeKind::Success)
            .count();
        assert!(
            successes >= 1 && successes < refs.len(),
            "{}: {successes} of {} references expect success",
            scene.path.display(),
            refs.len()
        );
    }
}

#[test]
fn a_scene_without_reference_grasps_loads() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text.find("    reference_grasps: [").unwrap();
    let end = text[start..].find("    ],\n").unwrap() + start + "    ],\n".len();
    std::fs::write(&path, format!("{}{}", &text[..start], &text[end..])).unwrap();
    let scene = load_scene(&path).unwrap();
    assert!(scene.scene.reference_grasps.is_empty());
    let err = scene.reference("good").unwrap_err().to_string();
    assert!(err.contains("has no reference grasp `good`"), "{err}");
}

#[test]
fn syntax_errors_name_the_line_and_column() {
    let err = error_for(|t| t.replace("friction: 0.6),", "friction: 0.6"));
    // The parser stops where the comma should have been: the start of the next line.
    assert!(
        err.contains("scene.ron:4:5:") && err.contains("comma"),
        "{err}"
    );
    let err = error_for(|t| t.replace("mass_kg: 0.2", "mass_kg: \"heavy\""));
    assert!(err.contains("scene.ron:5:"), "{err}");
    let err = error_for(|t| t.replace("mass_kg: 0.2", "mass_kg: 0.2, density: 3.0"));
    assert!(
        err.contains("scene.ron:5:") && err.contains("density"),
        "{err}"
    );
}

#[test]
fn invalid_values_name_the_field_and_the_reason() {
    let err = error_for(|t| t.replace("mass_kg: 0.2", "mass_kg: -1.0"));
    assert!(
        err.contains("objects[0].mass_kg: must be a finite number in (0, 1000], found -1"),
        "{err}"
    );
    let err = error_for(|t| {
        t.replace(
            "Box(size_m: (0.05, 0.05, 0.05))",
            "Mesh(path: \"meshes/none.obj\")",
        )
    });
    assert!(
        err.contains("objects[0].shape.path") && err.contains("does not exist"),
        "{err}"
    );
    let err = error_for(|t| t.replace("target_m: (0.0, 0.0, 0.72)", "target_m: (0.0, -1.0, 1.5)"));
    assert!(
        err.contains("camera.pose") && err.contains("does not see the table"),
        "{err}"
    );
    let err = error_for(|t| t.replace("name: \"bad\"", "name: \"good\""));
    assert!(
        err.contains("reference_grasps[1].name") && err.contains("used twice"),
        "{err}"
    );
    let err = error_for(|t| t.replace("name: \"bad\"", "name: \"Bad Grasp\""));
    assert!(err.contains("snake_case"), "{err}");
    let err = error_for(|t| t.replace("friction: 0.6, colour", "friction: -0.1, colour"));
    assert!(err.contains("objects[0].friction"), "{err}");
    let err = error_for(|t| t.replace("colour: (0.8, 0.4, 0.2)", "colour: (0.8, -1.0, 0.2)"));
    assert!(
        err.contains("objects[0].colour.1: must be a finite number in [0, 1], found -1"),
        "{err}"
    );
    let err = error_for(|t| {
        t.replace(
            "friction: 0.6),",
            "friction: 0.6, colour: (5.0, 0.5, 0.5)),",
        )
    });
    assert!(
        err.contains("table.colour.0: must be a finite number in [0, 1], found 5"),
        "{err}"
    );
    let err = error_for(|t| t.replace("trial: ()", "trial: (dt_s: 0.0)"));
    assert!(
        err.contains("trial.dt_s: must be a finite number in [0.00001, 0.05], found 0"),
        "{err}"
    );
    let err = error_for(|t| {
        t.replace(
            "(position_m: (0.0, 0.0, 0.745))",
            "(position_m: (0.0, 0.0, 0.5))",
        )
    });
    assert!(err.contains("below the table top"), "{err}");
    let err = error_for(|t| t.replace("expected: Missed", "expected: Lifted"));
    assert!(err.contains("Lifted"), "{err}");
}

#[test]
fn scenes_have_a_top_and_a_tilted_view_and_one_camera_is_the_top_view() {
    use simgrasp::scene::View;
    let mug = load_scene(&scenes_dir().join("mug.ron")).unwrap();
    assert_eq!(mug.view, View::Top);
    assert_eq!(mug.scene.views(), vec![View::Top, View::Tilted]);
    // Straight down from 0.6 m above the table top.
    assert!((mug.camera.optical_axis_world() + nalgebra::Vector3::z()).norm() < 1e-9);
    assert!((mug.camera.world_from_camera.translation.vector.z - 1.32).abs() < 1e-9);
    let tilted = mug.with_view(View::Tilted).unwrap();
    assert!(
        tilted.camera.optical_axis_world().z > -0.95 && tilted.camera.optical_axis_world().y > 0.3
    );
    // A scene written with one `camera` is its top view and has no other.
    let dir = tempfile::tempdir().unwrap();
    let path = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    let single = load_scene(&path).unwrap();
    assert_eq!(single.scene.views(), vec![View::Top]);
    let err = single.with_view(View::Tilted).unwrap_err().to_string();
    assert!(
        err.contains("scene.ron") && err.contains("no `tilted` view"),
        "{err}"
    );
    // Both forms at once, or a straight-down look-at without an up vector, are refused by field.
    let err = error_for(|t| {
        t.replace(
            "gripper: (",
            "cameras: {top: (pose: LookAt(eye_m: (0.0, 0.0, 1.3), target_m: (0.0, 0.0, 0.72), up: (0.0, 1.0, 0.0)), fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5, width: 640, height: 480, near_m: 0.1, far_m: 3.0)},\n    gripper: (",
        )
    });
    assert!(err.contains("cameras") && err.contains("not both"), "{err}");
    let err = error_for(|t| t.replace("eye_m: (0.0, -0.45, 1.35)", "eye_m: (0.0, 0.0, 1.35)"));
    assert!(err.contains("camera.pose") && err.contains("up"), "{err}");
}
