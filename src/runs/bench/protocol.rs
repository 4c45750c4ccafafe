//! The field's benchmark rules as presets (`simgrasp bench --protocol`): per preset, the gripper,
//! the camera, objects per round, rounds, the tries per isolated object, the failures in a row
//! that end a round, the success rule, what a touch while approaching does, the lift, the
//! objects' scales and friction. A preset copies a benchmark's rules, not its perception: VGN's
//! own method reads a multi-view TSDF and plans 6-D grasps, the PyBullet UR5 benchmark's
//! GR-ConvNet reads one 224 x 224 top view; a planar predictor here looks from the one camera the
//! preset names, and the table states are placed as simgrasp places them (see docs/bench.md).
//!
//! Where each rule comes from (repository and file; the figures are quoted in the comments):
//! - `simgrasp`: simgrasp's own rules (the defaults of every other setting).
//! - `pybullet-ur5`: JeroenOudeVrielink/ur5-robotic-grasping (the environment of GR-ConvNet's
//!   PyBullet benchmark logs): `environment/env.py`, `environment/utilities.py`,
//!   `grasp_generator.py`, `evaluate.py`.
//! - `vgn-rules`: ethz-asl/vgn: `src/vgn/simulation.py`, `scripts/sim_grasp.py`,
//!   `src/vgn/experiments/clutter_removal.py`.

use super::Scenario;
use crate::scene::{ApproachContact, CameraPose, CameraSpec, SuccessRule};
use serde::{Deserialize, Serialize};

/// A benchmark's rules.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// simgrasp's own rules.
    #[default]
    Simgrasp,
    /// The PyBullet UR5 benchmark of GR-ConvNet's logs: a Robotiq 2F-140, a 224 x 224 top view
    /// from 1.115 m, one object in finger contact after the lift, no approach check.
    PybulletUr5,
    /// VGN's clutter removal: the Franka hand, VGN's camera 30 degrees off vertical, contact and
    /// an opening above 10% of the stroke after a 10 cm retreat, 2 failures in a row.
    VgnRules,
}

/// The table top's height in every bench scene, m ([`crate::runs::authoring::TABLE_HEIGHT_M`]).
const TABLE_TOP_M: f64 = crate::runs::authoring::TABLE_HEIGHT_M;

/// What a preset sets.
#[derive(Debug, Clone, PartialEq)]
pub struct ProtocolRules {
    /// The gripper, a name in robots/.
    pub gripper: &'static str,
    /// The camera the tables are seen from (`None`: the library's top view).
    pub camera: Option<CameraSpec>,
    /// Objects per packed or pile round.
    pub objects_per_round: usize,
    /// Packed and pile rounds (isolated: every object of the library).
    pub rounds: usize,
    /// Tries per isolated object.
    pub attempts: usize,
    /// Failed attempts in a row that end a packed or pile round.
    pub max_consecutive_failures: usize,
    /// The trial's settings the preset changes.
    pub trial: BenchTrial,
    /// The range each object's scale is drawn from per round (on a 0.05 grid, so the
    /// decomposition cache holds a few per object); (1, 1) leaves the library's sizes.
    pub object_scale: (f64, f64),
    /// Every object's friction coefficient instead of the library's (`None`: the library's).
    pub friction: Option<f64>,
    /// Where the rules come from, for reports.
    pub source: &'static str,
}

/// The trial settings a preset changes in every table state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BenchTrial {
    /// What counts as a success.
    pub success_rule: SuccessRule,
    /// What a touch while approaching does.
    pub approach_contact: ApproachContact,
    /// How far the gripper lifts (or retreats), m.
    pub lift_height_m: f64,
}

impl Default for BenchTrial {
    fn default() -> Self {
        let t = crate::scene::TrialConfig::default();
        Self {
            success_rule: t.success_rule,
            approach_contact: t.approach_contact,
            lift_height_m: t.lift_height_m,
        }
    }
}

impl BenchTrial {
    /// `trial` with these settings.
    pub fn apply(&self, trial: &mut crate::scene::TrialConfig) {
        trial.success_rule = self.success_rule;
        trial.approach_contact = self.approach_contact;
        trial.lift_height_m = self.lift_height_m;
    }
}

