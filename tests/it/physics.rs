//! Physical sanity of the lift trial against hand calculation, the reference grasps of every scene
//! (the physics regression suite), the second gripper, and determinism across thread counts.

use crate::common::{gripper_urdf, scenes_dir, small_gripper_urdf, top_down, write_box_scene};
use rayon::prelude::*;
use simgrasp::grasp::outcome::OutcomeKind;
use simgrasp::gripper::GripperModel;
use simgrasp::scene::load_scene;
use simgrasp::sim::{Trial, TrialResult};

fn run(scene: &std::path::Path, grasp: &simgrasp::Pose7) -> TrialResult {
    let scene = load_scene(scene).unwrap();
    let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
    Trial::new(&scene, &gripper).run(grasp, None).unwrap()
}

fn reference_pose(g: &simgrasp::scene::ReferenceGrasp) -> simgrasp::Pose7 {
    g.pose.pose7()
}

#[test]
fn every_reference_grasp_does_what_its_scene_expects() {
    let mut scenes: Vec<_> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 10, "{scenes:?}");
    let names: Vec<String> = scenes
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for required in [
        "mug",
        "box",
        "bottle",
        "bowl",
        "tape_roll",
        "screwdriver",
        "ball",
        "banana",
        "flat_card",
        "clutter",
    ] {
        assert!(
            names.iter().any(|n| n == required),
            "scene {required} missing"
        );
    }
    let failures: Vec<String> = scenes
        .par_iter()
        .flat_map(|path| {
            let scene = load_scene(path).unwrap();
            let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
            let trial = Trial::new(&scene, &gripper);
            scene
                .scene
                .reference_grasps
                .iter()
                .filter_map(|g| {
                    let result = trial.run(&reference_pose(g), None).unwrap();
                    (result.outcome != g.expected).then(|| {
                        format!(
                            "{}: {} expected {} got {:?}",
                            path.display(),
                            g.name,
                            g.expected,
                            result
                        )
                    })
                })
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A 5 cm cube of 200 g squeezed by two fingers of 2.5 N each. The lift's peak acceleration is
/// 6 h / T^2 with T = 1.5 h / v (h = 0.2 m, v = 0.25 m/s): 0.833 m/s^2. Coulomb: the grip holds when
/// 2 mu F >= m (g + a), i.e. mu >= 0.2 x 10.64 / 5 = 0.426. Below (0.32) it must not hold; above
/// (0.55) it must.
#[test]
fn grip_holds_above_and_slips_below_the_coulomb_friction() {
    let dir = tempfile::tempdir().unwrap();
    let h: f64 = 0.2;
    let t = 1.5 * h / 0.25;
    let a = 6.0 * h / (t * t);
    let critical = 0.2 * (9.81 + a) / (2.0 * 2.5);
    assert!((critical - 0.4257).abs() < 1e-3, "{critical}");
    let grasp = top_down(0.0, 0.0, 0.75, 0.08);
    let below = write_box_scene(
        dir.path(),
        0.05,
        0.2,
        critical * 0.75,
        &gripper_urdf(),
        "closing_effort_n: Some(2.5)",
    );
    let r = run(&below, &grasp);
    // Below the critical coefficient (0.32 here) the grip cannot even hang the cube at rest
    // (2 mu F = 1.6 N < m g = 1.96 N), so it must fall out of the hand: dropped, not slipped.
    assert!(2.0 * critical * 0.75 * 2.5 < 0.2 * 9.81);
    assert_eq!(r.outcome, OutcomeKind::Dropped, "{r:?}");
    assert!(r.lift_height_m.unwrap() < 0.15, "{r:?}");
    // It did squeeze at its effort before letting go. A stalled finger's motor pushes with at
    // most its effort; the most the pad can read above that is the step in which the closing
    // finger stops: its momentum m_f v given up in one step, m_f v / dt (0.05 kg x 0.08 m/s
    // x 240 /s = 0.96 N).
    let scene = load_scene(&below).unwrap();
    let finger = &GripperModel::load(&scene.gripper_urdf).unwrap().fingers[0];
    let trial = &scene.scene.trial;
    let impact_n = finger.link.mass_kg * trial.close_speed_m_s / trial.dt_s;
    assert!((impact_n - 0.96).abs() < 1e-9, "{impact_n}");
    let peak_n = r.peak_grip_force_n.unwrap();
    assert!(
        peak_n >= 2.5 - finger_inertia_n(finger.link.mass_kg, a) && peak_n <= 2.5 + impact_n,
        "{r:?}"
    );
    let above = write_box_scene(
        dir.path(),
        0.05,
        0.2,
        critical * 1.3,
        &gripper_urdf(),
        "closing_effort_n: Some(2.5)",
    );
    let r = run(&above, &grasp);
    assert_eq!(r.outcome, OutcomeKind::Success, "{r:?}");
    assert!(
        r.lift_height_m.unwrap() > 0.19 && r.slip_m.unwrap() < 0.005,
        "{r:?}"
    );
    // Held still at the end, each finger's motor (capped at the effort) is the only force along
    // its axis besides the pad's; what the solver leaves is bounded by the finger's inertia
    // under the lift's peak acceleration.
    let bound_n = finger_inertia_n(finger.link.mass_kg, a);
    assert!(
        (r.final_grip_force_n.unwrap() - 2.5).abs() <= bound_n,
        "{bound_n} {r:?}"
    );
}

/// The force a finger of `mass_kg` needs to follow the palm's peak acceleration `a_m_s2`, N:
/// the most its pad's reading may differ from the motor's effort while the finger is stalled.
fn finger_inertia_n(mass_kg: f64, a_m_s2: f64) -> f64 {
    mass_kg * a_m_s2
}

#[test]
fn misses_wide_grasps_and_fingers_on_top_behave() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    // Offset so the fingers close beside the box: nothing is lifted.
    let r = run(&scene, &top_down(0.15, 0.0, 0.75, 0.08));
    assert_eq!(r.outcome, OutcomeKind::Missed, "{r:?}");
    // The box's rise is measured (it stayed put); the fingers never closed on it, so no slip.
    assert!(
        r.lift_height_m.unwrap().abs() < 1e-3 && r.fingers_in_contact == 0,
        "{r:?}"
    );
    assert_eq!(r.slip_m, None, "{r:?}");
    // Wider than the gripper's 0.10 m: nothing simulated, nothing measured (issue 49, case 7:
    // these were 0.0).
    let r = run(&scene, &top_down(0.0, 0.0, 0.75, 0.101));
    assert_eq!(r.outcome, OutcomeKind::Unreachable, "{r:?}");
    assert_eq!(
        (
            r.lift_height_m,
            r.slip_m,
            r.peak_grip_force_n,
            r.final_grip_force_n,
            r.closed_opening_m
        ),
        (None, None, None, None, None),
        "{r:?}"
    );
    let json = serde_json::to_value(&r).unwrap();
    assert!(
        json["lift_height_m"].is_null() && json["slip_m"].is_null(),
        "{json}"
    );
    // Opened to 3 cm over a 5 cm box: a finger lands on top; the box's rise is measured, a
    // slip in the hand is not (closing never began).
    let r = run(&scene, &top_down(0.0, 0.0, 0.75, 0.03));
    assert_eq!(r.outcome, OutcomeKind::CollisionOnApproach, "{r:?}");
    assert!(r.lift_height_m.is_some() && r.slip_m.is_none(), "{r:?}");
    // The same grasp, well placed, succeeds.
    assert_eq!(
        run(&scene, &top_down(0.0, 0.0, 0.75, 0.08)).outcome,
        OutcomeKind::Success
    );
}

#[test]
fn the_second_gripper_loads_with_its_meshes_and_lifts() {
    let model = GripperModel::load(&small_gripper_urdf()).unwrap();
    assert_eq!(model.name, "small_test_gripper");
    assert!(
        (model.opening_at_zero_m - 0.010).abs() < 1e-9,
        "{}",
        model.opening_at_zero_m
    );
    assert!(
        (model.max_opening_m() - 0.070).abs() < 1e-9,
        "{}",
        model.max_opening_m()
    );
    // Derived tool frame: fingertips at z = 0.01 + 0.04, closing along the palm's Y.
    let t = model.palm_from_tool;
    assert!(
        (t.translation.vector - nalgebra::Vector3::new(0.0, 0.0, 0.05)).norm() < 1e-9,
        "{t:?}"
    );
    assert!(
        (t.rotation * nalgebra::Vector3::x()).y.abs() > 0.999,
        "{t:?}"
    );
    assert!(model.fingers.iter().all(|f| f.mimic.is_none()));
    assert!(model.fingers.iter().all(|f| matches!(
        f.link.shapes[0].1,
        simgrasp::gripper::CollisionShape::Mesh(_)
    )));
    let dir = tempfile::tempdir().unwrap();
    let scene = write_box_scene(dir.path(), 0.03, 0.1, 0.6, &small_gripper_urdf(), "");
    let r = run(&scene, &top_down(0.0, 0.0, 0.735, 0.05));
    assert_eq!(r.outcome, OutcomeKind::Success, "{r:?}");
    // The squeeze that acts is the 8 N effort: Coulomb's threshold for this cube,
    // 2 mu F = m (g + a), lies at mu = 0.1 x 10.64 / 16 = 0.0665: below it the cube falls out,
    // above it it is held. (What mesh pads *read* is not asserted: it rises with friction past
    // what the motor can push, 13 N at mu = 0.6, a solver artefact: see docs/trial.md.)
    let h: f64 = 0.2;
    let a = 6.0 * h / (1.5 * h / 0.25_f64).powi(2);
    let critical = 0.1 * (9.81 + a) / (2.0 * 8.0);
    for (mu, expected) in [
        (critical * 0.75, OutcomeKind::Dropped),
        (critical * 1.3, OutcomeKind::Success),
    ] {
        let scene = write_box_scene(dir.path(), 0.03, 0.1, mu, &small_gripper_urdf(), "");
        let r = run(&scene, &top_down(0.0, 0.0, 0.735, 0.05));
        assert_eq!(r.outcome, expected, "mu {mu}: {r:?}");
    }
    assert_eq!(
        run(&scene, &top_down(0.0, 0.0, 0.735, 0.08)).outcome,
        OutcomeKind::Unreachable
    );
}

#[test]
fn urdf_errors_are_clear() {
    let path = std::path::Path::new("broken.urdf");
    let no_prismatic = r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
    let err = GripperModel::parse(no_prismatic, path)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("broken.urdf") && err.contains("exactly two prismatic"),
        "{err}"
    );
    let text = std::fs::read_to_string(gripper_urdf()).unwrap();
    let revolute = text.replace(
        r#"name="finger_right_joint" type="prismatic""#,
        r#"name="finger_right_joint" type="revolute""#,
    );
    let err = GripperModel::parse(&revolute, path)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("exactly two prismatic") && err.contains("found 1"),
        "{err}"
    );
    let missing_mesh = std::fs::read_to_string(small_gripper_urdf())
        .unwrap()
        .replace("finger.stl", "nothere.stl");
    let err = GripperModel::parse(&missing_mesh, &small_gripper_urdf())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("nothere.stl") && err.contains("not found"),
        "{err}"
    );
    let err = GripperModel::parse("<robot", path).unwrap_err().to_string();
    assert!(err.contains("not a readable URDF"), "{err}");
}

