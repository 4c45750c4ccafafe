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
    /// How far the object rose from its settled pose by the end, m.
    pub lift_height_m: f64,
    /// How far the object moved relative to the palm between the end of closing and the end, m.
    pub slip_m: f64,
    /// Largest grip force: the mean of the two fingers' squeeze on the object (contact force
    /// along each finger's closing axis), N.
    pub peak_grip_force_n: f64,
    /// The grip force at the end (as `peak_grip_force_n`), N.
    pub final_grip_force_n: f64,
    /// Fingertip opening when closing ended, m.
    pub closed_opening_m: f64,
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
}

/// A solver contact closer than this counts as touching, m. rapier also makes speculative
/// contacts up to its prediction distance (2 mm here) ahead of a meeting: those do not count
/// until they push (an impulse) or close to this distance.
pub const TOUCH_DISTANCE_M: f64 = 0.0005;

/// Whether two colliders touch: they pushed in the last step, or a solver contact is within
/// [`TOUCH_DISTANCE_M`].
fn touching(world: &SimWorld, a: ColliderHandle, b: ColliderHandle) -> bool {
    world
        .physics
        .narrow_phase
        .contact_pair(a, b)
        .is_some_and(|pair| {
            pair.total_impulse_magnitude() > 0.0
                || pair.solver_manifolds().iter().any(|m| {
                    m.data
                        .solver_contacts
                        .iter()
                        .any(|c| f64::from(c.dist) <= TOUCH_DISTANCE_M)
                })
        })
}

/// The contact impulse of a pair over the last step, world, N s, as a vector (impulses of the
/// pair's manifolds summed with their normals, so opposite ones cancel), with the sign of the
/// impulse on `a`.
fn contact_impulse(world: &SimWorld, a: ColliderHandle, b: ColliderHandle) -> Vector3<f64> {
    let Some(pair) = world.physics.narrow_phase.contact_pair(a, b) else {
        return Vector3::zeros();
    };
    let sign = if pair.collider1 == a { -1.0 } else { 1.0 };
    super::convert::from_vector(pair.total_impulse()) * sign
}

/// The deepest solver contact of a touching pair: the midpoint of its two surface points, world, m.
fn contact_point(world: &SimWorld, a: ColliderHandle, b: ColliderHandle) -> Option<[f64; 3]> {
    let pair = world.physics.narrow_phase.contact_pair(a, b)?;
    let mut deepest: Option<(f32, rapier3d::math::Vector)> = None;
    for manifold in pair.solver_manifolds() {
        for contact in &manifold.data.solver_contacts {
            let (p1, p2) = manifold
                .data
                .solver_contact_world_points(contact, &world.physics.bodies);
            if deepest.is_none_or(|(d, _)| contact.dist < d) {
                deepest = Some((contact.dist, (p1 + p2) * 0.5));
            }
        }
    }
    deepest.map(|(_, p)| [f64::from(p.x), f64::from(p.y), f64::from(p.z)])
}

