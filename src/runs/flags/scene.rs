//! The flags of `scene new` (a scene from mesh files) and `scene ceiling-refs` (reference grasps
//! found in physics).

use crate::grasp::ProjectionFlags;
use crate::runs::authoring::DEFAULT_FRICTION;
use crate::util::distinct::PathPlan;
use std::path::PathBuf;

/// The flags of `scene`.
#[derive(clap::Args)]
pub struct SceneFlags {
    /// What to do.
    #[command(subcommand)]
    pub command: SceneCommand,
}

/// The `scene` subcommands.
#[derive(clap::Subcommand)]
pub enum SceneCommand {
    /// Write a complete scene from mesh files: each object resting on its most stable face (found
    /// by settling it in several orientations), side by side on the table, both views framed to
    /// them, the default gripper; then check it.
    New(NewSceneFlags),
    /// Add reference grasps to a scene that has none: a lifting grasp and a failing one, found by
    /// trying candidate rectangles in physics (as `ceiling` does) and re-run as written.
    CeilingRefs(CeilingRefsFlags),
}

/// The flags of `scene new`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("size").args(["scale", "size_m"])))]
#[command(group(clap::ArgGroup::new("weight").args(["mass_kg", "density"])))]
pub struct NewSceneFlags {
    /// A mesh file (OBJ or STL), in metres unless --scale or --size-m says otherwise; repeat for a
    /// scene of several objects. The scene references it relative to its own folder (not copied).
    #[arg(long, required = true, value_name = "FILE")]
    pub mesh: Vec<PathBuf>,
    /// File units to metres for every mesh (0.001 for millimetres).
    #[arg(long)]
    pub scale: Option<f64>,
    /// Scale every mesh so its longest side is this long, metres.
    #[arg(long, value_name = "M")]
    pub size_m: Option<f64>,
    /// Each object's mass, kg.
    #[arg(long, value_name = "KG")]
    pub mass_kg: Option<f64>,
    /// Density times each mesh's volume gives its mass, kg/m^3 (default 500).
    #[arg(long, value_name = "KG_M3")]
    pub density: Option<f64>,
    /// Friction coefficient of every object.
    #[arg(long, default_value_t = DEFAULT_FRICTION)]
    pub friction: f64,
    /// The scene's name (snake_case; default: the scene file's name).
    #[arg(long)]
    pub name: Option<String>,
    /// The gripper the scene names: a URDF, or a name in robots/ (default parallel_gripper).
    #[arg(long, value_name = "NAME|URDF", value_parser = crate::gripper::parse_flag)]
    pub gripper: Option<PathBuf>,
    /// The scene file to write (its folder is created; an existing file is not overwritten).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The flags of `scene ceiling-refs`.
#[derive(clap::Args)]
pub struct CeilingRefsFlags {
    /// The scene file; its reference grasps are added to it in place.
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,
    /// The most candidate rectangles tried.
    #[arg(long, default_value_t = 300)]
    pub candidates: usize,
    /// Seed of the candidate draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How the candidates become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionFlags,
}

impl NewSceneFlags {
    /// What `scene new` reads and writes ([`PathPlan`]; it makes `--out`'s folder, and refuses an
    /// existing `--out` besides).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads_all("--mesh", self.mesh.iter().map(PathBuf::as_path))
            .reads("--gripper", self.gripper.as_deref())
            .writes_making_folder("--out", &self.out);
        plan
    }
}