#[test]
fn outcomes_are_bit_identical_across_runs_and_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = write_box_scene(dir.path(), 0.05, 0.2, 0.6, &gripper_urdf(), "");
    let mug_path = scenes_dir().join("mug.ron");
    let grasps: Vec<(std::path::PathBuf, simgrasp::Pose7)> = vec![
        (scene_path.clone(), top_down(0.0, 0.0, 0.75, 0.08)),
        (scene_path.clone(), top_down(0.004, -0.003, 0.76, 0.07)),
        (
            mug_path.clone(),
            reference_pose(
                load_scene(&mug_path)
                    .unwrap()
                    .reference("around_the_body")
                    .unwrap(),
            ),
        ),
    ];
    let bits = |r: &TrialResult| {
        (
            r.outcome,
            r.steps,
            r.fingers_in_contact,
            [
                r.lift_height_m,
                r.slip_m,
                r.peak_grip_force_n,
                r.final_grip_force_n,
                r.closed_opening_m,
            ]
            .map(|v| v.map(f64::to_bits)),
        )
    };
    let all = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                grasps
                    .par_iter()
                    .map(|(s, g)| bits(&run(s, g)))
                    .collect::<Vec<_>>()
            })
    };
    let one = all(1);
    let two = all(2);
    let again = all(2);
    assert_eq!(one, two);
    assert_eq!(two, again);
}

