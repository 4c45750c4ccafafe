//! The trial's phases in order (approach, close, lift and hold), each of which may end it, and
//! the verdict by the scene's success rule.

use super::early_stop::Quiet;
use super::measure::Figures;
use super::*;

/// What closing left.
pub(super) struct Closed {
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
pub(super) struct Lost {
    phase: Phase,
    t_s: f64,
    rise_m: f64,
}

impl Run<'_, '_> {
    /// The phases in order, each of which may end the trial.
    pub(super) fn protocol(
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
            return Ok(self.result(OutcomeKind::Unreachable, Figures::NONE, None, reason));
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
    pub(super) fn approach(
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
                let figures = Figures {
                    rise_m: self.measured_rise(),
                    slip_m: None,
                    closed_opening_m: Some(opening),
                };
                return Err(Box::new(self.result(
                    OutcomeKind::CollisionOnApproach,
                    figures,
                    Some(contact),
                    reason,
                )));
            }
        }
        Ok((*grasp_palm, None))
    }

    /// Close under the force limit, until both fingers press on the object and stop, or time
    /// runs out; closing on nothing ends the trial (`missed`).
    pub(super) fn close(&mut self, grasp_palm: &Isometry3<f64>) -> Ended<Closed> {
        let steps = (self.config.close_time_s / self.config.dt_s).ceil() as usize;
        let closing = self.closing_velocity();
        let mut still = 0;
        let mut last_q = self.bodies.joint_positions(&self.world);
        let fingers: Vec<ColliderHandle> = self.bodies.finger_colliders.concat();
        let mut first_contact = None;
        let mut quiet = Quiet::new(self.config.dt_s);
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
            // Closed on nothing, and nothing moves: the rest of the closing time changes nothing.
            if self.early_stop
                && quiet.holds_long_enough(on_object == 0 && moved < 1e-5 && self.objects_at_rest())
            {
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
            let figures = Figures {
                rise_m: self.measured_rise(),
                slip_m: None,
                closed_opening_m: Some(opening_m),
            };
            return Err(Box::new(self.result(
                OutcomeKind::Missed,
                figures,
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
    pub(super) fn lift_and_hold(&mut self, grasp_palm: &Isometry3<f64>) -> Ended<Option<Lost>> {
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
        let mut quiet = Quiet::new(config.dt_s);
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
            // Lost, at rest, and out of the risen gripper's way: it ends `dropped` as it is.
            if self.early_stop && lost.is_some() && quiet.holds_long_enough(self.lost_for_good()) {
                self.end_palm = Some(top);
                break;
            }
        }
        Ok(lost)
    }

    /// The outcome a benchmark's own success rule gives at the end of the hold, and why, in
    /// words; `None` under [`SuccessRule::HeldAfterLift`] (and for the failures the other rules
    /// leave to it), which [`classify`] decides.
    pub(super) fn by_success_rule(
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
    pub(super) fn verdict(&self, closed: Closed, lost: Option<Lost>) -> TrialResult {
        let config = self.config;
        // Closing found the target (a trial without one ended as missed).
        let target = self.target.unwrap_or(0);
        let object = &self.world.objects[target].name;
        let end = self.world.object_pose(target);
        let rise = self.rise();
        let end_palm = (self.end_palm).unwrap_or_else(|| self.bodies.palm_pose(&self.world));
        let palm_from_object_end = end_palm.inverse() * end;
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
        let figures = Figures {
            rise_m: Some(rise),
            slip_m: Some(slip),
            closed_opening_m: Some(closed_opening),
        };
        self.result(outcome, figures, closed.first_contact, reason)
    }
}
