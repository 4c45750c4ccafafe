//! What can happen in a grasp trial: the outcome kinds a trial reports and a scene's reference
//! grasps expect. The measured figures live with the trial (`sim::TrialResult`).

use serde::{Deserialize, Serialize};

/// The kind of a trial's outcome, in the order the trial checks them.
/// Scene files name the variants as they are (`expected: Success`); JSON writes them in
/// snake_case (`"outcome": "success"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all(serialize = "snake_case"))]
pub enum OutcomeKind {
    /// The object rose with the gripper to at least the success fraction of the lift height and
    /// both fingers still touch it at the end of the hold.
    Success,
    /// The fingers closed on the object but it was not held at the end (fell during lift or hold).
    Dropped,
    /// Still held by both fingers at the end, but it moved in the hand by more than the slip
    /// threshold (so it did not rise with the gripper).
    Slipped,
    /// The fingers closed on nothing: no finger touched the object.
    Missed,
    /// The gripper touched the object or the table before closing.
    CollisionOnApproach,
    /// The grasp needs a wider opening than the gripper has.
    Unreachable,
    /// The simulation produced non-finite numbers or runaway velocities.
    PhysicsUnstable,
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
            OutcomeKind::PhysicsUnstable => "physics_unstable",
        }
    }

    /// Every kind, in check order.
    pub const ALL: [OutcomeKind; 7] = [
        OutcomeKind::Success,
        OutcomeKind::Dropped,
        OutcomeKind::Slipped,
        OutcomeKind::Missed,
        OutcomeKind::CollisionOnApproach,
        OutcomeKind::Unreachable,
        OutcomeKind::PhysicsUnstable,
    ];
}

impl std::fmt::Display for OutcomeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
