//! The lift trial: settle the scene; place the open gripper at a pre-grasp pose back along the
//! approach axis; approach; close under the force limit; lift; hold; then say what happened.
//!
//! The approach runs at constant speed; the lift follows a smoothstep (peak speed
//! `lift_speed_m_s`, peak acceleration 6 h / T^2 with T = 1.5 h / v), so the load a grasp must
//! carry is known: m (g + a). The object of interest is the scene's first object. What the outcomes mean, checked in this
//! order (see [`classify`], the one place success is defined):
//! - `Unreachable`: the grasp's opening is wider than the gripper's widest (nothing simulated);
//! - `PhysicsUnstable`: a non-finite pose or an object faster than `runaway_speed_m_s`;
//! - `CollisionOnApproach`: any gripper collider touched an object or the table before closing;
//! - `Missed`: after closing, neither finger touches the object;
//! - `Success`: the object rose at least `success_lift_fraction` x `lift_height_m` and both
//!   fingers still touch it at the end of the hold;
//! - `Slipped`: both fingers still touch it, but it moved in the hand by more than
//!   `slip_threshold_m` (so it did not rise enough);
//! - `Dropped`: anything else: the fingers closed on the object and lost it.

use super::gripper::GripperBodies;
use super::gripper_model::GripperModel;
use super::world::SimWorld;
use crate::error::Result;
use crate::grasp::Pose7;
use crate::outcome::OutcomeKind;
use crate::scene::LoadedScene;
use nalgebra::{Isometry3, Translation3, Vector3};
use rapier3d::prelude::ColliderHandle;
use serde::Serialize;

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
    /// Largest mean normal force of the two fingers on the object, N.
    pub peak_grip_force_n: f64,
    /// Mean normal force of the two fingers on the object at the end, N.
    pub final_grip_force_n: f64,
    /// Fingertip opening when closing ended, m.
    pub closed_opening_m: f64,
    /// Fingers touching the object at the end (0, 1 or 2).
    pub fingers_in_contact: usize,
    /// Physics steps simulated, settling included.
    pub steps: usize,
}

/// One recorded instant of a trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialSample {
    /// Simulated time, s.
    pub t_s: f64,
    /// The protocol phase.
    pub phase: &'static str,
    /// The tool frame (7-D pose with the current opening), world.
    pub tool: Pose7,
    /// Every object's pose.
    pub objects: Vec<ObjectSample>,
}

/// One object's pose in a recorded instant.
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
    steps: usize,
    record: Option<&'r mut dyn FnMut(TrialSample)>,
    record_every: usize,
    peak_grip_n: f64,
}

fn touching(world: &SimWorld, a: ColliderHandle, b: ColliderHandle) -> Option<f64> {
    let pair = world.physics.narrow_phase.contact_pair(a, b)?;
    pair.has_any_active_contact().then(|| {
        f64::from(pair.total_impulse_magnitude())
            / f64::from(world.physics.integration_parameters.dt)
    })
}

impl Run<'_, '_> {
    fn step(&mut self, phase: &'static str) -> bool {
        self.world.step();
        self.steps += 1;
        if self.steps.is_multiple_of(self.record_every)
            && let Some(record) = self.record.as_mut()
        {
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
            record(TrialSample {
                t_s: self.world.time_s,
                phase,
                tool: Pose7::new(
                    world_from_tool.translation.vector,
                    world_from_tool.rotation,
                    self.model.opening_at(q),
                ),
                objects,
            });
        }
        let palm = self.bodies.palm_pose(&self.world);
        let speed = self.world.max_object_speed();
        palm.translation.vector.iter().all(|v| v.is_finite())
            && speed.is_finite()
            && speed <= self.config.runaway_speed_m_s
    }

    /// Mean finger force on the object, and how many fingers touch it.
    fn grip(&self) -> (f64, usize) {
        let object = self.world.objects[0].collider;
        let mut total = 0.0;
        let mut touching_fingers = 0;
        for colliders in &self.bodies.finger_colliders {
            let forces: Vec<f64> = colliders
                .iter()
                .filter_map(|&c| touching(&self.world, c, object))
                .collect();
            if !forces.is_empty() {
                touching_fingers += 1;
                total += forces.iter().sum::<f64>();
            }
        }
        (total / 2.0, touching_fingers)
    }

    fn gripper_touches_anything(&self) -> bool {
        let mut others: Vec<ColliderHandle> =
            self.world.objects.iter().map(|o| o.collider).collect();
        others.push(self.world.table);
        self.bodies.colliders.iter().any(|&g| {
            others
                .iter()
                .any(|&o| touching(&self.world, g, o).is_some())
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
        }
    }
}

impl<'a> Trial<'a> {
    /// A trial of `scene` with `gripper`.
    pub fn new(scene: &'a LoadedScene, gripper: &'a GripperModel) -> Self {
        Self { scene, gripper }
    }