/// A camera straight down at the table's centre from `height_m` above its top, `size_px` square,
/// `fov_deg` vertical field of view (image up = world +Y).
fn straight_down(height_m: f64, size_px: u32, fov_deg: f64) -> CameraSpec {
    let f = f64::from(size_px) / 2.0 / (fov_deg.to_radians() / 2.0).tan();
    let c = f64::from(size_px) / 2.0 - 0.5;
    CameraSpec {
        pose: CameraPose::LookAt {
            eye_m: (0.0, 0.0, TABLE_TOP_M + height_m),
            target_m: (0.0, 0.0, TABLE_TOP_M),
            up: (0.0, 1.0, 0.0),
        },
        fx: f,
        fy: f,
        cx: c,
        cy: c,
        width: size_px,
        height: size_px,
        near_m: 0.1,
        far_m: 3.0,
    }
}

impl Protocol {
    /// The name on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Protocol::Simgrasp => "simgrasp",
            Protocol::PybulletUr5 => "pybullet-ur5",
            Protocol::VgnRules => "vgn-rules",
        }
    }

    /// The preset's rules for `scenario`.
    pub fn rules(self, scenario: Scenario) -> ProtocolRules {
        match self {
            Protocol::Simgrasp => simgrasp_rules(),
            Protocol::PybulletUr5 => pybullet_ur5_rules(),
            Protocol::VgnRules => vgn_rules(scenario),
        }
    }
}

/// simgrasp's own rules (docs/bench.md).
fn simgrasp_rules() -> ProtocolRules {
    ProtocolRules {
        gripper: "parallel_gripper",
        camera: None,
        objects_per_round: 5,
        rounds: super::DEFAULT_ROUNDS,
        attempts: 3,
        max_consecutive_failures: 3,
        trial: BenchTrial::default(),
        object_scale: (1.0, 1.0),
        friction: None,
        source: "simgrasp's own rules (docs/bench.md)",
    }
}

/// The PyBullet UR5 benchmark's rules, from its code. env.py: `Camera((center_x, center_y, 1.9),
/// (center_x, center_y, 0.785), 0.2, 2.0, (224, 224), 40)`, the table top at 0.785
/// (grasp_generator.py: DIST_BACKGROUND = 1.115); 5 objects a trial, 100 trials, `straight_fails <
/// 3`; success (`check_grasped_id` after the lift): exactly one object touching the finger pads;
/// the arm is driven down with no approach check; after closing the gripper rises to z = 1.25,
/// 0.465 m above the table; `load_obj`: lateralFriction = 1.
fn pybullet_ur5_rules() -> ProtocolRules {
    ProtocolRules {
        gripper: "robotiq_2f_140",
        camera: Some(straight_down(1.115, 224, 40.0)),
        objects_per_round: 5,
        rounds: 100,
        attempts: 3,
        max_consecutive_failures: 3,
        trial: BenchTrial {
            success_rule: SuccessRule::OneInFingerContact,
            approach_contact: ApproachContact::StopsApproach,
            lift_height_m: 0.45,
        },
        object_scale: (1.0, 1.0),
        friction: Some(1.0),
        source: "JeroenOudeVrielink/ur5-robotic-grasping: environment/env.py, environment/utilities.py, grasp_generator.py, evaluate.py",
    }
}

