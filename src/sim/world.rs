//! The physics world of a scene in rapier3d: the table (fixed), the objects (dynamic), and the
//! integration settings that grasp stably (see docs/scenes.md): Z up, gravity -9.81, dt, solver
//! iterations and the prediction distance from the scene, one internal PGS iteration,
//! `length_unit` 0.1 (the default 1.0 lets contacts sink millimetres), contact softness from the
//! scene (960 Hz with damping ratio 5 by default), and no contact clustering (see `build`).
//!
//! Friction combines by the smaller coefficient of the two colliders, so a scene's friction value
//! is what its object actually has against the (high-friction) finger pads.

use super::convert::{from_pose, from_vector, to_pose};
use super::shapes::object_shape;
use crate::scene::{LoadedScene, PoseSpec};
use crate::util::error::Result;
use crate::util::frames::rotation_from_rpy;
use nalgebra::{Isometry3, Translation3};
use rapier3d::prelude::*;

/// One dynamic object of the scene.
#[derive(Debug, Clone)]
pub struct ObjectBody {
    /// The scene's name for it.
    pub name: String,
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its colliders: one per convex part (one for a primitive).
    pub colliders: Vec<ColliderHandle>,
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

/// How much closer than the shapes really are a solver contact may claim to be, m.
pub const CONTACT_CHECK_TOLERANCE_M: f32 = 0.001;

/// Drops solver contacts the geometry does not support, between a convex part of a mesh object
/// and anything: a manifold whose contacts claim a separation more than
/// [`CONTACT_CHECK_TOLERANCE_M`] below the two colliders' exact distance (parry's distance query
/// at their current poses; for overlapping colliders, minus the overlap's depth from its contact
/// query, so that an overlap deeper than the tolerance keeps the contacts that undo it). rapier's
/// persistent convex-convex manifolds now and then held such contacts between a finger and a convex
/// part of a mesh object, 6 to 30 mm from it, and pushed objects the gripper never reached (an
/// exact query at the same poses finds no contact).
struct CheckedContacts;

impl PhysicsHooks for CheckedContacts {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (c1, c2) = (
            &context.colliders[context.collider1],
            &context.colliders[context.collider2],
        );
        // Only the convex parts of meshes: primitives' manifolds are exact.
        if c1.shape().as_convex_polyhedron().is_none()
            && c2.shape().as_convex_polyhedron().is_none()
        {
            return;
        }
        // No solver contacts (every contact point of the pair is beyond rapier's prediction
        // distance this step): nothing to drop. In `synth` these are 43 % of the calls; skipping
        // their two queries takes the hook from 20 % to 17 % of the CPU, the same bits.
        if context
            .rigid()
            .is_none_or(|manifold| manifold.solver_contacts.is_empty())
        {
            return;
        }
        let (p1, s1, p2, s2) = (c1.position(), c1.shape(), c2.position(), c2.shape());
        let Ok(mut distance) = rapier3d::parry::query::distance(p1, s1, p2, s2).map(|d| d.distance)
        else {
            return;
        };
        if distance <= 0.0 {
            // Overlapping: the distance query says 0; the contact query gives the depth (as a
            // negative distance), so contacts of a deeper overlap are kept and push it apart.
            match rapier3d::parry::query::contact(p1, s1, p2, s2, 0.0) {
                Ok(Some(contact)) => distance = distance.min(contact.dist),
                _ => return,
            }
        }
        if let Some(manifold) = context.rigid_mut() {
            manifold
                .solver_contacts
                .retain(|c| c.dist >= distance - CONTACT_CHECK_TOLERANCE_M);
        }
    }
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
        // rapier's prediction distance is normalised by the length unit (0.02 x 0.1 = 2 mm by
        // default).
        params.normalized_prediction_distance =
            (trial.prediction_distance_m / f64::from(params.length_unit)) as f32;
        params.contact_softness.natural_frequency = trial.contact_frequency_hz as f32;
        params.contact_softness.damping_ratio = trial.contact_damping_ratio as f32;
        // Off: clustering merges the manifolds of a compound's parts that share a normal, and made
        // a finger 11 mm from a tape roll's wall "touch" its top (a spurious contact with a push).
        params.contact_clustering = false;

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
        let objects = (scene.scene.objects.iter().zip(&scene.meshes))
            .map(|(object, mesh)| add_object(&mut physics, object, mesh.as_ref()))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            physics,
            table,
            objects,
            time_s: 0.0,
        })
    }

    /// A copy of this world in its current state, to simulate on from here: every body, collider,
    /// joint, contact (with its warm-start impulses), the broad phase's tree and the islands;
    /// a fresh pipeline (its buffers are rebuilt each step). Stepping the copy gives the same bits
    /// as stepping this world would (tested in `trial`: a trial on a copy of the settled world
    /// equals one that built and settled its own).
    pub fn duplicate(&self) -> Self {
        let p = &self.physics;
        Self {
            physics: PhysicsWorld {
                gravity: p.gravity,
                integration_parameters: p.integration_parameters,
                islands: p.islands.clone(),
                broad_phase: p.broad_phase.clone(),
                narrow_phase: p.narrow_phase.clone(),
                bodies: p.bodies.clone(),
                colliders: p.colliders.clone(),
                impulse_joints: p.impulse_joints.clone(),
                multibody_joints: p.multibody_joints.clone(),
                soft_bodies: p.soft_bodies.clone(),
                ccd_solver: p.ccd_solver.clone(),
                ..Default::default()
            },
            table: self.table,
            objects: self.objects.clone(),
            time_s: self.time_s,
        }
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.physics.step_with_events(&CheckedContacts, &());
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
        self.max_speed_on(None)
    }

    /// The largest linear speed of the objects still on `table` (all of them with `None`), m/s
    /// (NaN if a body is not finite): an object that fell off keeps falling, and is left out.
    pub fn max_speed_on(&self, table: Option<&crate::scene::Table>) -> f64 {
        (0..self.objects.len())
            .filter(|&i| table.is_none_or(|t| !t.is_off(&self.object_pose(i).translation.vector)))
            .map(|i| from_vector(self.physics.bodies[self.objects[i].body].linvel()).norm())
            .fold(
                0.0,
                |a: f64, b| if b.is_nan() { f64::NAN } else { a.max(b) },
            )
    }
}