impl Run<'_, '_> {
    fn step(&mut self, phase: Phase) -> bool {
        self.world.step();
        self.steps += 1;
        if self.steps.is_multiple_of(self.record_every) && self.record.is_some() {
            let world_from_tool = self.bodies.palm_pose(&self.world) * self.model.palm_from_tool;
            let q = self.bodies.joint_positions(&self.world);
            let objects = (0..self.world.objects.len())
                .map(|i| {
                    let p = self.world.object_pose(i);
                    let q = p.rotation.quaternion();
                    ObjectSample {
                        name: self.world.objects[i].name.clone(),
                        position_m: p.translation.vector.into(),
                        orientation_xyzw: [q.i, q.j, q.k, q.w],
                    }
                })
                .collect();
            let links = [
                self.bodies.palm,
                self.bodies.fingers[0],
                self.bodies.fingers[1],
            ];
            let names = [
                &self.model.palm.name,
                &self.model.fingers[0].link.name,
                &self.model.fingers[1].link.name,
            ];
            let gripper_links = links
                .iter()
                .zip(names)
                .map(|(&body, name)| {
                    let p = from_pose(self.world.physics.bodies[body].position());
                    let q = p.rotation.quaternion();
                    ObjectSample {
                        name: name.clone(),
                        position_m: p.translation.vector.into(),
                        orientation_xyzw: [q.i, q.j, q.k, q.w],
                    }
                })
                .collect();
            let grip_force_n = self.grip().0;
            let sample = TrialSample {
                t_s: self.world.time_s,
                phase,
                tool: Pose7::new(
                    world_from_tool.translation.vector,
                    world_from_tool.rotation,
                    self.model.opening_at(q),
                ),
                objects,
                gripper_links,
                grip_force_n,
            };
            if let Some(record) = self.record.as_mut() {
                record(sample);
            }
        }
        let palm = self.bodies.palm_pose(&self.world);
        // In clutter an object may be pushed off the table: it falls out of the trial.
        let speed = self
            .world
            .max_speed_on(self.clearing.then_some(&self.scene_table));
        palm.translation.vector.iter().all(|v| v.is_finite())
            && speed.is_finite()
            && speed <= self.config.runaway_speed_m_s
    }

    /// Mean finger force on the target, and how many fingers touch it; with no target yet, on the
    /// object the most fingers touch (the larger force breaking a tie).
    fn grip(&self) -> (f64, usize) {
        match self.target {
            Some(i) => self.grip_on(i),
            None => self
                .grasped()
                .map_or((0.0, 0), |(_, force, fingers)| (force, fingers)),
        }
    }

    /// The object the most fingers touch, with [`Run::grip_on`]'s figures; none when no finger
    /// touches any.
    fn grasped(&self) -> Option<(usize, f64, usize)> {
        let mut best: Option<(usize, f64, usize)> = None;
        for i in 0..self.world.objects.len() {
            let (force, fingers) = self.grip_on(i);
            if fingers > 0
                && best.is_none_or(|(_, f, n)| fingers > n || (fingers == n && force > f))
            {
                best = Some((i, force, fingers));
            }
        }
        best
    }

    /// Mean finger force on object `i`, and how many fingers touch it.
    fn grip_on(&self, i: usize) -> (f64, usize) {
        let object = &self.world.objects[i].colliders;
        let palm = self.bodies.palm_pose(&self.world);
        let dt = f64::from(self.world.physics.integration_parameters.dt);
        let mut total = 0.0;
        let mut touching_fingers = 0;
        for (colliders, finger) in self.bodies.finger_colliders.iter().zip(&self.model.fingers) {
            let closing_world =
                palm.rotation * finger.palm_from_joint.rotation * finger.axis.as_ref();
            let mut touches = false;
            let mut impulse_world = Vector3::zeros();
            for &c in colliders {
                for &o in object {
                    if touching(&self.world, c, o) {
                        touches = true;
                        impulse_world += contact_impulse(&self.world, c, o);
                    }
                }
            }
            if touches {
                touching_fingers += 1;
                total += impulse_world.dot(&closing_world).abs() / dt;
            }
        }
        (total / 2.0, touching_fingers)
    }

    /// The URDF link a gripper collider belongs to.
    fn link_name(&self, collider: ColliderHandle) -> &str {
        (0..2)
            .find(|&i| self.bodies.finger_colliders[i].contains(&collider))
            .map_or(self.model.palm.name.as_str(), |i| {
                self.model.fingers[i].link.name.as_str()
            })
    }

    /// The first (in collider order) contact of `gripper` colliders with an object or the table.
    fn first_contact(
        &self,
        gripper: &[ColliderHandle],
        phase: Phase,
        before_target_m: Option<f64>,
    ) -> Option<ContactReport> {
        let mut others: Vec<(ColliderHandle, &str)> = self
            .world
            .objects
            .iter()
            .flat_map(|o| o.colliders.iter().map(|&c| (c, o.name.as_str())))
            .collect();
        others.push((self.world.table, "table"));
        gripper.iter().find_map(|&g| {
            others.iter().find_map(|&(o, name)| {
                touching(&self.world, g, o).then(|| ContactReport {
                    phase,
                    t_s: self.world.time_s,
                    gripper_link: self.link_name(g).to_string(),
                    touched: name.to_string(),
                    point_m: contact_point(&self.world, g, o).unwrap_or([f64::NAN; 3]),
                    before_target_m,
                })
            })
        })
    }

