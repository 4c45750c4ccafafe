//! Scenes: the serde types of `scenes/*.ron`, and loading them with checks that name the line,
//! column or field.

mod checks;
mod limits;
mod load;
mod schema;
mod urdf_object;
mod vary;

pub use checks::{DEFAULT_OBJECT_COLOUR, MeshFile, is_snake_case};
pub use limits::{GRIPPER_BODIES, LIMITS, Limit, MAX_TRIAL_STEPS, MAX_TRIAL_WORK, limit, show};
pub use load::{
    LoadedScene, check_scene, check_scene_in_view, check_unique_names, load_scene, load_scene_dir,
    parse_scene, scene_files,
};
pub use schema::{
    ApproachContact, CameraPose, CameraSpec, GraspSpec, GripperSpec, Object, PoseSpec,
    ReferenceGrasp, Room, Scene, Shape, SuccessRule, Table, TrialConfig, View,
};
pub use urdf_object::{UrdfObject, read_urdf_object};
pub use vary::{Variation, vary};
