//! The trial's early stop (`sim::trial::early_stop`) against the full protocol: the same grasps
//! run both ways give the same outcome, the same fingers and forces, and the same figures to
//! within what an object at rest still creeps; and both of the rule's stops happen.

use crate::common::scenes_dir;
use rayon::prelude::*;
use simgrasp::grasp::outcome::OutcomeKind;
use simgrasp::gripper::GripperModel;
use simgrasp::runs::batch::{PerturbPolicy, perturb};
use simgrasp::scene::{LoadedScene, load_scene, load_scene_dir};
use simgrasp::sim::{TargetRule, Trial};

/// How far an object at rest may still creep between the early stop and the protocol's end, m.
const CREEP_M: f64 = 0.001;

/// The carton at half its friction (0.25: below Coulomb's 0.284 for its 800 g, as
/// `tests/it/sensitive.rs` works out), so its grasps drop it in the lift.
fn slippery_carton(dir: &std::path::Path) -> LoadedScene {
    let text = std::fs::read_to_string(scenes_dir().join("carton.ron")).unwrap();
    let robots = scenes_dir().join("../robots/");
    let text = text
        .replace("\"../robots/", &format!("\"{}", robots.display()))
        .replacen("friction: 0.5,", "friction: 0.25,", 1);
    let path = dir.join("carton.ron");
    std::fs::write(&path, text).unwrap();
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.scene.objects[0].friction, 0.25);
    scene
}

/// Every reference grasp of every library scene, of three perturbations of the carton and the
/// clutter scene (where the regression batch's drops and misses are), and of the slippery carton;
/// in the clutter scene also about whichever object the fingers close on.
#[test]
fn stopping_early_gives_the_full_protocols_outcomes() {
    let dir = tempfile::tempdir().unwrap();
    let mut scenes: Vec<(LoadedScene, TargetRule)> = load_scene_dir(&scenes_dir())
        .unwrap()
        .into_iter()
        .map(|s| (s, TargetRule::First))
        .collect();
    let library = scenes.clone();
    for (scene, _) in &library {
        if ["carton", "clutter"].contains(&scene.scene.name.as_str()) {
            for seed in 0..3 {
                let varied = perturb(scene, PerturbPolicy::Standard, seed).unwrap();
                scenes.push((varied, TargetRule::First));
            }
        }
        if scene.scene.name == "clutter" {
            scenes.push((scene.clone(), TargetRule::Grasped));
        }
    }
    scenes.push((slippery_carton(dir.path()), TargetRule::First));
    let cases: Vec<(usize, usize)> = (scenes.iter().enumerate())
        .flat_map(|(i, (s, _))| (0..s.scene.reference_grasps.len()).map(move |g| (i, g)))
        .collect();
    let runs: Vec<_> = cases
        .par_iter()
        .map(|&(i, g)| {
            let (scene, target) = &scenes[i];
            let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
            let reference = &scene.scene.reference_grasps[g];
            let grasp = reference.pose.pose7();
            let early = Trial::new(scene, &gripper).with_target(*target);
            let full = Trial::new(scene, &gripper)
                .with_target(*target)
                .full_protocol();
            let name = format!("{} / {} / {target:?}", scene.scene.name, reference.name);
            let early = early.run_in_clutter(&grasp, None).unwrap();
            let full = full.run_in_clutter(&grasp, None).unwrap();
            (name, early, full)
        })
        .collect();
    let mut stopped = std::collections::HashMap::<OutcomeKind, usize>::new();
    for (name, early, full) in &runs {
        let (e, f) = (&early.result, &full.result);
        assert_eq!(e.outcome, f.outcome, "{name}: {e:?}\n{f:?}");
        assert_eq!(e.fingers_in_contact, f.fingers_in_contact, "{name}");
        let within = |a: Option<f64>, b: Option<f64>, tolerance: f64, what: &str| {
            assert_eq!(a.is_some(), b.is_some(), "{name}: {what}");
            let (a, b) = (a.unwrap_or(0.0), b.unwrap_or(0.0));
            assert!((a - b).abs() <= tolerance, "{name}: {what} {a} against {b}");
        };
        // Closed on nothing, the fingers rest against their limit (what they creep is below a
        // micrometre); after a stop they touch nothing (what they would have felt is below a
        // micronewton); an object at rest creeps less than CREEP_M.
        within(
            e.closed_opening_m,
            f.closed_opening_m,
            1e-6,
            "closed opening, m",
        );
        within(
            e.peak_grip_force_n,
            f.peak_grip_force_n,
            1e-6,
            "peak grip, N",
        );
        within(e.lift_height_m, f.lift_height_m, CREEP_M, "lift, m");
        within(e.slip_m, f.slip_m, CREEP_M, "slip, m");
        assert_eq!(e.first_contact, f.first_contact, "{name}");
        assert_eq!(
            (early.target, &early.lifted),
            (full.target, &full.lifted),
            "{name}"
        );
        for (p, q) in early.final_poses.iter().zip(&full.final_poses) {
            let moved = (p.translation.vector - q.translation.vector).norm();
            assert!(
                moved <= CREEP_M,
                "{name}: an object {moved} m from the full protocol's end"
            );
        }
        assert!(e.steps <= f.steps, "{name}");
        if e.steps < f.steps {
            // Only the rule's two stops end a trial early, and only on a world at rest.
            assert!(
                [OutcomeKind::Missed, OutcomeKind::Dropped].contains(&e.outcome),
                "{name}: stopped early as {}",
                e.outcome
            );
            *stopped.entry(e.outcome).or_default() += 1;
        } else {
            assert_eq!(e, f, "{name}: run to the end, the same bits");
        }
    }
    // Both stops happen: the library's misses (beside the mug, the clutter scene) and the slippery
    // carton's drops.
    assert!(stopped.get(&OutcomeKind::Missed) > Some(&0), "{stopped:?}");
    assert!(stopped.get(&OutcomeKind::Dropped) > Some(&0), "{stopped:?}");
    eprintln!("{} trials, stopped early: {stopped:?}", runs.len());
}