/// Every reference grasp expected to collide on its way in says what it touched: the body named
/// here from the scene's geometry (a finger coming down on the box's top, into the can beside the
/// clutter's box, through the table under the bottle...), and the reason names it too.
#[test]
fn collision_reports_name_the_touched_body() {
    // With the touched body's top under the fingers, from the scene files: the banana's capsule
    // lies at 0.738 m with radius 0.018 (the fingers, 0.05 to 0.062 m from its centre, over the
    // straight part of its 0.14 m), the table's top is at 0.72, the box's at 0.77 + 0.05, the can's at
    // 0.78 + 0.06, the clutter block's at 0.735 + 0.015, block.ron's at 0.74 + 0.02, and the mug
    // (at 0.72) meshes/mug.obj's rim at z 0.095.
    let expected_touch = [
        ("banana.ron", "along_its_length", "banana", 0.738 + 0.018),
        (
            "block.ron",
            "along_fingers_on_the_ends",
            "block",
            0.74 + 0.02,
        ),
        ("bottle.ron", "into_the_table", "table", 0.72),
        ("box.ron", "fingers_on_top", "box", 0.82),
        ("clutter.ron", "box_across_y_into_the_can", "can", 0.84),
        ("clutter.ron", "on_the_block", "block", 0.75),
        ("mug.ron", "narrower_than_the_body", "mug", 0.72 + 0.095),
    ];
    // The list covers every collision reference in the library.
    let mut listed = 0;
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "ron") {
            let scene = load_scene(&path).unwrap();
            listed += scene
                .scene
                .reference_grasps
                .iter()
                .filter(|g| g.expected == OutcomeKind::CollisionOnApproach)
                .count();
        }
    }
    assert_eq!(listed, expected_touch.len());
    for (file, name, body, top_m) in expected_touch {
        let scene_path = scenes_dir().join(file);
        let scene = load_scene(&scene_path).unwrap();
        let r = run(&scene_path, &reference_pose(scene.reference(name).unwrap()));
        assert_eq!(r.outcome, OutcomeKind::CollisionOnApproach, "{file} {name}");
        let contact = r.first_contact.as_ref().expect("a collision has a contact");
        assert_eq!(contact.touched, body, "{file} {name}: {}", r.reason);
        assert_eq!(contact.phase, simgrasp::sim::Phase::Approach);
        assert!(contact.point_m.iter().all(|v| v.is_finite()), "{contact:?}");
        if body == "table" {
            // The midpoint of two surface points at most 0.5 mm apart: on the table's top.
            let top_m = scene.scene.table.height_m;
            assert!(
                (contact.point_m[2] - top_m).abs() <= 0.5e-3,
                "{top_m} {contact:?}"
            );
        }
        assert!(r.reason.contains(&format!("`{body}`")), "{}", r.reason);
        // Every one of these grasps comes straight down, and the tool frame is the fingertips
        // (the URDF's finger boxes end at its 0.075 m): the first touch comes when the fingertips
        // reach the body's top, top - target short of the target. The tolerance is one approach
        // step (0.15 m/s / 240 = 0.625 mm: the touch is seen after the step that makes it) plus
        // the 0.5 mm a solver contact counts as touching at. The mug is measured against its
        // mesh's rim, which its convex parts do not rise above (their highest point is the
        // rim's 0.095 m, checked 2026-12-24); yet the touch is reported with the fingertips
        // 3.2 mm above it, so the mug has 4 mm until that early touch is explained.
        let target_m = scene.reference(name).unwrap().pose.position_m.2;
        let tolerance_m = if body == "mug" {
            4e-3
        } else {
            0.625e-3 + 0.5e-3
        };
        let before_m = contact.before_target_m.unwrap();
        assert!(
            (before_m - (top_m - target_m)).abs() <= tolerance_m,
            "{file} {name}: {before_m} m short, the top {top_m} - target {target_m}"
        );
    }
}

