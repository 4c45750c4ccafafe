//! 5-D to 7-D projection. On small synthetic depth images (a camera straight above boxes, cups and
//! neighbours whose depth is ray-cast here) the heights have hand-computed answers: fingertips at
//! the top less 0.7 finger lengths, around a cup's wall and never below the support, `unreachable`
//! past the widest opening, raised or rejected over a neighbour. On rendered scenes a rectangle
//! drawn from a known gripper pose projects back to it within 2 mm and 2 degrees.

use crate::common::{gripper_urdf, scenes_dir, small_gripper_urdf};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use simgrasp::grasp::{
    Approach, Grasp5, GripperGeometry, OpeningRule, ProjectedGrasp, Projection, ProjectionConfig,
    RejectionKind, project,
};
use simgrasp::gripper::GripperModel;
use simgrasp::perception::render::Renderer;
use simgrasp::scene::{LoadedScene, View, load_scene};
use simgrasp::sim::SimWorld;
use simgrasp::{Camera, DepthImage, DepthKind, Intrinsics, Rgbd};

const TABLE_Z: f64 = 0.72;
const CAMERA_Z: f64 = 1.32;
const F: f64 = 500.0;

/// An axis-aligned block standing on the table: x and y ranges, top height (world, m).
#[derive(Clone, Copy)]
struct Block {
    x: (f64, f64),
    y: (f64, f64),
    top_m: f64,
}

/// A 320 x 240 camera straight above the origin at 1.32 m (image right = world +X, image up =
/// world +Y), and the camera-frame depth of the table and `blocks`, ray-cast exactly.
fn synthetic(blocks: &[Block]) -> Rgbd {
    let (w, h) = (320u32, 240u32);
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let camera = Camera {
        intrinsics: Intrinsics {
            fx: F,
            fy: F,
            cx: 159.5,
            cy: 119.5,
            width: w,
            height: h,
        },
        world_from_camera: Isometry3::from_parts(Translation3::new(0.0, 0.0, CAMERA_Z), down),
    };
    let origin = Point3::new(0.0, 0.0, CAMERA_Z);
    let mut depth = DepthImage::empty(w, h);
    for v in 0..h {
        for u in 0..w {
            let dir = camera.back_project_world(f64::from(u), f64::from(v), 1.0) - origin;
            // Camera-frame depth is the ray parameter here (dir has unit camera Z).
            let mut t = (origin.z - TABLE_Z) / -dir.z;
            for b in blocks {
                // Slab test against the block's box from the table to its top.
                let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
                for (o, d, (a, c)) in [
                    (origin.x, dir.x, b.x),
                    (origin.y, dir.y, b.y),
                    (origin.z, dir.z, (TABLE_Z, b.top_m)),
                ] {
                    if d.abs() < 1e-12 {
                        if o < a || o > c {
                            hi = -1.0;
                        }
                        continue;
                    }
                    let (t0, t1) = ((a - o) / d, (c - o) / d);
                    lo = lo.max(t0.min(t1));
                    hi = hi.min(t0.max(t1));
                }
                if lo <= hi && lo > 0.0 {
                    t = t.min(lo);
                }
            }
            depth.as_mut_slice()[(v * w + u) as usize] = t as f32;
        }
    }
    Rgbd {
        rgb: image::RgbImage::new(w, h),
        depth,
        depth_kind: DepthKind::CameraZ,
        camera: Some(camera),
    }
}

/// A rectangle centred at world (x, y), closing along world X, `width_m` wide as seen at height
/// `at_m`.
fn across_x(x: f64, y: f64, width_m: f64, at_m: f64) -> Grasp5 {
    let d = CAMERA_Z - at_m;
    Grasp5::new(
        159.5 + x * F / d,
        119.5 - y * F / d,
        0.0,
        width_m * F / d,
        0.03 * F / d,
    )
}

fn parallel_gripper() -> GripperGeometry {
    GripperModel::load(&gripper_urdf()).unwrap().geometry()
}

fn grasp(p: Projection) -> ProjectedGrasp {
    match p {
        Projection::Grasp(g) => g,
        Projection::Rejected(r) => panic!("rejected: {r}"),
    }
}