/// Adds `object` (its mesh file, when it is a mesh) as a dynamic body of its parts: the mass
/// distributed as its solid's, the colliders massless, every contact through the hook.
fn add_object(
    physics: &mut PhysicsWorld,
    object: &crate::scene::Object,
    mesh: Option<&crate::scene::MeshFile>,
) -> Result<ObjectBody> {
    let geometry = object_shape(&object.shape, mesh)?;
    // The object's mass distributed as its solid's; the colliders carry none.
    let unit = geometry.unit_mass;
    let scale = object.mass_kg as f32 / unit.mass().max(f32::MIN_POSITIVE);
    let mass = MassProperties::with_principal_inertia_frame(
        unit.local_com,
        object.mass_kg as f32,
        unit.principal_inertia() * scale,
        unit.principal_inertia_local_frame,
    );
    let body = physics.bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(to_pose(&pose_of(&object.pose)))
            .can_sleep(false)
            .additional_mass_properties(mass)
            .build(),
    );
    let colliders = geometry
        .parts
        .iter()
        .map(|(pose, part)| {
            let collider = ColliderBuilder::new(part.clone())
                .position(*pose)
                .density(0.0)
                .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
                .friction(object.friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(object.restitution as f32)
                .build();
            physics
                .colliders
                .insert_with_parent(collider, body, &mut physics.bodies)
        })
        .collect();
    Ok(ObjectBody {
        name: object.name.clone(),
        body,
        colliders,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::load_scene;

    /// The scene's prediction distance reaches rapier: the default gives rapier's own default
    /// (0.02 of the 0.1 length unit: the bits every baseline was recorded with), and a scene's
    /// `trial: (prediction_distance_m: 0.0005)` gives 0.5 mm.
    #[test]
    fn the_prediction_distance_is_the_scenes() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/box.ron");
        let mut scene = load_scene(&path).unwrap();
        let world = SimWorld::build(&scene).unwrap();
        let params = &world.physics.integration_parameters;
        let rapier = IntegrationParameters::default().normalized_prediction_distance;
        assert_eq!(params.normalized_prediction_distance, rapier);
        assert_eq!(params.prediction_distance(), rapier * 0.1);
        scene.scene.trial.prediction_distance_m = 0.0005;
        let world = SimWorld::build(&scene).unwrap();
        let distance_m = world.physics.integration_parameters.prediction_distance();
        assert!(
            (f64::from(distance_m) - 0.0005).abs() < 1e-9,
            "{distance_m}"
        );
    }

    /// The scene's contact softness reaches rapier: 960 Hz and a damping ratio of 5 unless the
    /// scene says otherwise, and `trial: (contact_frequency_hz: 120, contact_damping_ratio: 1)`
    /// gives those; the frequency is always written back (a results file of the softer physics
    /// before it has none), the damping ratio only when it is not the default.
    #[test]
    fn the_contact_softness_is_the_scenes() {
        // rapier's (frequency, damping ratio) for the scene, and its trial settings as written.
        let softness_and_written = |scene: &LoadedScene| {
            let world = SimWorld::build(scene).unwrap();
            let softness = world.physics.integration_parameters.contact_softness;
            let written = ron::to_string(&scene.scene.trial).unwrap();
            (
                (softness.natural_frequency, softness.damping_ratio),
                written,
            )
        };
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/box.ron");
        let mut scene = load_scene(&path).unwrap();
        let (softness, written) = softness_and_written(&scene);
        assert_eq!(softness, (960.0, 5.0));
        assert!(
            written.contains("contact_frequency_hz:960.0") && !written.contains("damping"),
            "{written}"
        );
        scene.scene.trial.contact_frequency_hz = 120.0;
        scene.scene.trial.contact_damping_ratio = 1.0;
        let (softness, written) = softness_and_written(&scene);
        assert_eq!(softness, (120.0, 1.0));
        assert!(
            written.contains("contact_frequency_hz:120.0")
                && written.contains("contact_damping_ratio:1.0"),
            "{written}"
        );
    }
}