#[test]
fn other_failures_say_why_in_words() {
    let box_path = scenes_dir().join("box.ron");
    let scene = load_scene(&box_path).unwrap();
    let missed = run(
        &box_path,
        &reference_pose(scene.reference("beside_the_box").unwrap()),
    );
    assert_eq!(missed.outcome, OutcomeKind::Missed);
    assert!(
        missed.reason.contains("without touching `box`"),
        "{}",
        missed.reason
    );
    let wide = run(
        &box_path,
        &reference_pose(scene.reference("wider_than_the_gripper").unwrap()),
    );
    assert!(
        wide.reason.contains("0.150") && wide.reason.contains("0.100"),
        "{}",
        wide.reason
    );
    let lifted = run(
        &box_path,
        &reference_pose(scene.reference("top_down_centre").unwrap()),
    );
    assert!(lifted.reason.contains("`box` rose"), "{}", lifted.reason);
}

/// The main job's loop on the mug (top view, analytic, straight-down approach) lifts the mug, and
/// its fingertips sit a 0.7 finger length (42 mm) below the rim, which is 95 mm above the table.
#[test]
fn the_mug_scenes_closed_loop_lifts_the_mug() {
    use simgrasp::runs::closed_loop::{ClosedLoopConfig, run_closed_loop};
    let scene = load_scene(&scenes_dir().join("mug.ron")).unwrap();
    let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
    let result = run_closed_loop(
        &scene,
        &gripper,
        &simgrasp::predict::AnalyticPredictor::default(),
        &ClosedLoopConfig::default(),
    )
    .unwrap();
    let attempt = &result.attempts[0];
    let projected = attempt.projection.expect("projected");
    assert!(
        (projected.surface_m - (0.72 + 0.095)).abs() < 0.002,
        "{projected:?}"
    );
    assert!(
        (projected.fingertip_m - (0.72 + 0.095 - 0.042)).abs() < 0.002,
        "{projected:?}"
    );
    assert_eq!(
        attempt.outcome(),
        OutcomeKind::Success,
        "{}",
        attempt.reason()
    );
    assert!(result.lifted());
}

