//! The lift trial: settle the scene; place the open gripper at a pre-grasp pose back along the
//! approach axis; approach; close under the force limit; lift; hold; then say what happened.
//!
//! The approach runs at constant speed; the lift follows a smoothstep (peak speed
//! `lift_speed_m_s`, peak acceleration 6 h / T^2 with T = 1.5 h / v), so the load a grasp must
//! carry is known: m (g + a). The object of interest is the scene's first object, or in the
//! clearing scenarios the one the fingers close on ([`TargetRule`]). What the outcomes mean,
//! checked in this order (see [`classify`], the one place success is defined):
//! - `Unreachable`: the grasp's opening is wider than the gripper's widest (nothing simulated);
//! - `PhysicsUnstable`: a non-finite pose or an object faster than `runaway_speed_m_s`;
//! - `CollisionOnApproach`: any gripper collider touched an object or the table before closing;
//! - `Missed`: after closing, neither finger touches the object;
//! - `DoublePick` (clearing scenarios only): two or more objects rose with the gripper by at
//!   least the success fraction of the lift height;
//! - `Success`: the object rose at least `success_lift_fraction` x `lift_height_m` and both
//!   fingers still touch it at the end of the hold;
//! - `Slipped`: both fingers still touch it, but it moved in the hand by more than
//!   `slip_threshold_m` (so it did not rise enough);
//! - `Dropped`: anything else: the fingers closed on the object and lost it.
//!
//! A trial stops before the protocol's end when its outcome can no longer change (`early_stop`:
//! a closing on nothing at rest, an object lost and at rest below the risen gripper);
//! [`Trial::full_protocol`] runs every step.

use super::convert::from_pose;
use super::gripper::GripperBodies;
use super::world::SimWorld;
use crate::grasp::Pose7;
use crate::grasp::outcome::OutcomeKind;
use crate::gripper::GripperModel;
use crate::scene::{ApproachContact, LoadedScene, SuccessRule};
use crate::util::error::Result;
use nalgebra::{Isometry3, Translation3, Vector3};
use rapier3d::prelude::ColliderHandle;
use serde::Serialize;

mod early_stop;
mod measure;
mod phases;

/// A phase of the trial protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Moving in from the pre-grasp pose, fingers open.
    Approach,
    /// Closing the fingers.
    Close,
    /// Raising the palm.
    Lift,
    /// Holding at the top.
    Hold,
}

impl Phase {
    /// The lowercase name, as in recordings.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Approach => "approach",
            Phase::Close => "close",
            Phase::Lift => "lift",
            Phase::Hold => "hold",
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What a trial measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialResult {
    /// What happened.
    pub outcome: OutcomeKind,
    /// `outcome == Success`.
    pub success: bool,
    /// How far the object rose from its settled pose by the end, m (`None`: not measured, when
    /// nothing was simulated, the physics went unstable, or the clearing scenarios' closing found
    /// no object to be about).
    pub lift_height_m: Option<f64>,
    /// How far the object moved relative to the palm between the end of closing and the end, m
    /// (`None` when closing never ended on the object: unreachable, a collision on the approach,
    /// missed, unstable).
    pub slip_m: Option<f64>,
    /// Largest grip force: the mean of the two fingers' squeeze on the object (contact force
    /// along each finger's closing axis), N (`None` when the gripper was never placed:
    /// unreachable).
    pub peak_grip_force_n: Option<f64>,
    /// The grip force at the end (as `peak_grip_force_n`), N (`None` when unreachable or
    /// unstable).
    pub final_grip_force_n: Option<f64>,
    /// Fingertip opening when closing ended (or the approach stopped the trial), m (`None` when
    /// unreachable or unstable).
    pub closed_opening_m: Option<f64>,
    /// Fingers touching the object at the end (0, 1 or 2).
    pub fingers_in_contact: usize,
    /// Physics steps simulated, settling included.
    pub steps: usize,
    /// The first contact that decided the outcome: for `collision_on_approach`, what the gripper
    /// touched first; otherwise the first contact of a finger with anything while closing.
    pub first_contact: Option<ContactReport>,
    /// Why the trial ended as it did, in words (what touched what, where, in which phase).
    pub reason: String,
}

/// One contact between a part of the gripper and something in the scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactReport {
    /// The protocol phase.
    pub phase: Phase,
    /// Simulated time, s.
    pub t_s: f64,
    /// The gripper's URDF link that touched.
    pub gripper_link: String,
    /// What it touched: an object's name, or `table`.
    pub touched: String,
    /// The contact point (the deepest of the pair), world, m.
    pub point_m: [f64; 3],
    /// During the approach: how far the tool frame still was from its target along the approach, m.
    pub before_target_m: Option<f64>,
}

impl ContactReport {
    /// `finger_left touched `mug` at (0.012, -0.050, 0.790) m` and, in the approach, `, 8 mm
    /// before the fingertip target`.
    pub fn describe(&self) -> String {
        let [x, y, z] = self.point_m;
        let mut text = format!(
            "`{}` touched `{}` at ({x:.3}, {y:.3}, {z:.3}) m during the {} (t = {:.3} s)",
            self.gripper_link, self.touched, self.phase, self.t_s
        );
        if let Some(d) = self.before_target_m {
            text.push_str(&format!(
                ", {:.0} mm before the fingertip target",
                (d * 1000.0).max(0.0)
            ));
        }
        text
    }
}

