//! Stepping a trial's world and measuring it: contacts between colliders, the grip on each
//! object, how far objects rose, and the result a phase ends the trial with.

use super::*;

/// Whether two colliders touch: they pushed in the last step, or a solver contact is within
/// [`TOUCH_DISTANCE_M`].
pub(super) fn touching(world: &SimWorld, a: ColliderHandle, b: ColliderHandle) -> bool {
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
pub(super) fn contact_impulse(
    world: &SimWorld,
    a: ColliderHandle,
    b: ColliderHandle,
) -> Vector3<f64> {
    let Some(pair) = world.physics.narrow_phase.contact_pair(a, b) else {
        return Vector3::zeros();
    };
    let sign = if pair.collider1 == a { -1.0 } else { 1.0 };
    super::super::convert::from_vector(pair.total_impulse()) * sign
}

/// The deepest solver contact of a touching pair: the midpoint of its two surface points, world, m.
pub(super) fn contact_point(
    world: &SimWorld,
    a: ColliderHandle,
    b: ColliderHandle,
) -> Option<[f64; 3]> {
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
    pub(super) fn step(&mut self, phase: Phase) -> bool {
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
    pub(super) fn grip(&self) -> (f64, usize) {
        match self.target {
            Some(i) => self.grip_on(i),
            None => self
                .grasped()
                .map_or((0.0, 0), |(_, force, fingers)| (force, fingers)),
        }
    }

    /// The object the most fingers touch, with [`Run::grip_on`]'s figures; none when no finger
    /// touches any.
    pub(super) fn grasped(&self) -> Option<(usize, f64, usize)> {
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
    pub(super) fn grip_on(&self, i: usize) -> (f64, usize) {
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
    pub(super) fn link_name(&self, collider: ColliderHandle) -> &str {
        (0..2)
            .find(|&i| self.bodies.finger_colliders[i].contains(&collider))
            .map_or(self.model.palm.name.as_str(), |i| {
                self.model.fingers[i].link.name.as_str()
            })
    }

    /// The first (in collider order) contact of `gripper` colliders with an object or the table.
    pub(super) fn first_contact(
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

    pub(super) fn closing_velocity(&self) -> [f64; 2] {
        let v = self.config.close_speed_m_s;
        [0, 1].map(|i| -v * self.model.fingers[i].opening_per_m.signum())
    }

    /// The result of a trial ended with `outcome`, with the figures it measured; the grip forces
    /// are read here, except where nothing was (unreachable: the gripper was never placed;
    /// unstable: the world is not finite).
    pub(super) fn result(
        &self,
        outcome: OutcomeKind,
        figures: Figures,
        first_contact: Option<ContactReport>,
        reason: String,
    ) -> TrialResult {
        let (final_grip, fingers) = self.grip();
        let placed = outcome != OutcomeKind::Unreachable;
        let finite = placed && outcome != OutcomeKind::PhysicsUnstable;
        TrialResult {
            outcome,
            success: outcome == OutcomeKind::Success,
            lift_height_m: figures.rise_m,
            slip_m: figures.slip_m,
            peak_grip_force_n: placed.then_some(self.peak_grip_n),
            final_grip_force_n: finite.then_some(final_grip),
            closed_opening_m: figures.closed_opening_m,
            fingers_in_contact: fingers,
            steps: self.steps,
            first_contact,
            reason,
        }
    }

    /// How far the target has risen from its settled height, m (`None` without a target: the
    /// clearing scenarios before closing found one).
    pub(super) fn measured_rise(&self) -> Option<f64> {
        self.target.map(|i| self.rise_of(i))
    }

    /// How far the target has risen from its settled height, m (0 without a target).
    pub(super) fn rise(&self) -> f64 {
        self.target.map_or(0.0, |i| self.rise_of(i))
    }

    /// How far object `i` has risen from its settled height, m.
    pub(super) fn rise_of(&self, i: usize) -> f64 {
        self.world.object_pose(i).translation.vector.z - self.start_z[i]
    }

    /// The objects risen at least the success fraction of the lift height.
    pub(super) fn lifted(&self) -> Vec<usize> {
        let needed = self.config.success_lift_fraction * self.config.lift_height_m;
        (0..self.world.objects.len())
            .filter(|&i| self.rise_of(i) >= needed)
            .collect()
    }

    /// One step; a runaway simulation ends the trial (`physics_unstable`).
    pub(super) fn step_or_end(&mut self, phase: Phase) -> Ended<()> {
        if self.step(phase) {
            Ok(())
        } else {
            Err(Box::new(self.unstable(phase)))
        }
    }

    pub(super) fn unstable(&self, phase: Phase) -> TrialResult {
        let reason = format!(
            "the simulation became unstable during the {phase} at t = {:.3} s (a non-finite pose, or an object faster than {} m/s)",
            self.world.time_s, self.config.runaway_speed_m_s
        );
        self.result(OutcomeKind::PhysicsUnstable, Figures::NONE, None, reason)
    }
}

/// What a trial measured before it ended, each `None` when it was not (see [`TrialResult`]).
pub(super) struct Figures {
    pub(super) rise_m: Option<f64>,
    pub(super) slip_m: Option<f64>,
    pub(super) closed_opening_m: Option<f64>,
}

impl Figures {
    /// Nothing measured.
    pub(super) const NONE: Figures = Figures {
        rise_m: None,
        slip_m: None,
        closed_opening_m: None,
    };
}
