//! When a trial may stop before its protocol's end: its outcome can no longer change.
//!
//! The decision rule (the full protocol runs on when any part of it fails; tested against the full
//! protocol in `tests/it/early_stop.rs`):
//! - **Closing on nothing** (would end `missed`): no finger touches the object the trial is about
//!   (or, in the clearing scenarios, any object), the finger joints have moved less than 10 um a
//!   step, and every object on the table moves slower than [`REST_SPEED_M_S`] and turns slower
//!   than [`REST_TURN_RAD_S`], all for [`QUIET_S`] in a row. The palm is held still while closing,
//!   so a world at rest stays at rest: the rest of the closing time changes nothing.
//! - **Lost in the lift or the hold** (would end `dropped`): the object has had fewer than two
//!   fingers on it; no collider of the gripper has a contact (a solver contact, speculative ones
//!   included) with any object; the gripper's lowest point is at least [`CLEARANCE_M`] above
//!   every object's highest; and every object on the table is at rest as above; all for
//!   [`QUIET_S`] in a row. From there the gripper only rises (or holds), the fingers close on air,
//!   and nothing on the table can reach it: no finger touches anything at the end, so the outcome
//!   is `dropped` (or a double pick, which needs two objects risen with the gripper: none is).
//!   The figures are read then, as the end would: the object's rise where it rests, and its slip
//!   against the palm's last commanded pose (the top of the lift).
//!
//! Objects off the table (pushed off in clutter) are out of the trial, as for the runaway check.

use super::*;

/// An object slower than this counts as at rest, m/s.
pub const REST_SPEED_M_S: f64 = 0.005;
/// An object turning slower than this counts as at rest, rad/s.
pub const REST_TURN_RAD_S: f64 = 0.05;
/// How long the world must stay quiet before a trial stops early, s.
pub const QUIET_S: f64 = 0.1;
/// How far above every object the gripper must be before a lost trial stops early, m.
pub const CLEARANCE_M: f64 = 0.01;

/// Counts the steps in a row a stopping condition has held.
pub(super) struct Quiet {
    steps: usize,
    needed: usize,
}

impl Quiet {
    pub(super) fn new(dt_s: f64) -> Self {
        Self {
            steps: 0,
            needed: (QUIET_S / dt_s).ceil().max(1.0) as usize,
        }
    }

    /// Whether the condition has held long enough, given whether it holds now.
    pub(super) fn holds_long_enough(&mut self, now: bool) -> bool {
        self.steps = if now { self.steps + 1 } else { 0 };
        self.steps >= self.needed
    }
}

impl Run<'_, '_> {
    /// Every object on the table (off it: out of the trial) at rest.
    pub(super) fn objects_at_rest(&self) -> bool {
        let table = &self.scene_table;
        self.world.objects.iter().enumerate().all(|(i, object)| {
            if table.is_off(&self.world.object_pose(i).translation.vector) {
                return true;
            }
            let body = &self.world.physics.bodies[object.body];
            let speed = super::super::convert::from_vector(body.linvel()).norm();
            let turn = super::super::convert::from_vector(body.angvel()).norm();
            speed < REST_SPEED_M_S && turn < REST_TURN_RAD_S
        })
    }

    /// The lift or hold's stopping condition now (see the module's rule): no contact between the
    /// gripper and any object, the gripper [`CLEARANCE_M`] above every object, everything at rest.
    pub(super) fn lost_for_good(&self) -> bool {
        if !self.objects_at_rest() {
            return false;
        }
        let narrow = &self.world.physics.narrow_phase;
        let colliders = &self.world.physics.colliders;
        let gripper_touches = self.bodies.colliders.iter().any(|&g| {
            narrow.contact_pairs_with(g).any(|pair| {
                let other = if pair.collider1 == g {
                    pair.collider2
                } else {
                    pair.collider1
                };
                // Not the table, not the gripper itself: an object.
                other != self.world.table
                    && !self.bodies.colliders.contains(&other)
                    && pair.has_any_active_contact()
            })
        });
        if gripper_touches {
            return false;
        }
        let lowest_gripper_m = self
            .bodies
            .colliders
            .iter()
            .map(|&g| f64::from(colliders[g].compute_aabb().mins.z))
            .fold(f64::INFINITY, f64::min);
        let highest_object_m = self
            .world
            .objects
            .iter()
            .flat_map(|o| &o.colliders)
            .map(|&c| f64::from(colliders[c].compute_aabb().maxs.z))
            .fold(f64::NEG_INFINITY, f64::max);
        lowest_gripper_m >= highest_object_m + CLEARANCE_M
    }
}
