//! The flags of `objects` (a generated object library).

use crate::objects::Kind;
use crate::util::distinct::PathPlan;
use crate::util::jobs::Jobs;
use std::path::PathBuf;

/// The flags of `objects`.
#[derive(clap::Args)]
pub struct ObjectsFlags {
    /// The folder to write the library into.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Objects to make.
    #[arg(long, value_name = "N")]
    pub count: usize,
    /// The seed of every draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Kinds or families to draw from, comma-separated (default: all). Families: revolution,
    /// extrusion, superquadric, compound; kinds: bottle, cup, vase, bowl, block, bar, l-shape,
    /// t-shape, plate, polygon, egg, pear, rounded-box, mug, hammer, spray-bottle.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = Kind::parse_list)]
    pub kinds: Vec<Vec<Kind>>,
    /// The gripper whose widest opening the sizes are drawn against, and which --scenes names: a
    /// URDF, or a name in robots/ (default parallel_gripper, 0.10 m).
    #[arg(long, value_name = "NAME|URDF", value_parser = crate::gripper::parse_flag)]
    pub gripper: Option<PathBuf>,
    /// Skip the decompositions (they are then made, and cached, on first use).
    #[arg(long)]
    pub no_decompose: bool,
    /// Also write a scene per object into DIR/scenes (as `scene new --mesh` does: the object on
    /// its most stable face, both views framed, the gripper), so `batch`, `ceiling`, `synth` and
    /// `trial` take the library as they take scenes/.
    #[arg(long)]
    pub scenes: bool,
    /// The worker threads.
    #[command(flatten)]
    pub jobs: Jobs,
}

impl ObjectsFlags {
    /// What the generator reads and writes ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--gripper", self.gripper.as_deref())
            .fills("--out", Some(&self.out));
        plan
    }
}