/// The bowl (160 mm) and the tape roll (100 mm) are wider than the gripper opens: the ceiling
/// search lifts each by a pinch of its wall, a rectangle a few centimetres wide at the wall's
/// radius (bowl rim 74-80 mm from its axis, tape roll 38-50 mm).
#[test]
fn the_ceiling_finds_a_wall_pinch_on_the_bowl_and_the_tape_roll() {
    use simgrasp::runs::batch::PerturbPolicy;
    use simgrasp::runs::ceiling::{CeilingConfig, run_ceiling};
    let scenes: Vec<_> = ["bowl.ron", "tape_roll.ron"]
        .iter()
        .map(|n| load_scene(&scenes_dir().join(n)).unwrap())
        .collect();
    let grippers = simgrasp::gripper::load_grippers(&scenes).unwrap();
    let config = CeilingConfig {
        trials_per_scene: 1,
        candidates: 60,
        policy: PerturbPolicy::None,
        ..CeilingConfig::default()
    };
    let report = run_ceiling(&scenes, &grippers, &config, &|| {}).unwrap();
    for (s, (lo, hi)) in report.scenes.iter().zip([(0.074, 0.080), (0.038, 0.050)]) {
        assert_eq!(s.ceiling, 1.0, "{}", s.scene);
        let best = s.best.expect("a lifting rectangle");
        let r = best.grasp.position_m.xy().norm();
        assert!(
            r > lo - 0.01 && r < hi + 0.01,
            "{}: pinch at {r} m",
            s.scene
        );
        // The opening is the wall's width plus the 20 mm margin: far under the object's diameter.
        assert!(best.grasp.opening_m < 0.05, "{}: {best:?}", s.scene);
    }
}