    /// Runs the protocol for `grasp` (the tool frame's pose and opening, world). `record`, when
    /// given, receives a sample every 1/60 s of simulated time.
    pub fn run(
        &self,
        grasp: &Pose7,
        record: Option<&mut dyn FnMut(TrialSample)>,
    ) -> Result<TrialResult> {
        let config = &self.scene.scene.trial;
        let model = self.gripper;
        let mut world = SimWorld::build(self.scene)?;
        world.run_for(config.settle_s);
        let settle_steps = (config.settle_s / config.dt_s).round() as usize;
        let start = world.object_pose(0);
        let dt = config.dt_s;
        let unreachable = grasp.opening_m > model.max_opening_m() + 1e-9;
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
            steps: settle_steps,
            record,
            record_every: ((1.0 / 60.0) / dt).round().max(1.0) as usize,
            peak_grip_n: 0.0,
        };
        if unreachable {
            return Ok(run.result(OutcomeKind::Unreachable, 0.0, 0.0, grasp.opening_m));
        }
        let unstable =
            |run: &Run| run.result(OutcomeKind::PhysicsUnstable, f64::NAN, f64::NAN, f64::NAN);
        // Approach.
        let approach_steps =
            (config.approach_distance_m / (config.approach_speed_m_s * dt)).ceil() as usize;
        for k in 1..=approach_steps.max(1) {
            let t = k as f64 / approach_steps.max(1) as f64;
            let target = pre_palm.lerp_slerp(&grasp_palm, t);
            run.bodies.set_finger_velocity(&mut run.world, [0.0, 0.0]);
            run.bodies.drive_palm(&mut run.world, &target);
            if !run.step("approach") {
                return Ok(unstable(&run));
            }
            if run.gripper_touches_anything() {
                let rise =
                    run.world.object_pose(0).translation.vector.z - start.translation.vector.z;
                let opening = run.model.opening_at(run.bodies.joint_positions(&run.world));
                return Ok(run.result(OutcomeKind::CollisionOnApproach, rise, 0.0, opening));
            }
        }
        // Close under the force limit, until both fingers press on the object and stop, or time runs out.
        let close_steps = (config.close_time_s / dt).ceil() as usize;
        let closing = run.closing_velocity();
        let mut still = 0;
        let mut last_q = run.bodies.joint_positions(&run.world);
        for _ in 0..close_steps {
            run.bodies.set_finger_velocity(&mut run.world, closing);
            run.bodies.drive_palm(&mut run.world, &grasp_palm);
            if !run.step("close") {
                return Ok(unstable(&run));
            }
            let (force, fingers) = run.grip();
            run.peak_grip_n = run.peak_grip_n.max(force);
            let q = run.bodies.joint_positions(&run.world);
            let moved = (q[0] - last_q[0]).abs().max((q[1] - last_q[1]).abs());
            last_q = q;
            still = if fingers == 2 && moved < 1e-5 {
                still + 1
            } else {
                0
            };
            if still >= 12 {
                break;
            }
        }
        let closed_opening = model.opening_at(run.bodies.joint_positions(&run.world));
        if run.grip().1 == 0 {
            let rise = run.world.object_pose(0).translation.vector.z - start.translation.vector.z;
            return Ok(run.result(OutcomeKind::Missed, rise, 0.0, closed_opening));
        }
        let palm_from_object_closed =
            run.bodies.palm_pose(&run.world).inverse() * run.world.object_pose(0);
        // Lift, then hold, fingers still squeezing.
        // A smoothstep profile, s = 3t^2 - 2t^3 over T = 1.5 h / v: the peak speed is the lift speed
        // and the acceleration stays within 6 h / T^2 (0.83 m/s^2 at the defaults).
        let lift_steps =
            (1.5 * config.lift_height_m / (config.lift_speed_m_s * dt)).ceil() as usize;
        let top = Isometry3::from_parts(
            Translation3::from(grasp_palm.translation.vector + Vector3::z() * config.lift_height_m),
            grasp_palm.rotation,
        );
        let hold_steps = (config.hold_s / dt).round() as usize;
        for k in 1..=lift_steps + hold_steps {
            let t = (k as f64 / lift_steps.max(1) as f64).min(1.0);
            let target = grasp_palm.lerp_slerp(&top, t * t * (3.0 - 2.0 * t));
            run.bodies.set_finger_velocity(&mut run.world, closing);
            run.bodies.drive_palm(&mut run.world, &target);
            if !run.step(if k <= lift_steps { "lift" } else { "hold" }) {
                return Ok(unstable(&run));
            }
            run.peak_grip_n = run.peak_grip_n.max(run.grip().0);
        }
        let end = run.world.object_pose(0);
        let rise = end.translation.vector.z - start.translation.vector.z;
        let palm_from_object_end = run.bodies.palm_pose(&run.world).inverse() * end;
        let slip = (palm_from_object_end.translation.vector
            - palm_from_object_closed.translation.vector)
            .norm();
        let outcome = classify(config, rise, slip, run.grip().1);
        Ok(run.result(outcome, rise, slip, closed_opening))
    }
}