/// One recorded instant of a trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialSample {
    /// Simulated time, s.
    pub t_s: f64,
    /// The protocol phase.
    pub phase: Phase,
    /// The tool frame (7-D pose with the current opening), world.
    pub tool: Pose7,
    /// Every object's pose.
    pub objects: Vec<ObjectSample>,
    /// The gripper's link bodies (the palm, then the two fingers, by URDF link name), world.
    pub gripper_links: Vec<ObjectSample>,
    /// The grip force now (the mean squeeze of the two fingers, as
    /// [`TrialResult::peak_grip_force_n`]), N.
    pub grip_force_n: f64,
}

/// One body's pose in a recorded instant (an object, or a gripper link).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectSample {
    /// The scene's name for it.
    pub name: String,
    /// Position, world, m.
    pub position_m: [f64; 3],
    /// Orientation quaternion, [x, y, z, w].
    pub orientation_xyzw: [f64; 4],
}

/// A trial of one scene with one gripper; reusable for many grasps.
pub struct Trial<'a> {
    scene: &'a LoadedScene,
    gripper: &'a GripperModel,
    target: TargetRule,
    /// The scene built and settled once, for every grasp tried (each on its own copy).
    settled: std::sync::OnceLock<SimWorld>,
    /// Stop when the outcome can no longer change (the default; see `early_stop`'s rule).
    early_stop: bool,
}

/// Which object a trial is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetRule {
    /// The scene's first object (single-object scenes, and clutter scenes with one target).
    First,
    /// Whichever object the fingers close on (the most fingers on it; the clearing scenarios):
    /// closing on none is `Missed`, and two or more objects risen with the gripper at the end
    /// is `DoublePick`.
    Grasped,
}

/// A trial in clutter: the result, the object it was about and where everything ended.
#[derive(Debug, Clone)]
pub struct ClutterTrial {
    /// What the trial measured (about `target`).
    pub result: TrialResult,
    /// The object the fingers closed on (index into the scene's objects), if any.
    pub target: Option<usize>,
    /// Objects that rose at least the success fraction of the lift height with the gripper.
    pub lifted: Vec<usize>,
    /// Every object's pose when the trial ended, world.
    pub final_poses: Vec<Isometry3<f64>>,
}

/// The outcome from the measured facts (the one place success is defined).
pub fn classify(
    config: &crate::scene::TrialConfig,
    rise_m: f64,
    slip_m: f64,
    fingers_in_contact: usize,
) -> OutcomeKind {
    let held = fingers_in_contact == 2;
    if held && rise_m >= config.success_lift_fraction * config.lift_height_m {
        OutcomeKind::Success
    } else if held && slip_m > config.slip_threshold_m {
        OutcomeKind::Slipped
    } else {
        OutcomeKind::Dropped
    }
}

struct Run<'a, 'r> {
    world: SimWorld,
    bodies: GripperBodies,
    model: &'a GripperModel,
    config: &'a crate::scene::TrialConfig,
    /// The object the trial is about: the first for [`TargetRule::First`]; for
    /// [`TargetRule::Grasped`], none until closing ends.
    target: Option<usize>,
    /// Every object's settled height, m.
    start_z: Vec<f64>,
    /// [`TargetRule::Grasped`]: two objects lifted is a double pick, and an object that fell off
    /// the table does not count as a runaway.
    clearing: bool,
    /// The scene's table.
    scene_table: crate::scene::Table,
    steps: usize,
    record: Option<&'r mut dyn FnMut(TrialSample)>,
    record_every: usize,
    peak_grip_n: f64,
    /// Stop when the outcome can no longer change.
    early_stop: bool,
    /// The palm's pose at the protocol's end when the trial stopped before it (its last
    /// commanded pose), for the slip.
    end_palm: Option<Isometry3<f64>>,
}

/// A solver contact closer than this counts as touching, m. rapier also makes speculative
/// contacts up to its prediction distance (2 mm here) ahead of a meeting: those do not count
/// until they push (an impulse) or close to this distance.
pub const TOUCH_DISTANCE_M: f64 = 0.0005;

impl<'a> Trial<'a> {
    /// A trial of `scene` with `gripper`.
    pub fn new(scene: &'a LoadedScene, gripper: &'a GripperModel) -> Self {
        Self {
            scene,
            gripper,
            target: TargetRule::First,
            settled: std::sync::OnceLock::new(),
            early_stop: true,
        }
    }

    /// The scene's world after its `settle_s`, as every grasp starts from it: built and settled
    /// on the first call, kept for the next (each trial runs on its own copy,
    /// [`SimWorld::duplicate`]). Render it to see what the trials start from.
    pub fn settled(&self) -> Result<&SimWorld> {
        if let Some(world) = self.settled.get() {
            return Ok(world);
        }
        let mut world = SimWorld::build(self.scene)?;
        world.run_for(self.scene.scene.trial.settle_s);
        // Another thread may have settled it first: the same bits either way.
        Ok(self.settled.get_or_init(|| world))
    }

