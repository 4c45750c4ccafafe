//! The flags of `synth` (physics-labelled grasp data in the Cornell layout).

use crate::grasp::ProjectionFlags;
use crate::scene::View;
use crate::util::distinct::PathPlan;
use crate::util::jobs::Jobs;
use std::path::PathBuf;

/// The flags of `synth`.
#[derive(clap::Args)]
pub struct SynthFlags {
    /// The scene library: a folder of *.ron scene files.
    #[arg(
        long,
        value_name = "DIR",
        required_unless_present = "objects",
        conflicts_with = "objects"
    )]
    pub scenes: Option<PathBuf>,
    /// Draw the scenes from a generated object library (`simgrasp objects`) instead: each image
    /// a fresh table of --scenario; a candidate is positive when exactly one object is lifted
    /// and held.
    #[arg(long, value_name = "DIR")]
    pub objects: Option<PathBuf>,
    /// With --objects: how the objects are put on the table (as `simgrasp bench` does).
    #[arg(long, value_enum, default_value = "isolated", requires = "objects")]
    pub scenario: crate::runs::bench::Scenario,
    /// With --objects: objects per packed or pile table.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=50))]
    pub objects_per_scene: u32,
    /// The gripper: a URDF, or a name in robots/ (default: with --scenes each scene file's, with
    /// --objects parallel_gripper).
    #[arg(long, value_name = "NAME|URDF", value_parser = crate::gripper::parse_flag)]
    pub gripper: Option<PathBuf>,
    /// How rectangles become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionFlags,
    /// Images to write (exactly; ids pcd0100 onwards).
    #[arg(long, value_name = "N")]
    pub images: usize,
    /// Candidate rectangles tried per image (half antipodal pairs, a quarter wall and rim pinches,
    /// a quarter random).
    #[arg(long, default_value_t = 20)]
    pub candidates: usize,
    /// The scenes' view the images are rendered from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// The output folder (Cornell layout); an existing one resumes.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The worker threads.
    #[command(flatten)]
    pub jobs: Jobs,
    /// Make only shard I of N (0-based) of the set into --out: the images whose position
    /// (id - 100) is I modulo N; `auto` takes it from the job engine. Join the shards' folders
    /// with `simgrasp merge --synth OUT DIR...` (see docs/scale-out.md).
    #[arg(long, value_name = "I/N|auto", value_parser = crate::runs::shard::ShardRequest::parse)]
    pub shard: Option<crate::runs::shard::ShardRequest>,
    /// Write the colour as rendered, without the camera model (blur, exposure, white balance and
    /// sensor noise; on by default, docs/render.md#sensor-models).
    #[arg(long)]
    pub no_rgb_sensor: bool,
    /// Write the depth as rendered, without the structured-light model (projector shadow, lost
    /// readings, noise, disparity steps; on by default).
    #[arg(long)]
    pub no_depth_sensor: bool,
    /// Keep every image in its library scene's own lights, surfaces and camera, and the sensor
    /// models at their nominal noise (domain randomisation is on by default: docs/synth.md#domain-randomisation).
    #[arg(long)]
    pub no_randomise: bool,
}

impl SynthFlags {
    /// What the set reads and writes, checked before any image ([`PathPlan`]): `--out` is
    /// filled with the set and may not hold an input.
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--scenes", self.scenes.as_deref())
            .reads("--objects", self.objects.as_deref())
            .reads("--gripper", self.gripper.as_deref())
            .fills("--out", Some(&self.out));
        plan
    }
}