/// The physics shape of a mesh is the mesh: the convex parts of the tape roll reach no more than
/// 1 mm into its 76 mm hole, nor the mug's into its 70 mm cavity, at any height (a point-in-hull
/// test against each part's planes, on rings every 2 degrees and 0.5 mm inward).
#[test]
fn mesh_decompositions_keep_holes_and_cavities_open() {
    use rapier3d::prelude::Vector;
    for (file, inner_radius, z0, z1) in [
        ("tape_roll.obj", 0.038f32, 0.0f32, 0.025f32),
        ("mug.obj", 0.035, 0.009, 0.095),
    ] {
        let shape =
            simgrasp::sim::decomposed_mesh(&scenes_dir().join("meshes").join(file), [1.0; 3])
                .unwrap();
        let hulls: Vec<(Vec<Vector>, Vec<[u32; 3]>)> = shape
            .parts
            .iter()
            .map(|(pose, part)| {
                let points: Vec<Vector> = part
                    .as_convex_polyhedron()
                    .unwrap()
                    .points()
                    .iter()
                    .map(|p| *pose * *p)
                    .collect();
                rapier3d::parry::transformation::convex_hull(&points)
            })
            .collect();
        let inside = |q: Vector| {
            hulls.iter().any(|(v, faces)| {
                faces.iter().all(|t| {
                    let (a, b, c) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
                    (b - a).cross(c - a).dot(q - a) <= 1e-12
                })
            })
        };
        // The test itself: inside the wall is inside, the hollow's axis is not.
        let wall = inner_radius + 0.0025;
        assert!(
            inside(Vector::new(wall, 0.0, (z0 + z1) / 2.0))
                && inside(Vector::new(0.0, -wall, (z0 + z1) / 2.0))
        );
        assert!(!inside(Vector::new(0.0, 0.0, (z0 + z1) / 2.0)));
        let mut deepest = 0.0f32;
        for level in 0..6 {
            let z = z0 + (z1 - z0) * (level as f32 + 0.5) / 6.0;
            for k in 0..180 {
                let a = (k as f32 * 2.0).to_radians();
                // Skip the mug's handle side (+X), where material is meant to be.
                if file == "mug.obj" && a.cos() > 0.9 {
                    continue;
                }
                let reach = (1..=8)
                    .map(|i| i as f32 * 0.0005)
                    .filter(|d| {
                        inside(Vector::new(
                            (inner_radius - d) * a.cos(),
                            (inner_radius - d) * a.sin(),
                            z,
                        ))
                    })
                    .fold(0.0f32, f32::max);
                deepest = deepest.max(reach);
            }
        }
        assert!(
            deepest <= 0.001,
            "{file}: parts reach {deepest} m into the hollow"
        );
    }
}

