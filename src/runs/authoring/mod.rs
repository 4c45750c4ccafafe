//! Writing scenes for a user's own objects: `scene new` (a complete scene from mesh files, each
//! resting on its most stable face, both views framed to them) and `scene ceiling-refs`
//! (reference grasps found by search, so a user's scene can join their regression suite); a scene
//! per object of a generated library (`objects --scenes`).

mod library_scenes;
mod mass;
mod new;
mod paths;
mod references;
mod row;
mod text;

pub use library_scenes::{decompose_library, write_library_scenes};
pub use mass::{DEFAULT_DENSITY_KG_M3, MassSpec};
pub use new::{
    DEFAULT_FRICTION, MAX_ACROSS_M, MIN_ACROSS_M, MeshSize, NewObject, NewScene, NewSceneConfig,
    PlacedObject, SETTLE_S, TABLE_HEIGHT_M, new_scene, placed_scene_text,
};
pub use paths::{relative_to, scene_text};
pub use references::{add_ceiling_references, ceiling_references, with_references};
pub use row::GAP_M;
pub use text::{MeshObjectText, ReferenceText, insert_field, num, references_field};
