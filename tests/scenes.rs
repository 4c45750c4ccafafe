//! Scene files: every bundled scene loads, and a scene that does not parse or validate gets an error
//! with its line and column, or the field and the reason.

mod common;

use common::{gripper_urdf, scenes_dir, write_box_scene};
use simgrasp::scene::{Shape, load_scene};

#[test]
fn bundled_scenes_load_with_their_meshes_and_cameras() {
    let mug = load_scene(&scenes_dir().join("mug.ron")).unwrap();
    assert!(matches!(mug.scene.objects[0].shape, Shape::Mesh { .. }));
    assert!(mug.mesh_paths[0].as_ref().unwrap().is_file());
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
        err.contains("objects[0].mass_kg: must be > 0, found -1"),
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
    let err = error_for(|t| t.replace("expected: Missed", "expected: Success"));
    assert!(
        err.contains("reference_grasps") && err.contains("expected to fail"),
        "{err}"
    );
    let err = error_for(|t| t.replace("friction: 0.6, colour", "friction: -0.1, colour"));
    assert!(err.contains("objects[0].friction"), "{err}");
    let err = error_for(|t| t.replace("trial: ()", "trial: (dt_s: 0.0)"));
    assert!(err.contains("trial.dt_s: must be > 0"), "{err}");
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
