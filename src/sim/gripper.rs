//! The gripper in rapier: a multibody whose root is the palm (dynamic, gravity off, driven by
//! setting its six root velocities every step towards a target pose) and two fingers on prismatic
//! multibody joints. Each finger has a force-based velocity motor (gain 1e4 N per m/s, capped at
//! the joint's effort, so each finger squeezes with exactly its effort once stalled on an object);
//! a `<mimic>` adds a multibody DoF coupling (q2 = multiplier q1 + offset) that keeps the pair in
//! step, as the linkage of a real parallel gripper does. Contacts between the gripper's own links
//! are off.
//!
//! Finger pads have friction 1.0, combined with the object's by the minimum (see `world`).

use super::convert::{from_pose, to_pose, to_vector};
use super::shapes::hull;
use super::world::SimWorld;
use crate::gripper::{CollisionShape, FingerModel, GripperModel, LinkModel};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d::dynamics::MultibodyDofCoupling;
use rapier3d::prelude::*;

/// Friction of the finger pads and palm.
pub const PAD_FRICTION: f32 = 1.0;
/// Motor gain of the finger joints (a damping factor, not a force: see docs/scenes.md).
pub const MOTOR_GAIN: f32 = 1.0e4;

/// The gripper's handles in a world.
#[derive(Debug, Clone)]
pub struct GripperBodies {
    /// The palm's body (the multibody root).
    pub palm: RigidBodyHandle,
    /// The finger bodies, as in the model.
    pub fingers: [RigidBodyHandle; 2],
    /// The finger joints.
    pub joints: [MultibodyJointHandle; 2],
    /// All gripper colliders (palm and fingers).
    pub colliders: Vec<ColliderHandle>,
    /// The colliders of each finger.
    pub finger_colliders: [Vec<ColliderHandle>; 2],
}

fn shape_of(shape: &CollisionShape) -> Option<(SharedShape, Isometry3<f64>)> {
    let quarter_x = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    );
    Some(match shape {
        CollisionShape::Box { half_m } => (
            SharedShape::cuboid(half_m.x as f32, half_m.y as f32, half_m.z as f32),
            Isometry3::identity(),
        ),
        CollisionShape::Cylinder { radius_m, length_m } => (
            SharedShape::cylinder((length_m / 2.0) as f32, *radius_m as f32),
            quarter_x,
        ),
        CollisionShape::Sphere { radius_m } => {
            (SharedShape::ball(*radius_m as f32), Isometry3::identity())
        }
        CollisionShape::Capsule { radius_m, length_m } => (
            SharedShape::capsule_y((length_m / 2.0) as f32, *radius_m as f32),
            quarter_x,
        ),
        CollisionShape::Mesh(mesh) => (hull(mesh)?, Isometry3::identity()),
    })
}

fn link_body(
    world: &mut SimWorld,
    link: &LinkModel,
    world_from_link: &Isometry3<f64>,
) -> (RigidBodyHandle, Vec<ColliderHandle>) {
    let c = link.centre_of_mass;
    let i = link.inertia_diag;
    let mass = MassProperties::new(
        Vector::new(c.x as f32, c.y as f32, c.z as f32),
        link.mass_kg.max(0.01) as f32,
        Vector::new(i.x as f32, i.y as f32, i.z as f32),
    );
    let body = world.physics.bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(to_pose(world_from_link))
            .gravity_scale(0.0)
            .can_sleep(false)
            .additional_mass_properties(mass)
            .build(),
    );
    let mut colliders = Vec::new();
    for (link_from_shape, shape) in &link.shapes {
        let Some((shape, shape_frame)) = shape_of(shape) else {
            continue;
        };
        let collider = ColliderBuilder::new(shape)
            .position(to_pose(&(link_from_shape * shape_frame)))
            .density(0.0)
            .friction(PAD_FRICTION)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .build();
        colliders.push(world.physics.colliders.insert_with_parent(
            collider,
            body,
            &mut world.physics.bodies,
        ));
    }
    (body, colliders)
}

/// The joint frame with its X axis along the finger's axis (rapier prismatic joints slide on X).
fn axis_frame(finger: &FingerModel) -> Isometry3<f64> {
    let rotation =
        UnitQuaternion::rotation_between(&Vector3::x(), &finger.axis).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        });
    Isometry3::from_parts(Translation3::identity(), rotation)
}

