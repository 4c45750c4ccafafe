//! Scenes whose outcome turns on what a regression would change: the carton near the friction
//! threshold (a halved friction drops it; a grip just above Coulomb's threshold slips), the block
//! whose grasp angle decides (a prediction turned a quarter fails), and the standard
//! perturbation's ranges.

use crate::common::scenes_dir;
use simgrasp::Rgbd;
use simgrasp::grasp::outcome::OutcomeKind;
use simgrasp::grasp::{Grasp5, GraspLimits, RejectionKind, wrap_half_turn};
use simgrasp::gripper::GripperModel;
use simgrasp::predict::{AnalyticPredictor, Predictor};
use simgrasp::runs::batch::{PerturbPolicy, perturb};
use simgrasp::runs::closed_loop::{ClosedLoopConfig, run_closed_loop};
use simgrasp::scene::{CameraPose, LoadedScene, load_scene};
use simgrasp::sim::{Trial, TrialResult};

/// The parallel gripper's squeeze, each finger (robots/parallel_gripper.urdf: effort 15 N).
const EFFORT_N: f64 = 15.0;
/// The lift's peak acceleration: 6 h / T^2 with T = 1.5 h / v (h = 0.2 m, v = 0.25 m/s), m/s^2.
const LIFT_PEAK_M_S2: f64 = 6.0 * 0.2 / (1.2 * 1.2);

/// The least friction coefficient with which two fingers of [`EFFORT_N`] hold `mass_kg` through
/// the lift (Coulomb: 2 mu F >= m (g + a)).
fn critical_friction(mass_kg: f64) -> f64 {
    mass_kg * (9.81 + LIFT_PEAK_M_S2) / (2.0 * EFFORT_N)
}

/// `scenes/NAME.ron` with its one object's friction and mass set, written to `dir` (the gripper's
/// path made absolute).
fn scene_with(dir: &std::path::Path, name: &str, friction: f64, mass_kg: f64) -> LoadedScene {
    let text = std::fs::read_to_string(scenes_dir().join(format!("{name}.ron"))).unwrap();
    let robots = scenes_dir().join("../robots/");
    let text = text
        .replace("\"../robots/", &format!("\"{}", robots.display()))
        .replacen("friction: 0.5,", &format!("friction: {friction},"), 1)
        .replacen("mass_kg: 0.8,", &format!("mass_kg: {mass_kg},"), 1);
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    let scene = load_scene(&path).unwrap();
    let object = &scene.scene.objects[0];
    assert_eq!(
        (object.friction, object.mass_kg),
        (friction, mass_kg),
        "{name}"
    );
    scene
}

/// The scene's reference grasp `name`, tried.
fn reference(scene: &LoadedScene, name: &str) -> TrialResult {
    let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
    let grasp = (scene.scene.reference_grasps.iter())
        .find(|g| g.name == name)
        .unwrap();
    Trial::new(scene, &gripper)
        .run(&grasp.pose.pose7(), None)
        .unwrap()
}

/// The carton (800 g, friction 0.5) needs mu >= 0.284 by Coulomb: held at 0.5 (1.76 times it),
/// dropped at the halved 0.25 (0.88 times it: 2 x 0.25 x 15 = 7.5 N against 0.8 x 10.64 = 8.5 N).
#[test]
fn a_halved_friction_drops_the_carton_as_coulomb_says() {
    let dir = tempfile::tempdir().unwrap();
    let critical = critical_friction(0.8);
    assert!((critical - 0.2837).abs() < 1e-3, "{critical}");
    let held = reference(
        &scene_with(dir.path(), "carton", 0.5, 0.8),
        "top_down_centre",
    );
    assert_eq!(held.outcome, OutcomeKind::Success, "{held:?}");
    let halved = reference(
        &scene_with(dir.path(), "carton", 0.25, 0.8),
        "top_down_centre",
    );
    assert!(0.25 < critical);
    assert_eq!(halved.outcome, OutcomeKind::Dropped, "{halved:?}");
}

/// A 1 kg carton at friction 0.4: 1.13 times Coulomb's 0.355, so the squeeze bears its weight
/// (2 x 0.4 x 15 = 12 N against 10.6 N) and both fingers keep it; but rapier's contacts creep
/// under a load this close to their limit, and it slides down the pads by more than the 20 mm slip
/// threshold, so it rises less than the 0.15 m success needs: `slipped`, neither success nor drop.
#[test]
fn a_grip_just_above_the_threshold_slips() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_with(dir.path(), "carton", 0.4, 1.0);
    let ratio = 0.4 / critical_friction(1.0);
    assert!((ratio - 1.128).abs() < 1e-3, "{ratio}");
    let r = reference(&scene, "top_down_centre");
    assert_eq!(r.outcome, OutcomeKind::Slipped, "{r:?}");
    let trial = &scene.scene.trial;
    let (rise, slip) = (r.lift_height_m.unwrap(), r.slip_m.unwrap());
    assert!(slip > trial.slip_threshold_m, "{r:?}");
    assert!(
        rise < trial.success_lift_fraction * trial.lift_height_m,
        "{r:?}"
    );
    // What it lost in the hand is what it did not rise: the palm rose the full lift height.
    assert!(
        (rise + slip - trial.lift_height_m).abs() < 0.005,
        "rise {rise} + slip {slip} against the lift {}",
        trial.lift_height_m
    );
}

/// The analytic predictor with every rectangle turned a quarter.
struct Turned(AnalyticPredictor);

impl Predictor for Turned {
    fn name(&self) -> &str {
        "turned"
    }
    fn predict(&self, rgbd: &Rgbd) -> simgrasp::Result<Vec<Grasp5>> {
        Ok(turned(self.0.predict(rgbd)?))
    }
    fn predict_for(&self, rgbd: &Rgbd, limits: &GraspLimits) -> simgrasp::Result<Vec<Grasp5>> {
        Ok(turned(self.0.predict_for(rgbd, limits)?))
    }
}