/// VGN's clutter-removal rules, from its code. simulation.py: CameraIntrinsic(640, 480, 540.0,
/// 540.0, 320.0, 240.0), views at r = 2 x size = 0.6 m from the workspace centre, theta = pi / 6;
/// the Panda hand; `check_success`: contact and `gripper.read() > 0.1 * max_opening_width`; retreat
/// 0.1 m; approach with `abort_on_contact`; pile scale U(0.8, 1.0), packed U(0.7, 0.9).
/// clutter_removal.py: 5 objects, MAX_CONSECUTIVE_FAILURES = 2; sim_grasp.py: 100 rounds. Lateral
/// friction 1.0 (the later code's `lateral_friction: 1.0`; the paper's code leaves it to the object
/// URDFs).
fn vgn_rules(scenario: Scenario) -> ProtocolRules {
    let r = 0.6;
    let theta = std::f64::consts::FRAC_PI_6;
    ProtocolRules {
        gripper: "franka_hand",
        camera: Some(CameraSpec {
            pose: CameraPose::LookAt {
                eye_m: (r * theta.sin(), 0.0, TABLE_TOP_M + r * theta.cos()),
                target_m: (0.0, 0.0, TABLE_TOP_M),
                up: (0.0, 0.0, 1.0),
            },
            fx: 540.0,
            fy: 540.0,
            cx: 320.0,
            cy: 240.0,
            width: 640,
            height: 480,
            near_m: 0.1,
            far_m: 2.0,
        }),
        objects_per_round: 5,
        rounds: 100,
        attempts: 3,
        max_consecutive_failures: 2,
        trial: BenchTrial {
            success_rule: SuccessRule::ContactAndOpening {
                min_opening_fraction: 0.1,
            },
            approach_contact: ApproachContact::Fails,
            lift_height_m: 0.10,
        },
        object_scale: match scenario {
            Scenario::Packed => (0.7, 0.9),
            Scenario::Pile => (0.8, 1.0),
            Scenario::Isolated => (1.0, 1.0),
        },
        friction: Some(1.0),
        source: "ethz-asl/vgn: src/vgn/simulation.py, src/vgn/experiments/clutter_removal.py, scripts/sim_grasp.py",
    }
}

/// The scale step object scales are drawn on.
pub const SCALE_STEP: f64 = 0.05;

/// A scale drawn from `range` on the [`SCALE_STEP`] grid, from `u` in [0, 1).
pub fn scale_from(range: (f64, f64), u: f64) -> f64 {
    let steps = ((range.1 - range.0) / SCALE_STEP).round().max(0.0) as usize;
    let k = ((u * (steps + 1) as f64) as usize).min(steps);
    range.0 + k as f64 * SCALE_STEP
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pybullet_camera_sees_the_benchmarks_field() {
        // 224 px over a 40 degree field: f = 112 / tan(20 deg) = 307.7 px; 1.115 m up it sees
        // 2 x 1.115 x tan(20 deg) = 0.812 m across.
        let c = straight_down(1.115, 224, 40.0);
        assert!((c.fx - 307.72).abs() < 0.01, "{c:?}");
        let across_m = f64::from(c.width) * 1.115 / c.fx;
        assert!((across_m - 0.8117).abs() < 1e-3, "{across_m}");
    }

    #[test]
    fn scales_fall_on_the_grid_within_the_range() {
        // 0.7 to 0.9 in 0.05 steps: five values, each drawn for a fifth of [0, 1).
        let got: Vec<f64> = [0.0, 0.19, 0.2, 0.5, 0.99]
            .map(|u| scale_from((0.7, 0.9), u))
            .to_vec();
        let want = [0.7, 0.7, 0.75, 0.8, 0.9];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        assert_eq!(scale_from((1.0, 1.0), 0.7), 1.0);
    }
}

/// The counts a run may set instead of its protocol's (`None`: the preset's).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RuleOverrides {
    /// Rounds (isolated: the first R objects of the library; default all of them).
    pub rounds: Option<usize>,
    /// Objects per packed or pile round.
    pub objects_per_round: Option<usize>,
    /// Tries per isolated object.
    pub attempts: Option<usize>,
    /// Failed attempts in a row that end a packed or pile round.
    pub max_consecutive_failures: Option<usize>,
}

impl super::ScenarioConfig {
    /// The settings of `scenario` under `protocol`'s rules, its counts replaced where
    /// `overrides` gives them; the seed, view and projection at their defaults.
    pub fn from_rules(scenario: Scenario, protocol: Protocol, overrides: RuleOverrides) -> Self {
        let rules = protocol.rules(scenario);
        Self {
            scenario,
            rounds: match (overrides.rounds, scenario) {
                (Some(r), _) => Some(r),
                (None, Scenario::Isolated) => None,
                (None, _) => Some(rules.rounds),
            },
            objects_per_round: overrides
                .objects_per_round
                .unwrap_or(rules.objects_per_round),
            attempts: overrides.attempts.unwrap_or(rules.attempts),
            max_consecutive_failures: overrides
                .max_consecutive_failures
                .unwrap_or(rules.max_consecutive_failures),
            protocol,
            trial: rules.trial,
            camera: rules.camera,
            object_scale: rules.object_scale,
            friction: rules.friction,
            ..Default::default()
        }
    }
}