    fn closing_velocity(&self) -> [f64; 2] {
        let v = self.config.close_speed_m_s;
        [0, 1].map(|i| -v * self.model.fingers[i].opening_per_m.signum())
    }

    fn result(
        &self,
        outcome: OutcomeKind,
        rise_m: f64,
        slip_m: f64,
        closed_opening_m: f64,
        first_contact: Option<ContactReport>,
        reason: String,
    ) -> TrialResult {
        let (final_grip, fingers) = self.grip();
        TrialResult {
            outcome,
            success: outcome == OutcomeKind::Success,
            lift_height_m: rise_m,
            slip_m,
            peak_grip_force_n: self.peak_grip_n,
            final_grip_force_n: final_grip,
            closed_opening_m,
            fingers_in_contact: fingers,
            steps: self.steps,
            first_contact,
            reason,
        }
    }

    /// How far the target has risen from its settled height, m (0 without a target).
    fn rise(&self) -> f64 {
        self.target.map_or(0.0, |i| self.rise_of(i))
    }

    /// How far object `i` has risen from its settled height, m.
    fn rise_of(&self, i: usize) -> f64 {
        self.world.object_pose(i).translation.vector.z - self.start_z[i]
    }

    /// The objects risen at least the success fraction of the lift height.
    fn lifted(&self) -> Vec<usize> {
        let needed = self.config.success_lift_fraction * self.config.lift_height_m;
        (0..self.world.objects.len())
            .filter(|&i| self.rise_of(i) >= needed)
            .collect()
    }

    /// One step; a runaway simulation ends the trial (`physics_unstable`).
    fn step_or_end(&mut self, phase: Phase) -> Ended<()> {
        if self.step(phase) {
            Ok(())
        } else {
            Err(Box::new(self.unstable(phase)))
        }
    }

    fn unstable(&self, phase: Phase) -> TrialResult {
        let reason = format!(
            "the simulation became unstable during the {phase} at t = {:.3} s (a non-finite pose, or an object faster than {} m/s)",
            self.world.time_s, self.config.runaway_speed_m_s
        );
        self.result(
            OutcomeKind::PhysicsUnstable,
            f64::NAN,
            f64::NAN,
            f64::NAN,
            None,
            reason,
        )
    }
}

