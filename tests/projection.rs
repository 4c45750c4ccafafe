//! 5-D to 7-D projection: a rectangle made from a known gripper pose, in an image rendered from a
//! scene, projects back to that pose within 2 mm and 2 degrees.

mod common;

use common::scenes_dir;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use simgrasp::grasp::{Approach, Grasp5, ProjectionConfig, project};
use simgrasp::render::{ClipRange, Renderer};
use simgrasp::scene::load_scene;
use simgrasp::sim::SimWorld;

fn rendered(name: &str) -> (simgrasp::scene::LoadedScene, SimWorld, simgrasp::Rgbd) {
    let scene = load_scene(&scenes_dir().join(name)).unwrap();
    let mut world = SimWorld::build(&scene).unwrap();
    world.run_for(scene.scene.trial.settle_s);
    let clip = ClipRange {
        near_m: scene.scene.camera.near_m,
        far_m: scene.scene.camera.far_m,
    };
    let rgbd = Renderer::shared()
        .unwrap()
        .render(&world.snapshot(&scene, &[]), &scene.camera, clip)
        .unwrap();
    (scene, world, rgbd)
}

/// The rectangle a pose would be drawn as: centre at the surface point's pixel, closing direction
/// from the projected tool X, opening from the pose's opening less the margin.
fn rectangle_of(
    scene: &simgrasp::scene::LoadedScene,
    surface: &nalgebra::Point3<f64>,
    closing_world: Vector3<f64>,
    opening_m: f64,
    config: &ProjectionConfig,
) -> Grasp5 {
    let cam = &scene.camera;
    let (u, v) = cam.project_world(surface).unwrap();
    let (u2, v2) = cam
        .project_world(&(surface + closing_world * 0.01))
        .unwrap();
    let angle = (-(v2 - v)).atan2(u2 - u);
    let depth = cam.world_from_camera.inverse_transform_point(surface).z;
    let opening_px = (opening_m - config.opening_margin_m) * cam.intrinsics.fx / depth;
    Grasp5::new(u, v, angle, opening_px, 20.0)
}

#[test]
fn a_rectangle_from_a_known_pose_projects_back_to_it() {
    let (scene, world, rgbd) = rendered("box.ron");
    let config = ProjectionConfig::default();
    // The box's top face centre; approach along the optical axis, closing along world X made
    // perpendicular to it.
    let surface = world.object_pose(0) * nalgebra::Point3::new(0.0, 0.0, 0.05);
    let z = scene.camera.optical_axis_world();
    let x = (Vector3::x() - z * z.x).normalize();
    let orientation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[x, z.cross(&x), z]),
    ));
    let truth = simgrasp::Pose7::new(surface.coords + z * config.grasp_depth_m, orientation, 0.07);
    let rect = rectangle_of(&scene, &surface, x, truth.opening_m, &config);
    let pose = project(&rect, &rgbd, &config, (0.0, 0.1)).unwrap();
    let position_error = (pose.position_m - truth.position_m).norm();
    let angle_error = pose.orientation.angle_to(&truth.orientation).to_degrees();
    assert!(position_error < 0.002, "{position_error} m");
    assert!(angle_error < 2.0, "{angle_error} deg");
    assert!(
        (pose.opening_m - truth.opening_m).abs() < 0.002,
        "{} vs {}",
        pose.opening_m,
        truth.opening_m
    );
    // A rectangle turned by 30 degrees in the image turns the pose about the approach.
    let turned = Grasp5::new(
        rect.x_px,
        rect.y_px,
        rect.angle_rad + 30f64.to_radians(),
        rect.opening_px,
        rect.plate_px,
    );
    let p2 = project(&turned, &rgbd, &config, (0.0, 0.1)).unwrap();
    let about_approach = p2.closing_world().angle(&pose.closing_world()).to_degrees();
    assert!((about_approach - 30.0).abs() < 5.0, "{about_approach}");
    assert!((p2.approach_world() - pose.approach_world()).norm() < 1e-9);
}

#[test]
fn support_normal_approach_points_down_and_openings_are_clamped() {
    let (_scene, world, rgbd) = rendered("box.ron");
    let top = world.object_pose(0) * nalgebra::Point3::new(0.0, 0.0, 0.05);
    let (u, v) = rgbd.camera.unwrap().project_world(&top).unwrap();
    let config = ProjectionConfig {
        approach: Approach::SupportNormal,
        ..Default::default()
    };
    let pose = project(
        &Grasp5::new(u, v, 0.0, 40.0, 20.0),
        &rgbd,
        &config,
        (0.0, 0.1),
    )
    .unwrap();
    assert!((pose.approach_world() + Vector3::z()).norm() < 1e-9);
    // Fingertips 2 cm below the box top.
    assert!(
        (pose.position_m.z - (top.z - 0.02)).abs() < 0.002,
        "{:?}",
        pose.position_m
    );
    let wide = project(
        &Grasp5::new(u, v, 0.0, 400.0, 20.0),
        &rgbd,
        &config,
        (0.0, 0.1),
    )
    .unwrap();
    assert_eq!(wide.opening_m, 0.1);
    // Cornell depth (range from the base) and missing cameras cannot be projected.
    let mut cornell = rgbd.clone();
    cornell.depth_kind = simgrasp::DepthKind::RangeFromBase;
    assert!(
        project(
            &Grasp5::new(u, v, 0.0, 40.0, 20.0),
            &cornell,
            &config,
            (0.0, 0.1)
        )
        .is_err()
    );
    // Off the image: no depth inside the rectangle.
    assert!(
        project(
            &Grasp5::new(-500.0, -500.0, 0.0, 40.0, 20.0),
            &rgbd,
            &config,
            (0.0, 0.1)
        )
        .is_err()
    );
}
