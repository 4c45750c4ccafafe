//! Physics: the scene in rapier3d, the gripper's bodies (from [`crate::gripper`]), and the
//! lift trial.

pub mod capture;
pub mod convert;
mod decomposition_cache;
mod decomposition_quality;
mod gripper;
mod height_chart;
mod merged_shell;
mod meshes;
mod report;
mod room;
mod shapes;
mod tessellate;
mod trial;
mod world;

pub use decomposition_quality::{BallRest, DecompositionQuality, decomposition_quality};
pub use gripper::{GripperBodies, MOTOR_GAIN, PAD_FRICTION};
pub use height_chart::height_chart;
pub use meshes::{BodyMeshes, Shown, TrialMeshes, sample_pose};
pub use report::{GraspTrialReport, Recorder, run_recorded};
pub use room::{LEG_INSET_M, LEG_SIDE_M, ROOM_SLAB_M, room_instances};
pub use shapes::{
    DECOMPOSITION, Decomposition, ObjectShape, PATCH_CELL_M, SHELL_DEPTH_M, cached_decomposition,
    decompose, decompose_with, decomposed_mesh, decomposition_cache_file,
};
pub use tessellate::{
    GRIPPER_COLOUR, ROUND_TOLERANCE_M, cylinder_segments, sphere_segments, tessellate,
};
pub use trial::{
    ClutterTrial, ContactReport, ObjectSample, Phase, TOUCH_DISTANCE_M, TargetRule, Trial,
    TrialResult, TrialSample, classify,
};
pub use world::{ObjectBody, SimWorld, pose_of};