impl GripperBodies {
    /// Inserts the gripper with its palm at `world_from_palm` and the finger joints at `q`.
    /// `effort_n` overrides the joints' force limit when given.
    pub fn insert(
        world: &mut SimWorld,
        model: &GripperModel,
        world_from_palm: &Isometry3<f64>,
        q: [f64; 2],
        effort_n: Option<f64>,
    ) -> Self {
        let (palm, mut colliders) = link_body(world, &model.palm, world_from_palm);
        let mut fingers = Vec::new();
        let mut joints = Vec::new();
        let mut finger_colliders = Vec::new();
        for (i, finger) in model.fingers.iter().enumerate() {
            let palm_from_link =
                finger.palm_from_joint * Translation3::from(finger.axis.into_inner() * q[i]);
            let (body, cs) = link_body(world, &finger.link, &(world_from_palm * palm_from_link));
            colliders.extend(&cs);
            finger_colliders.push(cs);
            let frame = axis_frame(finger);
            let effort = effort_n.unwrap_or(finger.effort_n) as f32;
            let mut joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
                .local_frame1(to_pose(&(finger.palm_from_joint * frame)))
                .local_frame2(to_pose(&frame))
                .limits(
                    JointAxis::LinX,
                    [finger.lower_m as f32, finger.upper_m as f32],
                )
                .contacts_enabled(false)
                .build();
            joint.set_motor_model(JointAxis::LinX, MotorModel::ForceBased);
            joint.set_motor_velocity(JointAxis::LinX, 0.0, MOTOR_GAIN);
            joint.set_motor_max_force(JointAxis::LinX, effort);
            let handle = world
                .physics
                .multibody_joints
                .insert(palm, body, joint, true)
                .expect("a fresh finger body joins the palm's multibody");
            fingers.push(body);
            joints.push(handle);
        }
        let bodies = Self {
            palm,
            fingers: [fingers[0], fingers[1]],
            joints: [joints[0], joints[1]],
            colliders,
            finger_colliders: [finger_colliders[0].clone(), finger_colliders[1].clone()],
        };
        bodies.set_initial_joints(world, model, q);
        bodies
    }

    fn set_initial_joints(&self, world: &mut SimWorld, model: &GripperModel, q: [f64; 2]) {
        let physics = &mut world.physics;
        let (multibody, _) = physics
            .multibody_joints
            .get_mut(self.joints[0])
            .expect("the finger joint exists");
        let link_ids = self.fingers.map(|body| link0_id(multibody, body));
        let mut displacement = vec![0.0f32; multibody.ndofs()];
        for (i, &link_id) in link_ids.iter().enumerate() {
            let link = multibody.link(link_id).expect("a finger link");
            displacement[link.assembly_id()] = q[i] as f32;
        }
        multibody.apply_displacements(&displacement);
        for (follower, leader) in [(1usize, 0usize), (0, 1)] {
            if let Some((mult, offset)) = model.fingers[follower].mimic {
                multibody.add_dof_coupling(MultibodyDofCoupling {
                    link1: link_ids[leader],
                    dof1: 0,
                    axis1: 0,
                    link2: link_ids[follower],
                    dof2: 0,
                    axis2: 0,
                    coeff: mult as f32,
                    offset: offset as f32,
                });
            }
        }
        multibody.forward_kinematics(&physics.bodies, true);
        multibody.update_rigid_bodies(&mut physics.bodies, true);
    }

    /// The joint positions of the two fingers, m.
    pub fn joint_positions(&self, world: &SimWorld) -> [f64; 2] {
        self.joints.map(|h| {
            let (multibody, link_id) = world
                .physics
                .multibody_joints
                .get(h)
                .expect("the finger joint exists");
            f64::from(
                multibody
                    .link(link_id)
                    .expect("a finger link")
                    .joint
                    .coords()[0],
            )
        })
    }

    /// Sets both finger motors' target joint velocities, m/s (a `<mimic>` coupling keeps the pair
    /// in step; each motor is limited to the joint's effort, so each finger squeezes with it).
    pub fn set_finger_velocity(&self, world: &mut SimWorld, velocity_q: [f64; 2]) {
        for (joint, velocity) in self.joints.iter().zip(velocity_q) {
            let (multibody, link_id) = world
                .physics
                .multibody_joints
                .get_mut(*joint)
                .expect("the finger joint exists");
            let link = multibody.link_mut(link_id).expect("a finger link");
            link.joint
                .data
                .set_motor_velocity(JointAxis::LinX, velocity as f32, MOTOR_GAIN);
        }
    }

    /// Drives the palm towards `target` (world_from_palm) within one step: its six root velocities
    /// are set to (target - current) / dt.
    pub fn drive_palm(&self, world: &mut SimWorld, target: &Isometry3<f64>) {
        let dt = f64::from(world.physics.integration_parameters.dt);
        let current = from_pose(world.physics.bodies[self.palm].position());
        let linear = (target.translation.vector - current.translation.vector) / dt;
        let delta = target.rotation * current.rotation.inverse();
        let angular = delta.scaled_axis() / dt;
        let (multibody, _) = world
            .physics
            .multibody_joints
            .get_mut(self.joints[0])
            .expect("the finger joint exists");
        let mut velocity = multibody.generalized_velocity_mut();
        let (lin, ang) = (to_vector(&linear), to_vector(&angular));
        velocity[0] = lin.x;
        velocity[1] = lin.y;
        velocity[2] = lin.z;
        velocity[3] = ang.x;
        velocity[4] = ang.y;
        velocity[5] = ang.z;
    }

    /// world_from_palm now.
    pub fn palm_pose(&self, world: &SimWorld) -> Isometry3<f64> {
        from_pose(world.physics.bodies[self.palm].position())
    }
}

fn link0_id(multibody: &Multibody, body: RigidBodyHandle) -> usize {
    multibody
        .links()
        .find(|l| l.rigid_body_handle() == body)
        .map(|l| l.link_id())
        .expect("the body is a link of this multibody")
}