#[test]
fn finger_geometry_comes_from_the_urdf_for_both_grippers() {
    // The parallel gripper: 12 x 30 x 60 mm finger boxes, tips at the tool origin.
    let g = parallel_gripper();
    assert!((g.finger_length_m() - 0.06).abs() < 1e-9);
    assert!((g.finger_thickness_m() - 0.012).abs() < 1e-9);
    assert!((g.pad_width_m() - 0.03).abs() < 1e-9);
    assert!(g.tip_z_m().abs() < 1e-9);
    assert!((g.max_opening_m - 0.10).abs() < 1e-9 && g.min_opening_m.abs() < 1e-9);
    // Its palm box (140 x 50 x 30 mm) sits 60 to 90 mm behind the tips.
    let palm = g.palm_boxes[0];
    assert!((palm.extent_m(0) - 0.14).abs() < 1e-9 && (palm.max_m[2] + 0.06).abs() < 1e-9);
    // The second gripper: mesh fingers 15 x 8 x 40 mm sliding along its palm's Y, so 8 mm thick
    // along the closing axis and 15 mm wide across it; opening 10 to 70 mm.
    let small = GripperModel::load(&small_gripper_urdf())
        .unwrap()
        .geometry();
    assert!((small.finger_length_m() - 0.04).abs() < 1e-6, "{small:?}");
    assert!(
        (small.finger_thickness_m() - 0.008).abs() < 1e-6,
        "{small:?}"
    );
    assert!((small.pad_width_m() - 0.015).abs() < 1e-6, "{small:?}");
    assert!((small.min_opening_m - 0.01).abs() < 1e-6 && (small.max_opening_m - 0.07).abs() < 1e-6);
}

#[test]
fn a_box_is_grasped_an_insertion_below_its_top() {
    let top = TABLE_Z + 0.10;
    let rgbd = synthetic(&[Block {
        x: (-0.025, 0.025),
        y: (-0.025, 0.025),
        top_m: top,
    }]);
    let config = ProjectionConfig::default();
    let g = grasp(
        project(
            &across_x(0.0, 0.0, 0.05, top),
            &rgbd,
            &parallel_gripper(),
            &config,
        )
        .unwrap(),
    );
    // Fingertips 0.7 x 60 mm = 42 mm below the top; the opening is 50 mm + 20 mm.
    assert!((g.surface_m - top).abs() < 1e-4, "{g:?}");
    assert!((g.support_m - TABLE_Z).abs() < 1e-4, "{g:?}");
    assert!((g.pose.position_m.z - (top - 0.042)).abs() < 1e-4, "{g:?}");
    assert!(g.pose.position_m.xy().norm() < 1e-4, "{g:?}");
    assert!((g.pose.opening_m - 0.07).abs() < 2e-4, "{g:?}");
    assert!((g.pose.approach_world() + Vector3::z()).norm() < 1e-9);
    assert!((g.pose.closing_world() - Vector3::x()).norm() < 1e-6);
    assert!(!g.raised);
    // The second gripper: 0.7 x 40 mm = 28 mm below the top.
    let small = GripperModel::load(&small_gripper_urdf())
        .unwrap()
        .geometry();
    let rgbd_small = synthetic(&[Block {
        x: (-0.015, 0.015),
        y: (-0.015, 0.015),
        top_m: top,
    }]);
    let g = grasp(project(&across_x(0.0, 0.0, 0.03, top), &rgbd_small, &small, &config).unwrap());
    assert!((g.fingertip_m - (top - 0.028)).abs() < 1e-4, "{g:?}");
}