    fn settled_world(&self) -> Result<SimWorld> {
        Ok(self.settled()?.duplicate())
    }

    /// The same trial about another object (see [`TargetRule`]).
    pub fn with_target(self, target: TargetRule) -> Self {
        Self { target, ..self }
    }

    /// The same trial run to the protocol's end every time: no stop when the outcome can no
    /// longer change (a closing on nothing at rest, an object lost and at rest below the risen
    /// gripper). The outcomes are the same; this is what the early stop is tested against.
    pub fn full_protocol(self) -> Self {
        Self {
            early_stop: false,
            ..self
        }
    }

    /// Runs the protocol for `grasp` (the tool frame's pose and opening, world). `record`, when
    /// given, receives a sample every 1/60 s of simulated time.
    pub fn run(
        &self,
        grasp: &Pose7,
        record: Option<&mut dyn FnMut(TrialSample)>,
    ) -> Result<TrialResult> {
        Ok(self.run_in_clutter(grasp, record)?.result)
    }

    /// [`Trial::run`], also saying which object the trial was about, which rose with the
    /// gripper, and where every object ended.
    pub fn run_in_clutter(
        &self,
        grasp: &Pose7,
        record: Option<&mut dyn FnMut(TrialSample)>,
    ) -> Result<ClutterTrial> {
        Ok(self.run_on(self.settled_world()?, grasp, record))
    }

    /// The protocol after settling, on `world` (the scene's world after its `settle_s`).
    fn run_on(
        &self,
        mut world: SimWorld,
        grasp: &Pose7,
        record: Option<&mut dyn FnMut(TrialSample)>,
    ) -> ClutterTrial {
        let config = &self.scene.scene.trial;
        let model = self.gripper;
        let settle_steps = (config.settle_s / config.dt_s).round() as usize;
        let start_z = (0..world.objects.len())
            .map(|i| world.object_pose(i).translation.vector.z)
            .collect();
        let tool_from_palm = model.palm_from_tool.inverse();
        let grasp_palm = grasp.world_from_tool() * tool_from_palm;
        let pre_palm = grasp
            .backed_off(config.approach_distance_m)
            .world_from_tool()
            * tool_from_palm;
        let q = model.joints_for_opening(grasp.opening_m.min(model.max_opening_m()));
        let bodies =
            GripperBodies::insert(&mut world, model, &pre_palm, q, config.closing_effort_n);
        let mut run = Run {
            world,
            bodies,
            model,
            config,
            target: (self.target == TargetRule::First).then_some(0),
            start_z,
            clearing: self.target == TargetRule::Grasped,
            scene_table: self.scene.scene.table.clone(),
            steps: settle_steps,
            record,
            record_every: ((1.0 / 60.0) / config.dt_s).round().max(1.0) as usize,
            peak_grip_n: 0.0,
            early_stop: self.early_stop,
            end_palm: None,
        };
        let result = run
            .protocol(grasp, &pre_palm, &grasp_palm)
            .unwrap_or_else(|ended| *ended);
        ClutterTrial {
            result,
            target: run.target,
            lifted: run.lifted(),
            final_poses: (0..run.world.objects.len())
                .map(|i| run.world.object_pose(i))
                .collect(),
        }
    }
}

/// A phase's way to end the trial early, with its result.
type Ended<T> = std::result::Result<T, Box<TrialResult>>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::load_scene_dir;

    /// Every reference grasp of every library scene, tried one after another on one `Trial` (each
    /// on a copy of the world it settled once), gives the same bits as a trial on a world built
    /// and settled for that grasp alone: the outcome, every measured figure, every object's final
    /// pose.
    #[test]
    fn a_copy_of_the_settled_world_simulates_as_a_world_settled_afresh() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
        let scenes = load_scene_dir(&dir).unwrap();
        let mut compared = 0;
        for scene in &scenes {
            let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
            for target in [TargetRule::First, TargetRule::Grasped] {
                let trial = Trial::new(scene, &gripper).with_target(target);
                for g in &scene.scene.reference_grasps {
                    let grasp = g.pose.pose7();
                    let copied = trial.run_in_clutter(&grasp, None).unwrap();
                    let mut fresh_world = SimWorld::build(scene).unwrap();
                    fresh_world.run_for(scene.scene.trial.settle_s);
                    let fresh = trial.run_on(fresh_world, &grasp, None);
                    let name = format!("{} / {} / {target:?}", scene.scene.name, g.name);
                    assert_eq!(copied.result, fresh.result, "{name}");
                    assert_eq!(copied.target, fresh.target, "{name}");
                    assert_eq!(copied.lifted, fresh.lifted, "{name}");
                    assert_eq!(copied.final_poses, fresh.final_poses, "{name}");
                    compared += 1;
                }
            }
        }
        // Every scene has at least one reference grasp.
        assert!(compared >= 2 * scenes.len(), "{compared}");
    }
}