impl<'a> Trial<'a> {
    /// A trial of `scene` with `gripper`.
    pub fn new(scene: &'a LoadedScene, gripper: &'a GripperModel) -> Self {
        Self {
            scene,
            gripper,
            target: TargetRule::First,
            settled: std::sync::OnceLock::new(),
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

/// What closing left.
struct Closed {
    /// The fingertip opening when closing ended, m.
    opening_m: f64,
    /// Fingers on the object then.
    fingers: usize,
    /// The first contact of a finger with anything while closing.
    first_contact: Option<ContactReport>,
    /// The object's pose in the palm frame then.
    palm_from_object: Isometry3<f64>,
}

/// When the object first had fewer than two fingers on it.
struct Lost {
    phase: Phase,
    t_s: f64,
    rise_m: f64,
}

impl Run<'_, '_> {
    /// The phases in order, each of which may end the trial.
    fn protocol(
        &mut self,
        grasp: &Pose7,
        pre_palm: &Isometry3<f64>,
        grasp_palm: &Isometry3<f64>,
    ) -> Ended<TrialResult> {
        let max_opening_m = self.model.max_opening_m();
        if grasp.opening_m > max_opening_m + 1e-9 {
            let reason = format!(
                "the grasp opens to {:.3} m, wider than the gripper's widest opening ({max_opening_m:.3} m)",
                grasp.opening_m,
            );
            return Ok(self.result(
                OutcomeKind::Unreachable,
                0.0,
                0.0,
                grasp.opening_m,
                None,
                reason,
            ));
        }
        let (closing_palm, stopped) = self.approach(grasp, pre_palm, grasp_palm)?;
        let after = self.close(&closing_palm).and_then(|closed| {
            let lost = self.lift_and_hold(&closing_palm)?;
            Ok(self.verdict(closed, lost))
        });
        let mut result = match after {
            Ok(result) => result,
            Err(ended) => *ended,
        };
        if let Some(contact) = stopped {
            result.reason = format!(
                "{} (the approach stopped where {})",
                result.reason,
                contact.describe()
            );
        }
        Ok(result)
    }

    /// Approach at constant speed from the pre-grasp pose, fingers open. The first contact of any
    /// gripper collider ends the trial, or with [`ApproachContact::StopsApproach`] stops the
    /// approach there. Returns the palm pose closing starts from, and the contact that stopped
    /// it.
    fn approach(
        &mut self,
        grasp: &Pose7,
        pre_palm: &Isometry3<f64>,
        grasp_palm: &Isometry3<f64>,
    ) -> Ended<(Isometry3<f64>, Option<ContactReport>)> {
        let config = self.config;
        let steps = (config.approach_distance_m / (config.approach_speed_m_s * config.dt_s))
            .ceil()
            .max(1.0) as usize;
        let approach_dir = grasp.approach_world();
        for k in 1..=steps {
            let target = pre_palm.lerp_slerp(grasp_palm, k as f64 / steps as f64);
            self.bodies.set_finger_velocity(&mut self.world, [0.0, 0.0]);
            self.bodies.drive_palm(&mut self.world, &target);
            self.step_or_end(Phase::Approach)?;
            let tool = self.bodies.palm_pose(&self.world) * self.model.palm_from_tool;
            let before = (grasp.position_m - tool.translation.vector).dot(&approach_dir);
            if let Some(contact) =
                self.first_contact(&self.bodies.colliders, Phase::Approach, Some(before))
            {
                if config.approach_contact == ApproachContact::StopsApproach {
                    return Ok((self.bodies.palm_pose(&self.world), Some(contact)));
                }
                let opening = self
                    .model
                    .opening_at(self.bodies.joint_positions(&self.world));
                let reason = contact.describe();
                return Err(Box::new(self.result(
                    OutcomeKind::CollisionOnApproach,
                    self.rise(),
                    0.0,
                    opening,
                    Some(contact),
                    reason,
                )));
            }
        }
        Ok((*grasp_palm, None))
    }

    /// Close under the force limit, until both fingers press on the object and stop, or time
    /// runs out; closing on nothing ends the trial (`missed`).
    fn close(&mut self, grasp_palm: &Isometry3<f64>) -> Ended<Closed> {
        let steps = (self.config.close_time_s / self.config.dt_s).ceil() as usize;
        let closing = self.closing_velocity();
        let mut still = 0;
        let mut last_q = self.bodies.joint_positions(&self.world);
        let fingers: Vec<ColliderHandle> = self.bodies.finger_colliders.concat();
        let mut first_contact = None;
        for _ in 0..steps {
            self.bodies.set_finger_velocity(&mut self.world, closing);
            self.bodies.drive_palm(&mut self.world, grasp_palm);
            self.step_or_end(Phase::Close)?;
            if first_contact.is_none() {
                first_contact = self.first_contact(&fingers, Phase::Close, None);
            }
            let (force, on_object) = self.grip();
            self.peak_grip_n = self.peak_grip_n.max(force);
            let q = self.bodies.joint_positions(&self.world);
            let moved = (q[0] - last_q[0]).abs().max((q[1] - last_q[1]).abs());
            last_q = q;
            still = if on_object == 2 && moved < 1e-5 {
                still + 1
            } else {
                0
            };
            if still >= 12 {
                break;
            }
        }
        let opening_m = self
            .model
            .opening_at(self.bodies.joint_positions(&self.world));
        if self.target.is_none() {
            self.target = self.grasped().map(|(i, ..)| i);
        }
        let on_object = self.grip().1;
        if on_object == 0 {
            let object = self.target.map_or("any object".to_string(), |i| {
                format!("`{}`", self.world.objects[i].name)
            });
            let mut reason =
                format!("the fingers closed to {opening_m:.3} m without touching {object}");
            if let Some(c) = &first_contact {
                reason.push_str(&format!(" ({})", c.describe()));
            }
            return Err(Box::new(self.result(
                OutcomeKind::Missed,
                self.rise(),
                0.0,
                opening_m,
                first_contact,
                reason,
            )));
        }
        Ok(Closed {
            opening_m,
            fingers: on_object,
            first_contact,
            palm_from_object: self.bodies.palm_pose(&self.world).inverse()
                * self.world.object_pose(self.target.unwrap_or(0)),
        })
    }

    /// Lift, then hold, fingers still squeezing; returns when the object first lost a finger.
    /// The lift follows a smoothstep, s = 3t^2 - 2t^3 over T = 1.5 h / v: the peak speed is the
    /// lift speed and the acceleration stays within 6 h / T^2 (0.83 m/s^2 at the defaults).
    fn lift_and_hold(&mut self, grasp_palm: &Isometry3<f64>) -> Ended<Option<Lost>> {
        let config = self.config;
        let lift_steps =
            (1.5 * config.lift_height_m / (config.lift_speed_m_s * config.dt_s)).ceil() as usize;
        let top = Isometry3::from_parts(
            Translation3::from(grasp_palm.translation.vector + Vector3::z() * config.lift_height_m),
            grasp_palm.rotation,
        );
        let hold_steps = (config.hold_s / config.dt_s).round() as usize;
        let closing = self.closing_velocity();
        let mut lost = None;
        for k in 1..=lift_steps + hold_steps {
            let t = (k as f64 / lift_steps.max(1) as f64).min(1.0);
            let target = grasp_palm.lerp_slerp(&top, t * t * (3.0 - 2.0 * t));
            self.bodies.set_finger_velocity(&mut self.world, closing);
            self.bodies.drive_palm(&mut self.world, &target);
            let phase = if k <= lift_steps {
                Phase::Lift
            } else {
                Phase::Hold
            };
            self.step_or_end(phase)?;
            let (force, fingers) = self.grip();
            self.peak_grip_n = self.peak_grip_n.max(force);
            if fingers < 2 && lost.is_none() {
                lost = Some(Lost {
                    phase,
                    t_s: self.world.time_s,
                    rise_m: self.rise(),
                });
            }
        }
        Ok(lost)
    }

    /// The outcome a benchmark's own success rule gives at the end of the hold, and why, in
    /// words; `None` under [`SuccessRule::HeldAfterLift`] (and for the failures the other rules
    /// leave to it), which [`classify`] decides.
    fn by_success_rule(
        &self,
        target: usize,
        rise_m: f64,
        held_by: usize,
        lifted: &[usize],
    ) -> Option<(OutcomeKind, String)> {
        let config = self.config;
        let needed = config.success_lift_fraction * config.lift_height_m;
        let name = |i: usize| format!("`{}`", self.world.objects[i].name);
        match config.success_rule {
            SuccessRule::HeldAfterLift => None,
            SuccessRule::OneInFingerContact => {
                let touched: Vec<usize> = (0..self.world.objects.len())
                    .filter(|&i| self.grip_on(i).1 > 0)
                    .collect();
                if touched.len() >= 2 {
                    let names: Vec<String> = touched.iter().map(|&i| name(i)).collect();
                    Some((
                        OutcomeKind::DoublePick,
                        format!(
                            "{} objects touch the fingers after the lift ({}): not exactly one",
                            touched.len(),
                            names.join(", ")
                        ),
                    ))
                } else if touched == [target] && rise_m >= needed {
                    Some((
                        OutcomeKind::Success,
                        format!(
                            "{} alone touches the fingers after the lift ({held_by} of 2) and rose {rise_m:.3} m (at least {needed:.3} m needed)",
                            name(target)
                        ),
                    ))
                } else {
                    None
                }
            }
            SuccessRule::ContactAndOpening {
                min_opening_fraction,
            } => {
                let opening_m = self
                    .model
                    .opening_at(self.bodies.joint_positions(&self.world));
                let least_m = min_opening_fraction * self.model.max_opening_m();
                if held_by == 0 {
                    return None;
                }
                let also = if lifted.len() >= 2 {
                    format!(" ({} objects rose with it)", lifted.len())
                } else {
                    String::new()
                };
                Some(if opening_m > least_m {
                    (
                        OutcomeKind::Success,
                        format!(
                            "{} still touches the fingers after the lift ({held_by} of 2), the hand open {opening_m:.3} m (more than {least_m:.3} m){also}",
                            name(target)
                        ),
                    )
                } else {
                    (
                        OutcomeKind::Dropped,
                        format!(
                            "the fingers closed to {opening_m:.3} m, not more than {least_m:.3} m ({min_opening_fraction} of the widest): nothing held between them"
                        ),
                    )
                })
            }
        }
    }

    /// The outcome at the end of the hold (see [`classify`]) and why, in words.
    fn verdict(&self, closed: Closed, lost: Option<Lost>) -> TrialResult {
        let config = self.config;
        // Closing found the target (a trial without one ended as missed).
        let target = self.target.unwrap_or(0);
        let object = &self.world.objects[target].name;
        let end = self.world.object_pose(target);
        let rise = self.rise();
        let palm_from_object_end = self.bodies.palm_pose(&self.world).inverse() * end;
        let slip = (palm_from_object_end.translation.vector
            - closed.palm_from_object.translation.vector)
            .norm();
        let (final_grip, held_by) = self.grip();
        let lifted = self.lifted();
        let needed = config.success_lift_fraction * config.lift_height_m;
        let closed_opening = closed.opening_m;
        let by_rule = self.by_success_rule(target, rise, held_by, &lifted);
        let outcome = match by_rule {
            Some((outcome, _)) => outcome,
            None if self.clearing && lifted.len() >= 2 => OutcomeKind::DoublePick,
            None => classify(config, rise, slip, held_by),
        };
        let reason = match by_rule {
            Some((_, reason)) => reason,
            None => match outcome {
                OutcomeKind::DoublePick => {
                    let names: Vec<String> = lifted
                        .iter()
                        .map(|&i| format!("`{}`", self.world.objects[i].name))
                        .collect();
                    format!(
                        "{} objects rose with the gripper ({}; at least {needed:.3} m each): a double pick",
                        lifted.len(),
                        names.join(", ")
                    )
                }
                OutcomeKind::Success => format!(
                    "`{object}` rose {rise:.3} m (at least {needed:.3} m needed) and both fingers held it to the end ({final_grip:.1} N)"
                ),
                OutcomeKind::Slipped => format!(
                    "both fingers still touch `{object}`, but it moved {slip:.3} m in the hand (more than {:.3} m) and rose only {rise:.3} m of the {needed:.3} m needed",
                    config.slip_threshold_m
                ),
                _ if closed.fingers < 2 => format!(
                    "only one finger reached `{object}` when closing ended (at {closed_opening:.3} m), and it was not held: it rose {rise:.3} m"
                ),
                _ => match lost {
                    Some(Lost { phase, t_s, rise_m }) => format!(
                        "`{object}` left the fingers during the {phase} at t = {t_s:.3} s, {rise_m:.3} m up; it ended {rise:.3} m up"
                    ),
                    None => format!(
                        "`{object}` stayed between the fingers but rose only {rise:.3} m of the {needed:.3} m needed"
                    ),
                },
            },
        };
        self.result(
            outcome,
            rise,
            slip,
            closed_opening,
            closed.first_contact,
            reason,
        )
    }
}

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
