//! The field's grippers in robots/ (Robotiq 2F-85 and 2F-140, the Franka hand): each URDF's
//! stroke, pads, finger length, force limit and mass pinned to the figures of the data sheet its
//! comment cites (typed here from the data sheet, not read from the URDF); Coulomb's threshold
//! 2 mu F = m (g + a) for each, dropped below and held above; and the box scene's reference grasp
//! lifting with each.

use crate::common::{top_down, write_box_scene};
use simgrasp::grasp::outcome::OutcomeKind;
use simgrasp::gripper::GripperModel;
use simgrasp::scene::load_scene;
use simgrasp::sim::Trial;
use std::path::PathBuf;

/// What a data sheet says of a gripper, in metres, newtons and kilograms.
struct Sheet {
    /// The file in robots/.
    file: &'static str,
    /// The widest opening between the pads.
    stroke_m: f64,
    /// The pad's width across the closing direction.
    pad_width_m: f64,
    /// How far the fingers reach along the approach (the pad's length for the Robotiqs).
    finger_length_m: f64,
    /// The finger's thickness along the closing direction.
    finger_thickness_m: f64,
    /// The force limit the URDF gives each finger.
    force_n: f64,
    /// The whole gripper.
    mass_kg: f64,
    /// From the mounting flange to the fingertips, open.
    flange_to_tips_m: f64,
}

/// Robotiq's 2F-85 & 2F-140 instruction manual (e-Series, 2019), section 6 and Fig. 6-1; Franka
/// Emika's Panda data sheet (hand) with franka_description's finger geometry and masses.
const SHEETS: [Sheet; 3] = [
    Sheet {
        file: "robotiq_2f_85.urdf",
        stroke_m: 0.085,
        pad_width_m: 0.022,
        finger_length_m: 0.038,
        finger_thickness_m: 0.0065,
        force_n: 235.0,
        mass_kg: 0.925,
        flange_to_tips_m: 0.1493,
    },
    Sheet {
        file: "robotiq_2f_140.urdf",
        stroke_m: 0.140,
        pad_width_m: 0.027,
        finger_length_m: 0.070,
        finger_thickness_m: 0.00635,
        force_n: 125.0,
        mass_kg: 1.025,
        flange_to_tips_m: 0.2098,
    },
    Sheet {
        file: "franka_hand.urdf",
        stroke_m: 0.080,
        pad_width_m: 0.0175,
        finger_length_m: 0.0545,
        finger_thickness_m: 0.0152,
        force_n: 70.0,
        mass_kg: 0.76,
        flange_to_tips_m: 0.1129,
    },
];

fn urdf(file: &str) -> PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(file)
}

#[test]
fn each_field_gripper_matches_its_data_sheet() {
    for sheet in &SHEETS {
        let model = GripperModel::load(&urdf(sheet.file)).unwrap();
        let g = model.geometry();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
        let name = sheet.file;
        assert!(close(g.max_opening_m, sheet.stroke_m), "{name}: {g:?}");
        assert!(close(g.min_opening_m, 0.0), "{name}: {g:?}");
        assert!(close(g.pad_width_m(), sheet.pad_width_m), "{name}: {g:?}");
        assert!(
            close(g.finger_length_m(), sheet.finger_length_m),
            "{name}: {g:?}"
        );
        assert!(
            close(g.finger_thickness_m(), sheet.finger_thickness_m),
            "{name}: {g:?}"
        );
        for f in &model.fingers {
            assert!(close(f.effort_n, sheet.force_n), "{name}: {}", f.effort_n);
        }
        let mass = model.palm.mass_kg + model.fingers.iter().map(|f| f.link.mass_kg).sum::<f64>();
        assert!(close(mass, sheet.mass_kg), "{name}: {mass}");
        // The tool frame (midway between the fingertips) the flange-to-tip length from the palm
        // frame's origin (the flange), along the approach.
        let t = model.palm_from_tool.translation.vector;
        assert!(
            close(t.z, sheet.flange_to_tips_m) && t.xy().norm() < 1e-9,
            "{name}: {t:?}"
        );
        assert!(close(g.tip_z_m(), 0.0), "{name}: {g:?}");
    }
    // The names `--gripper` takes resolve to these files.
    for (name, file) in [
        ("robotiq_2f_85", "robotiq_2f_85.urdf"),
        ("robotiq_2f_140", "robotiq_2f_140.urdf"),
        ("franka_hand", "franka_hand.urdf"),
        ("parallel_gripper", "parallel_gripper.urdf"),
    ] {
        let found = simgrasp::gripper::resolve(name).unwrap();
        assert_eq!(found.file_name().unwrap(), file);
    }
    let e = simgrasp::gripper::resolve("robotiq_3f")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("robotiq_2f_140") && e.contains("franka_hand"),
        "{e}"
    );
}

