//! What can happen in a grasp trial: the outcome kinds a trial reports and a scene's reference
//! grasps expect. The measured figures live with the trial (`sim::TrialResult`).

use serde::{Deserialize, Serialize};

/// The kind of a trial's outcome, in the order the trial checks them.
/// Scene files name the variants as they are (`expected: Success`); JSON writes them in
/// snake_case (`"outcome": "success"`), and either form reads back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all(serialize = "snake_case"))]
pub enum OutcomeKind {
    /// The object rose with the gripper to at least the success fraction of the lift height and
    /// both fingers still touch it at the end of the hold.
    #[serde(alias = "success")]
    Success,
    /// The fingers closed on the object but it was not held at the end (fell during lift or hold).
    #[serde(alias = "dropped")]
    Dropped,
    /// Still held by both fingers at the end, but it moved in the hand by more than the slip
    /// threshold (so it did not rise with the gripper).
    #[serde(alias = "slipped")]
    Slipped,
    /// The fingers closed on nothing: no finger touched the object.
    #[serde(alias = "missed")]
    Missed,
    /// The gripper touched the object or the table before closing.
    #[serde(alias = "collision_on_approach")]
    CollisionOnApproach,
    /// The grasp needs a wider opening than the gripper has.
    #[serde(alias = "unreachable")]
    Unreachable,
    /// The projection found no height at which the fingers and the palm land clear of what is
    /// under them (nothing simulated).
    #[serde(alias = "jaws_blocked")]
    JawsBlocked,
    /// Two or more objects rose with the gripper (the clearing scenarios: a failed attempt).
    #[serde(alias = "double_pick")]
    DoublePick,
    /// The simulation produced non-finite numbers or runaway velocities.
    #[serde(alias = "physics_unstable")]
    PhysicsUnstable,
    /// The predictor proposed nothing, or nothing with a depth reading to project (closed loop
    /// only).
    #[serde(alias = "no_grasp")]
    NoGrasp,
}

impl OutcomeKind {
    /// The snake_case name used in JSON and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            OutcomeKind::Success => "success",
            OutcomeKind::Dropped => "dropped",
            OutcomeKind::Slipped => "slipped",
            OutcomeKind::Missed => "missed",
            OutcomeKind::CollisionOnApproach => "collision_on_approach",
            OutcomeKind::Unreachable => "unreachable",
            OutcomeKind::JawsBlocked => "jaws_blocked",
            OutcomeKind::DoublePick => "double_pick",
            OutcomeKind::PhysicsUnstable => "physics_unstable",
            OutcomeKind::NoGrasp => "no_grasp",
        }
    }

    /// Every kind, in check order.
    pub const ALL: [OutcomeKind; 10] = [
        OutcomeKind::Success,
        OutcomeKind::Dropped,
        OutcomeKind::Slipped,
        OutcomeKind::Missed,
        OutcomeKind::CollisionOnApproach,
        OutcomeKind::Unreachable,
        OutcomeKind::JawsBlocked,
        OutcomeKind::DoublePick,
        OutcomeKind::PhysicsUnstable,
        OutcomeKind::NoGrasp,
    ];
}

impl std::fmt::Display for OutcomeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl From<crate::grasp::RejectionKind> for OutcomeKind {
    /// The outcome a rejected rectangle counts as (a failed attempt; nothing simulated).
    fn from(kind: crate::grasp::RejectionKind) -> Self {
        match kind {
            crate::grasp::RejectionKind::Unreachable => OutcomeKind::Unreachable,
            crate::grasp::RejectionKind::JawsBlocked => OutcomeKind::JawsBlocked,
            crate::grasp::RejectionKind::NoDepth => OutcomeKind::NoGrasp,
        }
    }
}