#[test]
fn a_cup_is_grasped_around_its_wall_above_the_cavity_and_never_below_the_support() {
    // A square cup 60 mm across, 5 mm walls, floor 5 mm thick; `height` tall.
    let cup = |height: f64| {
        let top = TABLE_Z + height;
        let wall = |x: (f64, f64), y: (f64, f64)| Block { x, y, top_m: top };
        vec![
            wall((-0.03, -0.025), (-0.03, 0.03)),
            wall((0.025, 0.03), (-0.03, 0.03)),
            wall((-0.025, 0.025), (-0.03, -0.025)),
            wall((-0.025, 0.025), (0.025, 0.03)),
            Block {
                x: (-0.025, 0.025),
                y: (-0.025, 0.025),
                top_m: TABLE_Z + 0.005,
            },
        ]
    };
    let config = ProjectionConfig::default();
    let gripper = parallel_gripper();
    // 90 mm tall: the rim sets the height, 42 mm below it, far above the cavity's floor.
    let rim = TABLE_Z + 0.09;
    let rgbd = synthetic(&cup(0.09));
    let g = grasp(project(&across_x(0.0, 0.0, 0.06, rim), &rgbd, &gripper, &config).unwrap());
    assert!((g.surface_m - rim).abs() < 1e-4, "{g:?}");
    assert!((g.fingertip_m - (rim - 0.042)).abs() < 1e-4, "{g:?}");
    assert!(g.fingertip_m > TABLE_Z + 0.005 + 0.03, "{g:?}");
    // 30 mm tall: rim less 42 mm is below the table; the fingertips stop 1 mm above it.
    let rgbd = synthetic(&cup(0.03));
    let g = grasp(
        project(
            &across_x(0.0, 0.0, 0.06, TABLE_Z + 0.03),
            &rgbd,
            &gripper,
            &config,
        )
        .unwrap(),
    );
    assert!((g.fingertip_m - (TABLE_Z + 0.001)).abs() < 1e-4, "{g:?}");
    // A pinch of the 90 mm cup's wall (one jaw in the cavity, one outside): the cavity is free
    // down to its floor, so the pinch goes the full 42 mm in.
    let rgbd = synthetic(&cup(0.09));
    let g = grasp(project(&across_x(0.0275, 0.0, 0.005, rim), &rgbd, &gripper, &config).unwrap());
    assert!((g.fingertip_m - (rim - 0.042)).abs() < 1e-4, "{g:?}");
    assert!((g.pose.opening_m - 0.025).abs() < 2e-4, "{g:?}");
}