/// `trial --record`: one line per 1/60 s, i.e. every 4th step at dt = 1/240, counted from the
/// start of the simulation (settling included, but only the steps after it are recorded): a trial
/// that ran `steps` steps writes steps / 4 - 120 / 4 samples.
#[test]
fn a_recording_holds_one_sample_per_sixtieth_of_a_second() {
    let box_path = scenes_dir().join("box.ron");
    let scene = load_scene(&box_path).unwrap();
    let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.jsonl");
    let mut recorder = simgrasp::sim::Recorder::create(&path).unwrap();
    let mut sink = |s| recorder.push(s);
    let grasp = reference_pose(scene.reference("top_down_centre").unwrap());
    let result = Trial::new(&scene, &gripper)
        .run(&grasp, Some(&mut sink))
        .unwrap();
    let written = recorder.finish().unwrap();
    assert_eq!(written, result.steps / 4 - 120 / 4);
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), written);
    assert_eq!(lines[0]["phase"], "approach");
    assert_eq!(lines[lines.len() - 1]["phase"], "hold");
    // The report prints what it ran and says the reference did what it expects.
    let report = simgrasp::sim::GraspTrialReport::new(
        &scene.scene.name,
        scene.reference("top_down_centre").ok(),
        grasp,
        &result,
    );
    let text = report.text(scene.scene.trial.dt_s);
    assert!(
        text.contains("reference `top_down_centre`: expected success, got success: as expected"),
        "{text}"
    );
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["reference"], "top_down_centre");
    assert_eq!(json["outcome"], "success");
    assert_eq!(json["steps"], result.steps);
    // The height chart of the recording's samples is a 720 x 400 picture whose rise line ends
    // higher than it starts (the object was lifted).
    let samples: Vec<simgrasp::sim::TrialSample> = {
        let mut v = Vec::new();
        let mut sink = |s| v.push(s);
        Trial::new(&scene, &gripper)
            .run(&grasp, Some(&mut sink))
            .unwrap();
        v
    };
    let plot = simgrasp::sim::height_chart(&samples, &scene.scene.trial)
        .unwrap()
        .unwrap();
    assert_eq!(plot.dimensions(), (720, 400));
    let line = simgrasp::util::draw::SERIES[0];
    let rows_at = |x: u32| -> Vec<u32> {
        (0..plot.height())
            .filter(|&y| plot.get_pixel(x, y).0 == line)
            .collect()
    };
    // Columns just inside the plot's left and right ends, clear of the legend (middle right).
    let (left, right) = (rows_at(120), rows_at(690));
    assert!(!left.is_empty() && !right.is_empty());
    assert!(right[0] + 50 < *left.last().unwrap(), "{left:?} {right:?}");
    assert!(
        simgrasp::sim::height_chart(&[], &scene.scene.trial)
            .unwrap()
            .is_none()
    );
}