/// A 5 cm cube of 0.4 kg squeezed with `force_n` per finger (the trial's `closing_effort_n`: the
/// Robotiqs at their data sheets' lowest force setting, 20 N and 10 N; the Franka hand at 20 N)
/// and lifted 0.2 m at 0.25 m/s: the smoothstep's peak acceleration is 6 h / T^2 with
/// T = 1.5 h / v, 0.833 m/s^2, so Coulomb's grip holds when 2 mu F >= m (g + a): mu = 0.106 at
/// 20 N, 0.213 at 10 N. At 0.9 of it the cube falls out of the hand (it cannot even hang at rest:
/// 2 mu F < m g), at 1.1 of it the cube is lifted and held.
#[test]
fn each_field_gripper_drops_below_and_holds_above_coulombs_threshold() {
    let h: f64 = 0.2;
    let a = 6.0 * h / (1.5 * h / 0.25_f64).powi(2);
    assert!((a - 0.8333).abs() < 1e-3, "{a}");
    let mass_kg = 0.4;
    let dir = tempfile::tempdir().unwrap();
    for (file, force_n, by_hand) in [
        ("robotiq_2f_85.urdf", 20.0, 0.1064),
        ("robotiq_2f_140.urdf", 10.0, 0.2128),
        ("franka_hand.urdf", 20.0, 0.1064),
    ] {
        let critical = mass_kg * (9.81 + a) / (2.0 * force_n);
        assert!((critical - by_hand).abs() < 1e-4, "{file}: {critical}");
        assert!(2.0 * 0.9 * critical * force_n < mass_kg * 9.81);
        for (mu, expected) in [
            (critical * 0.9, OutcomeKind::Dropped),
            (critical * 1.1, OutcomeKind::Success),
        ] {
            let path = write_box_scene(
                dir.path(),
                0.05,
                mass_kg,
                mu,
                &urdf(file),
                &format!("closing_effort_n: Some({force_n})"),
            );
            let scene = load_scene(&path).unwrap();
            let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
            let r = Trial::new(&scene, &gripper)
                .run(&top_down(0.0, 0.0, 0.75, 0.07), None)
                .unwrap();
            assert_eq!(r.outcome, expected, "{file} at mu {mu:.3}: {r:?}");
        }
    }
}

/// The box scene's straight-down reference grasp (opening 0.08 m, fingertips 3 cm below the 5 cm
/// box's top) lifts the box with each field gripper given in place of the scene's.
#[test]
fn the_box_scenes_reference_grasp_lifts_with_each_field_gripper() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let scene = load_scene(&dir.join("box.ron")).unwrap();
    let reference = scene
        .scene
        .reference_grasps
        .iter()
        .find(|g| g.name == "top_down_centre")
        .unwrap()
        .pose
        .pose7();
    for sheet in &SHEETS {
        let with = scene.with_gripper(&urdf(sheet.file));
        let gripper = GripperModel::load(&with.gripper_urdf).unwrap();
        assert_eq!(gripper.name, sheet.file.trim_end_matches(".urdf"));
        let r = Trial::new(&with, &gripper).run(&reference, None).unwrap();
        assert_eq!(r.outcome, OutcomeKind::Success, "{}: {r:?}", sheet.file);
    }
}