#[test]
fn wider_than_the_gripper_is_unreachable_under_the_exact_rule_and_clamped_under_the_default() {
    let top = TABLE_Z + 0.05;
    let rgbd = synthetic(&[Block {
        x: (-0.045, 0.045),
        y: (-0.02, 0.02),
        top_m: top,
    }]);
    let rect = across_x(0.0, 0.0, 0.09, top);
    let exact = ProjectionConfig {
        opening: OpeningRule::Exact,
        ..ProjectionConfig::default()
    };
    match project(&rect, &rgbd, &parallel_gripper(), &exact).unwrap() {
        Projection::Rejected(r) => {
            assert_eq!(r.kind, RejectionKind::Unreachable);
            // 90 mm + 20 mm = 110 mm against 100 mm.
            assert!(
                r.reason.contains("0.110") && r.reason.contains("0.100"),
                "{r}"
            );
            let f = r.opening.unwrap();
            assert!(
                f.opening_clamped && (f.predicted_width_m - 0.09).abs() < 2e-4,
                "{f:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    // Clamped: the fingers open 100 mm, 5 mm clear of the 90 mm block each side, and come down
    // the usual 42 mm below its top.
    let g = grasp(
        project(
            &rect,
            &rgbd,
            &parallel_gripper(),
            &ProjectionConfig::default(),
        )
        .unwrap(),
    );
    assert!((g.pose.opening_m - 0.10).abs() < 1e-9, "{g:?}");
    assert!(g.opening.opening_clamped && !g.raised, "{g:?}");
    assert!((g.fingertip_m - (top - 0.042)).abs() < 1e-4, "{g:?}");
    // The block's width between the jaws, read in 2 mm bins from the depth: 90 mm.
    let w = g.opening.object_width_m.unwrap();
    assert!((w - 0.09).abs() <= 0.0025, "{g:?}");
    assert!((g.opening.width_error_m().unwrap() - (g.opening.predicted_width_m - w)).abs() < 1e-12);
}

#[test]
fn a_block_wider_than_the_stroke_is_unreachable_naming_its_measured_width() {
    // 150 x 120 mm, against a 100 mm stroke: no opening can take it, turned any way, whatever the
    // rectangle says (here 60 or 140 mm: the landing check refuses the fingers on its top, and
    // the width read across the closing line, and turned, says why).
    let top = TABLE_Z + 0.05;
    let rgbd = synthetic(&[Block {
        x: (-0.075, 0.075),
        y: (-0.06, 0.06),
        top_m: top,
    }]);
    for width_m in [0.06, 0.14] {
        match project(
            &across_x(0.0, 0.0, width_m, top),
            &rgbd,
            &parallel_gripper(),
            &ProjectionConfig::default(),
        )
        .unwrap()
        {
            Projection::Rejected(r) => {
                assert_eq!(r.kind, RejectionKind::Unreachable, "{r}");
                let w = r.opening.unwrap().object_width_m.unwrap();
                assert!((w - 0.15).abs() <= 0.0025, "{r}");
                assert!(r.reason.contains(&format!("{w:.3} m wide")), "{r}");
                // At its narrowest turn, across: 120 mm.
                assert!(r.reason.contains("no narrower than 0.12"), "{r}");
                assert!(r.reason.contains("0.100"), "{r}");
            }
            other => panic!("{other:?}"),
        }
    }
    // The same 60 mm rectangle on a bar 150 mm long but 40 mm across: end to end is a choice of
    // angle, not something no opening can do (a quarter turn takes the bar), so the landing
    // check's refusal stands; across the bar the rectangle projects.
    let bar = synthetic(&[Block {
        x: (-0.075, 0.075),
        y: (-0.02, 0.02),
        top_m: top,
    }]);
    match project(
        &across_x(0.0, 0.0, 0.06, top),
        &bar,
        &parallel_gripper(),
        &ProjectionConfig::default(),
    )
    .unwrap()
    {
        Projection::Rejected(r) => {
            assert_eq!(r.kind, RejectionKind::JawsBlocked, "{r}");
            let w = r.opening.unwrap().object_width_m.unwrap();
            assert!((w - 0.15).abs() <= 0.0025, "{r}");
        }
        other => panic!("{other:?}"),
    }
    let across = Grasp5 {
        angle_rad: std::f64::consts::FRAC_PI_2,
        ..across_x(0.0, 0.0, 0.04, top)
    };
    let g = grasp(
        project(
            &across,
            &bar,
            &parallel_gripper(),
            &ProjectionConfig::default(),
        )
        .unwrap(),
    );
    assert!(
        (g.opening.object_width_m.unwrap() - 0.04).abs() <= 0.0025,
        "{g:?}"
    );
    // The same block 96 mm wide (the widest opening less 2 mm each side, the landing check's
    // margin) still fits: 98 mm does not.
    for (half, fits) in [(0.0475, true), (0.049, false)] {
        let rgbd = synthetic(&[Block {
            x: (-half, half),
            y: (-half, half),
            top_m: top,
        }]);
        let p = project(
            &across_x(0.0, 0.0, 0.09, top),
            &rgbd,
            &parallel_gripper(),
            &ProjectionConfig::default(),
        )
        .unwrap();
        match (p, fits) {
            (Projection::Grasp(_), true) => {}
            (Projection::Rejected(r), false) => assert_eq!(r.kind, RejectionKind::Unreachable),
            (other, _) => panic!("{half}: {other:?}"),
        }
    }
}

#[test]
fn a_rectangle_twice_the_needed_width_on_a_4_cm_box_lifts_with_the_clamp() {
    // A 4 cm cube needs 40 + 20 mm; a rectangle 100 mm wide asks for 120 mm, twice that and past
    // the 100 mm stroke.
    let dir = tempfile::tempdir().unwrap();
    let path = crate::common::write_box_scene(dir.path(), 0.04, 0.1, 0.6, &gripper_urdf(), "");
    let scene = load_scene(&path).unwrap();
    let mut world = SimWorld::build(&scene).unwrap();
    world.run_for(scene.scene.trial.settle_s);
    let rgbd = Renderer::shared()
        .unwrap()
        .render(&world.snapshot(&scene, &[]), &scene.camera, scene.clip())
        .unwrap();
    let top = Point3::new(0.0, 0.0, 0.76);
    let rect = rectangle_of(&scene, &top, Vector3::x(), 0.10);
    let model = GripperModel::load(&gripper_urdf()).unwrap();
    let geometry = model.geometry();
    let g = grasp(project(&rect, &rgbd, &geometry, &ProjectionConfig::default()).unwrap());
    assert!(g.opening.opening_clamped, "{g:?}");
    assert!(
        (g.pose.opening_m - geometry.max_opening_m).abs() < 1e-9,
        "{g:?}"
    );
    let w = g.opening.object_width_m.unwrap();
    assert!((w - 0.04).abs() <= 0.004, "{g:?}");
    let result = simgrasp::sim::Trial::new(&scene, &model)
        .run(&g.pose, None)
        .unwrap();
    assert!(result.success, "{}", result.reason);
    // The exact rule refuses the same rectangle before any physics.
    let exact = ProjectionConfig {
        opening: OpeningRule::Exact,
        ..ProjectionConfig::default()
    };
    match project(&rect, &rgbd, &geometry, &exact).unwrap() {
        Projection::Rejected(r) => assert_eq!(r.kind, RejectionKind::Unreachable),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_jaw_over_a_neighbour_goes_shallower_or_is_rejected_naming_the_finger() {
    let top = TABLE_Z + 0.10;
    let target = Block {
        x: (-0.025, 0.025),
        y: (-0.025, 0.025),
        top_m: top,
    };
    // The right jaw comes down at x in [35, 47] mm; a neighbour from x = 38 mm.
    let neighbour = |height: f64| Block {
        x: (0.038, 0.08),
        y: (-0.04, 0.04),
        top_m: TABLE_Z + height,
    };
    let config = ProjectionConfig::default();
    let gripper = parallel_gripper();
    let rect = across_x(0.0, 0.0, 0.05, top);
    // 30 mm tall: below the default fingertips (778 mm): no change.
    let g = grasp(
        project(
            &rect,
            &synthetic(&[target, neighbour(0.03)]),
            &gripper,
            &config,
        )
        .unwrap(),
    );
    assert!(
        (g.fingertip_m - (top - 0.042)).abs() < 1e-4 && !g.raised,
        "{g:?}"
    );
    // 70 mm tall (790 mm): the fingertips rise to its top plus the 5 mm object clearance, leaving
    // 25 mm of insertion (more than the least, 18 mm).
    let g = grasp(
        project(
            &rect,
            &synthetic(&[target, neighbour(0.07)]),
            &gripper,
            &config,
        )
        .unwrap(),
    );
    assert!(
        (g.fingertip_m - (TABLE_Z + 0.075)).abs() < 1e-4 && g.raised,
        "{g:?}"
    );
    // 90 mm tall: clearing it leaves 5 mm of insertion: rejected, naming the finger on +X.
    match project(
        &rect,
        &synthetic(&[target, neighbour(0.09)]),
        &gripper,
        &config,
    )
    .unwrap()
    {
        Projection::Rejected(r) => {
            assert_eq!(r.kind, RejectionKind::JawsBlocked);
            assert!(r.reason.contains("finger_right"), "{r}");
        }
        other => panic!("{other:?}"),
    }
}

fn rendered(name: &str, view: View) -> (LoadedScene, SimWorld, Rgbd) {
    let scene = load_scene(&scenes_dir().join(name))
        .unwrap()
        .with_view(view)
        .unwrap();
    let mut world = SimWorld::build(&scene).unwrap();
    world.run_for(scene.scene.trial.settle_s);
    let rgbd = Renderer::shared()
        .unwrap()
        .render(&world.snapshot(&scene, &[]), &scene.camera, scene.clip())
        .unwrap();
    (scene, world, rgbd)
}

/// The rectangle a grasp at `top` would be drawn as: centre where the top's point projects,
/// closing direction from the projected `closing_world`, width `width_m` at the top's depth.
fn rectangle_of(
    scene: &LoadedScene,
    top: &Point3<f64>,
    closing_world: Vector3<f64>,
    width_m: f64,
) -> Grasp5 {
    let cam = &scene.camera;
    let (u, v) = cam.project_world(top).unwrap();
    let half = closing_world * (width_m / 2.0);
    let (u0, v0) = cam.project_world(&(top - half)).unwrap();
    let (u1, v1) = cam.project_world(&(top + half)).unwrap();
    Grasp5::new(
        u,
        v,
        (-(v1 - v0)).atan2(u1 - u0),
        (u1 - u0).hypot(v1 - v0),
        20.0,
    )
}

#[test]
fn a_rectangle_from_a_known_pose_projects_back_to_it() {
    let gripper = parallel_gripper();
    for (view, approach) in [
        (View::Top, Approach::SupportNormal),
        (View::Tilted, Approach::SupportNormal),
        (View::Tilted, Approach::OpticalAxis),
    ] {
        let (scene, world, rgbd) = rendered("box.ron", view);
        let config = ProjectionConfig {
            approach,
            ..Default::default()
        };
        // The box's top face centre; closing along world X (made perpendicular to the approach),
        // turned 20 degrees about it.
        let top = world.object_pose(0) * Point3::new(0.0, 0.0, 0.05);
        let z = match approach {
            Approach::SupportNormal => -Vector3::z(),
            Approach::OpticalAxis => scene.camera.optical_axis_world(),
        };
        let x0 = (Vector3::x() - z * z.x).normalize();
        let x =
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(z), 20f64.to_radians())
                * x0;
        let orientation =
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
                nalgebra::Matrix3::from_columns(&[x, z.cross(&x), z]),
            ));
        // The 50 mm square's extent 20 degrees off its side: 50 (cos 20 + sin 20) = 64 mm.
        let width = 0.065;
        let rect = rectangle_of(&scene, &top, x, width);
        let g = grasp(project(&rect, &rgbd, &gripper, &config).unwrap());
        // Straight down, the nearest surface between the jaws is the flat top: the fingertips go
        // 42 mm below its centre. (Along the tilted optical axis the nearest point is the top's
        // near edge, so only the orientation and opening are compared there.)
        let truth_position = top.coords - Vector3::z() * 0.042;
        let angle_error = g.pose.orientation.angle_to(&orientation).to_degrees();
        assert!(angle_error < 2.0, "{view} {approach:?}: {angle_error} deg");
        assert!(
            (g.pose.opening_m - (width + 0.02)).abs() < 0.002,
            "{view} {approach:?}: {g:?}"
        );
        if approach == Approach::SupportNormal {
            let error = (g.pose.position_m - truth_position).norm();
            assert!(
                (g.surface_m - top.z).abs() < 0.002,
                "{view}: {g:?} vs top {}",
                top.z
            );
            assert!(error < 0.002, "{view}: {error} m, {g:?}");
        }
    }
}

#[test]
fn images_without_a_camera_or_with_cornell_depth_are_errors_and_off_image_has_no_depth() {
    let (_scene, _world, rgbd) = rendered("box.ron", View::Top);
    let gripper = parallel_gripper();
    let config = ProjectionConfig::default();
    let rect = Grasp5::new(320.0, 240.0, 0.0, 40.0, 20.0);
    let mut cornell = rgbd.clone();
    cornell.depth_kind = DepthKind::RangeFromBase;
    assert!(project(&rect, &cornell, &gripper, &config).is_err());
    let mut no_camera = rgbd.clone();
    no_camera.camera = None;
    assert!(project(&rect, &no_camera, &gripper, &config).is_err());
    let off = Grasp5::new(-500.0, -500.0, 0.0, 40.0, 20.0);
    match project(&off, &rgbd, &gripper, &config).unwrap() {
        Projection::Rejected(r) => assert_eq!(r.kind, RejectionKind::NoDepth),
        other => panic!("{other:?}"),
    }
}

/// `rgbd` with Gaussian noise of `sigma_m` on every reading (seeded, Box-Muller).
fn with_noise(rgbd: &Rgbd, sigma_m: f64, seed: u64) -> Rgbd {
    let mut rng = simgrasp::util::rng::SplitMix64::new(seed);
    let mut out = rgbd.clone();
    for d in out.depth.as_mut_slice() {
        *d = (f64::from(*d) + sigma_m * rng.normal()) as f32;
    }
    out
}

#[test]
fn noisy_depth_finds_the_table_where_it_is_and_a_low_block_is_still_grasped() {
    // A 20 mm block: the fingertips go to the support, 1 mm above the table, and the landing
    // check must tell the table's noisy readings from an object under the fingers.
    let top = TABLE_Z + 0.02;
    let exact = synthetic(&[Block {
        x: (-0.02, 0.02),
        y: (-0.02, 0.02),
        top_m: top,
    }]);
    let config = ProjectionConfig::default();
    let rect = across_x(0.0, 0.0, 0.04, top);
    let g = grasp(project(&rect, &exact, &parallel_gripper(), &config).unwrap());
    assert!((g.fingertip_m - (TABLE_Z + 0.001)).abs() < 1e-4, "{g:?}");
    for (sigma, seed) in [(0.0015, 1), (0.0025, 2)] {
        let noisy = with_noise(&exact, sigma, seed);
        let g = grasp(project(&rect, &noisy, &parallel_gripper(), &config).unwrap());
        // The 2nd percentile of the footprint alone lies 2.05 sigma (3.1 and 5.1 mm) below the
        // table; corrected by the noise the image shows, the support is the table's height.
        assert!(
            (g.support_m - TABLE_Z).abs() < 0.25 * sigma,
            "{sigma}: {g:?}"
        );
        // The fingertips stay just above the table (not raised by the readings' scatter, nor
        // sent into the table), and the block is grasped, not refused.
        assert!(
            g.fingertip_m > TABLE_Z && g.fingertip_m < TABLE_Z + 0.001 + sigma,
            "{sigma}: {g:?}"
        );
    }
}