/// `rects` turned a quarter about their centres.
fn turned(rects: Vec<Grasp5>) -> Vec<Grasp5> {
    let turn = |g: Grasp5| Grasp5 {
        angle_rad: wrap_half_turn(g.angle_rad + std::f64::consts::FRAC_PI_2),
        ..g
    };
    rects.into_iter().map(turn).collect()
}

/// The block is 15 cm long and 4 cm across: the analytic predictor's best rectangle closes across
/// it and lifts it; the same rectangle turned a quarter closes along it, where the fingers would
/// land on its ends (15 cm apart, the gripper opens 10 cm), so the projection refuses it and
/// nothing is lifted. One rectangle tried, as the CI's analytic batch does (`--screen 1`): the
/// predictor's other proposals include a rectangle across the block at other angles, which
/// screening would find either way.
#[test]
fn a_prediction_turned_a_quarter_fails_on_the_block() {
    let scene = load_scene(&scenes_dir().join("block.ron")).unwrap();
    let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
    let config = ClosedLoopConfig {
        screen: 1,
        ..Default::default()
    };
    let analytic = AnalyticPredictor::default();
    let straight = run_closed_loop(&scene, &gripper, &analytic, &config).unwrap();
    assert!(straight.lifted(), "{}", straight.text());
    let best = straight.attempts[0].rectangle;
    // Across the block (it lies along image x): closing along image y, +-15 degrees.
    let from_vertical = (best.angle_rad.abs() - std::f64::consts::FRAC_PI_2).abs();
    assert!(from_vertical < 15f64.to_radians(), "{best:?}");
    let turned = run_closed_loop(&scene, &gripper, &Turned(analytic), &config).unwrap();
    assert!(!turned.lifted(), "{}", turned.text());
    let attempt = &turned.attempts[0];
    assert_eq!(attempt.rectangle.x_px, best.x_px);
    assert!(attempt.trial.is_none(), "{}", turned.text());
    let rejection = attempt.rejection.as_ref().expect("refused");
    assert_eq!(rejection.kind, RejectionKind::JawsBlocked, "{rejection:?}");
}

/// The standard perturbation (docs/batch.md): each object +-1 cm in X and Y, turned +-15 degrees
/// about the vertical, friction and mass x[0.8, 1.2], the camera's eye +-1 cm on each axis, all
/// uniform. Over 2,000 seeds every draw lies inside its range, and each range is used to within
/// 2% of both ends (a uniform draw misses the outer 1% of one end 2,000 times with probability
/// 0.99^2000 = 2e-9: a range narrowed by the code, not chance, fails this).
#[test]
fn the_standard_perturbation_draws_over_its_whole_ranges() {
    let scene = load_scene(&scenes_dir().join("box.ron")).unwrap();
    let base = &scene.scene.objects[0];
    let eye = |s: &LoadedScene| match &s.scene.view_spec(s.view).unwrap().pose {
        CameraPose::LookAt { eye_m, .. } => *eye_m,
        other => panic!("the box's top view is a look-at camera: {other:?}"),
    };
    let base_eye = eye(&scene);
    // Per measure: the least and the most drawn, and the range's ends.
    let ranges = [
        ("x", -0.01, 0.01),
        ("y", -0.01, 0.01),
        ("yaw", -15f64.to_radians(), 15f64.to_radians()),
        ("friction", 0.8, 1.2),
        ("mass", 0.8, 1.2),
        ("eye x", -0.01, 0.01),
        ("eye y", -0.01, 0.01),
        ("eye z", -0.01, 0.01),
    ];
    let mut seen = vec![(f64::INFINITY, f64::NEG_INFINITY); ranges.len()];
    for seed in 0..2000 {
        let varied = perturb(&scene, PerturbPolicy::Standard, seed).unwrap();
        let o = &varied.scene.objects[0];
        let (r, p, yaw) = o.pose.rpy_rad;
        assert!(
            r.abs() < 1e-9 && p.abs() < 1e-9,
            "seed {seed}: tilted {r} {p}"
        );
        let e = eye(&varied);
        let drawn = [
            o.pose.position_m.0 - base.pose.position_m.0,
            o.pose.position_m.1 - base.pose.position_m.1,
            yaw,
            o.friction / base.friction,
            o.mass_kg / base.mass_kg,
            e.0 - base_eye.0,
            e.1 - base_eye.1,
            e.2 - base_eye.2,
        ];
        assert_eq!(o.pose.position_m.2, base.pose.position_m.2, "seed {seed}");
        for ((value, (lo, hi)), (name, min, max)) in drawn.iter().zip(&mut seen).zip(&ranges) {
            assert!(
                (min - 1e-12..=max + 1e-12).contains(value),
                "seed {seed}: {name} {value} outside [{min}, {max}]"
            );
            *lo = lo.min(*value);
            *hi = hi.max(*value);
        }
    }
    for ((lo, hi), (name, min, max)) in seen.iter().zip(&ranges) {
        let margin = 0.02 * (max - min);
        assert!(
            *lo < min + margin && *hi > max - margin,
            "{name}: drew [{lo}, {hi}] of [{min}, {max}]"
        );
    }
    // The same seed, the same scene; another seed, another.
    let again = perturb(&scene, PerturbPolicy::Standard, 7).unwrap();
    assert_eq!(
        again.scene,
        perturb(&scene, PerturbPolicy::Standard, 7).unwrap().scene
    );
    assert_ne!(
        again.scene,
        perturb(&scene, PerturbPolicy::Standard, 8).unwrap().scene
    );
}