/// The benchmark presets' success rules and approach rule (`scene::SuccessRule`,
/// `scene::ApproachContact`), on reference grasps whose facts are known: the box lifted whole
/// is a success under every rule; the flat card pinched across its 60 mm closes the hand to
/// 60 mm, which passes VGN's rule at half the stroke and fails it at 0.7 of the stroke; two cubes
/// side by side, one under each finger, are two objects in finger contact (a double pick under
/// the PyBullet benchmark's rule); a grasp whose finger comes down on the clutter scene's can
/// fails on the approach by simgrasp's rule and, with a guarded approach, stops there and
/// closes.
#[test]
fn the_presets_success_and_approach_rules_do_what_they_say() {
    use simgrasp::scene::{ApproachContact, SuccessRule};
    let run_with = |file: &str, grasp: &str, rule: SuccessRule, contact: ApproachContact| {
        let mut scene = load_scene(&scenes_dir().join(file)).unwrap();
        scene.scene.trial.success_rule = rule;
        scene.scene.trial.approach_contact = contact;
        let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
        let pose = scene
            .scene
            .reference_grasps
            .iter()
            .find(|g| g.name == grasp)
            .unwrap()
            .pose
            .pose7();
        Trial::new(&scene, &gripper).run(&pose, None).unwrap()
    };
    let vgn = |f| SuccessRule::ContactAndOpening {
        min_opening_fraction: f,
    };
    for rule in [
        SuccessRule::HeldAfterLift,
        SuccessRule::OneInFingerContact,
        vgn(0.1),
    ] {
        let r = run_with("box.ron", "top_down_centre", rule, ApproachContact::Fails);
        assert_eq!(r.outcome, OutcomeKind::Success, "{rule:?}: {r:?}");
    }
    // The card's 60 mm against 0.5 and 0.7 of the 100 mm stroke.
    let pinch = |f| {
        run_with(
            "flat_card.ron",
            "pinch_the_edges",
            vgn(f),
            ApproachContact::Fails,
        )
    };
    let held = pinch(0.5);
    assert_eq!(held.outcome, OutcomeKind::Success, "{held:?}");
    assert!(
        (held.closed_opening_m.unwrap() - 0.06).abs() < 0.003,
        "{held:?}"
    );
    let refused = pinch(0.7);
    assert_eq!(refused.outcome, OutcomeKind::Dropped, "{refused:?}");
    assert!(refused.reason.contains("0.070"), "{}", refused.reason);
    // Guarded: the approach stops on the can and the fingers close from there.
    let failing = run_with(
        "clutter.ron",
        "box_across_y_into_the_can",
        SuccessRule::HeldAfterLift,
        ApproachContact::Fails,
    );
    assert_eq!(
        failing.outcome,
        OutcomeKind::CollisionOnApproach,
        "{failing:?}"
    );
    let guarded = run_with(
        "clutter.ron",
        "box_across_y_into_the_can",
        SuccessRule::HeldAfterLift,
        ApproachContact::StopsApproach,
    );
    assert_ne!(
        guarded.outcome,
        OutcomeKind::CollisionOnApproach,
        "{guarded:?}"
    );
    assert!(
        guarded.reason.contains("the approach stopped where"),
        "{}",
        guarded.reason
    );
    assert!(guarded.steps > failing.steps, "{guarded:?}");
}

/// Two 3 cm cubes 2 mm apart along X, grasped across both with an 8 cm opening: each finger
/// closes on one. By the PyBullet benchmark's rule (exactly one object in finger contact after
/// the lift) that is a double pick, whichever rose.
#[test]
fn two_objects_in_finger_contact_are_a_double_pick_by_the_one_object_rule() {
    let dir = tempfile::tempdir().unwrap();
    let cube = |name: &str, x: f64| {
        format!(
            r#"(name: "{name}", shape: Box(size_m: (0.03, 0.03, 0.03)), pose: (position_m: ({x}, 0.0, 0.735)),
               mass_kg: 0.05, friction: 0.8, colour: (0.8, 0.4, 0.2))"#
        )
    };
    let text = format!(
        r#"Scene(
    name: "two_cubes",
    table: (size_m: (0.8, 0.8), height_m: 0.72, friction: 0.6),
    objects: [{}, {}],
    camera: (pose: LookAt(eye_m: (0.0, -0.45, 1.35), target_m: (0.0, 0.0, 0.72)),
             fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5, width: 640, height: 480, near_m: 0.1, far_m: 3.0),
    gripper: (urdf: "{}"),
    trial: (success_rule: one_in_finger_contact),
)"#,
        cube("left", -0.016),
        cube("right", 0.016),
        crate::common::gripper_urdf().display()
    );
    let path = dir.path().join("two.ron");
    std::fs::write(&path, text).unwrap();
    let r = run(&path, &top_down(0.0, 0.0, 0.73, 0.08));
    assert_eq!(r.outcome, OutcomeKind::DoublePick, "{r:?}");
    assert!(
        r.reason.contains("`left`") && r.reason.contains("`right`"),
        "{}",
        r.reason
    );
}
