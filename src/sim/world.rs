//! The physics world of a scene in rapier3d: the table (fixed), the objects (dynamic), and the
//! integration settings that grasp stably (see the README): Z up, gravity -9.81, dt and solver
//! iterations from the scene, one internal PGS iteration, `length_unit` 0.1 (the default 1.0 lets
//! contacts sink millimetres), contact softness at 120 Hz with damping ratio 5.
//!
//! Friction combines by the smaller coefficient of the two colliders, so a scene's friction value
//! is what its object actually has against the (high-friction) finger pads.

use super::convert::{from_pose, from_vector, to_pose};
use super::shapes::object_shape;
use crate::error::Result;
use crate::frames::rotation_from_rpy;
use crate::scene::{LoadedScene, PoseSpec};
use nalgebra::{Isometry3, Translation3};
use rapier3d::prelude::*;

/// One dynamic object of the scene.
#[derive(Debug, Clone)]
pub struct ObjectBody {
    /// The scene's name for it.
    pub name: String,
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its collider.
    pub collider: ColliderHandle,
}

/// The simulated scene.
pub struct SimWorld {
    /// rapier's world: bodies, colliders, joints, pipeline.
    pub physics: PhysicsWorld,
    /// The table's collider.
    pub table: ColliderHandle,
    /// The objects, in scene order.
    pub objects: Vec<ObjectBody>,
    /// Simulated time so far, s.
    pub time_s: f64,
}

/// The world pose of a scene pose.
pub fn pose_of(spec: &PoseSpec) -> Isometry3<f64> {
    let (x, y, z) = spec.position_m;
    let (r, p, w) = spec.rpy_rad;
    Isometry3::from_parts(Translation3::new(x, y, z), rotation_from_rpy(r, p, w))
}

impl SimWorld {
    /// Builds the table and the objects of `scene` (not yet settled).
    pub fn build(scene: &LoadedScene) -> Result<Self> {
        let trial = &scene.scene.trial;
        let mut physics = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -9.81),
            ..Default::default()
        };
        let params = &mut physics.integration_parameters;
        params.dt = trial.dt_s as f32;
        params.num_solver_iterations = trial.solver_iterations;
        params.num_internal_pgs_iterations = 1;
        params.length_unit = 0.1;
        params.contact_softness.natural_frequency = 120.0;
        params.contact_softness.damping_ratio = 5.0;

        let t = &scene.scene.table;
        let table_body = physics.bodies.insert(
            RigidBodyBuilder::fixed()
                .translation(Vector::new(
                    0.0,
                    0.0,
                    (t.height_m - t.thickness_m / 2.0) as f32,
                ))
                .build(),
        );
        let table = physics.colliders.insert_with_parent(
            ColliderBuilder::cuboid(
                (t.size_m.0 / 2.0) as f32,
                (t.size_m.1 / 2.0) as f32,
                (t.thickness_m / 2.0) as f32,
            )
            .friction(t.friction as f32)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .build(),
            table_body,
            &mut physics.bodies,
        );
        let mut objects = Vec::with_capacity(scene.scene.objects.len());
        for (object, mesh_path) in scene.scene.objects.iter().zip(&scene.mesh_paths) {
            let (shape, shape_pose) = object_shape(&object.shape, mesh_path.as_deref())?;
            let body = physics.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(to_pose(&pose_of(&object.pose)))
                    .can_sleep(false)
                    .build(),
            );
            let collider = physics.colliders.insert_with_parent(
                ColliderBuilder::new(shape)
                    .position(shape_pose)
                    .mass(object.mass_kg as f32)
                    .friction(object.friction as f32)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .restitution(object.restitution as f32)
                    .build(),
                body,
                &mut physics.bodies,
            );
            objects.push(ObjectBody {
                name: object.name.clone(),
                body,
                collider,
            });
        }
        Ok(Self {
            physics,
            table,
            objects,
            time_s: 0.0,
        })
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.physics.step();
        self.time_s += f64::from(self.physics.integration_parameters.dt);
    }

    /// Steps for `seconds` of simulated time.
    pub fn run_for(&mut self, seconds: f64) {
        let dt = f64::from(self.physics.integration_parameters.dt);
        for _ in 0..(seconds / dt).round() as usize {
            self.step();
        }
    }

    /// The world pose of object `i`.
    pub fn object_pose(&self, i: usize) -> Isometry3<f64> {
        from_pose(self.physics.bodies[self.objects[i].body].position())
    }

    /// The largest linear speed of any object, m/s (NaN if a body is not finite).
    pub fn max_object_speed(&self) -> f64 {
        self.objects
            .iter()
            .map(|o| from_vector(self.physics.bodies[o.body].linvel()).norm())
            .fold(
                0.0,
                |a: f64, b| if b.is_nan() { f64::NAN } else { a.max(b) },
            )
    }
}
