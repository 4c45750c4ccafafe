//! What a synth run is asked for and what it writes per image: its settings (objects, draws,
//! candidates, views), the per-kind counts, the manifest's records, and reading both back.

use super::domain::{DrawnDomain, Randomisation};
use crate::grasp::candidates::CandidateKind;
use crate::grasp::{Grasp5, RejectionKind};
use crate::gripper::GripperModel;
use crate::perception::rgbd::Rgbd;
use crate::perception::sensor::SensorModel;
use crate::scene::{LoadedScene, View};
use crate::util::error::{Error, Result};
use crate::util::rng::SplitMix64;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Draws per image before giving up on it.
pub const MAX_DRAWS: usize = 20;

/// The first image id (Cornell's numbering starts at pcd0100).
pub const FIRST_ID: u32 = 100;

/// The most images a set holds: ids pcd0100 to pcd9999.
pub const MAX_IMAGES: usize = (10_000 - FIRST_ID) as usize;

/// Settings of a synth run (`synth.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthConfig {
    /// Images to write.
    pub images: usize,
    /// Candidates tried per image.
    pub candidates: usize,
    /// The seed.
    pub seed: u64,
    /// The library's scene names, in order.
    pub library: Vec<String>,
    /// The view the images are rendered from (sets made before views existed: the scenes' only
    /// camera, today's `tilted`).
    #[serde(default = "tilted")]
    pub view: View,
    /// A fingerprint of what labels depend on besides the fields above: each library scene's and
    /// gripper's content hash and the projection settings (FNV-1a, hex). `run_synth` fills it in
    /// (what a caller sets is ignored); absent in sets made before 2026-12-17, which are refused
    /// by name rather than extended with labels that might not match.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub content_hash: Option<String>,
    /// This folder's shard of the set (absent for the whole set): the images whose position
    /// (id - 100) is the shard's index modulo its count. `simgrasp merge --synth` joins the
    /// shards' folders into the set an unsharded run writes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<crate::runs::shard::Shard>,
    /// Scenes drawn from a generated object library instead of a scene library (`synth
    /// --objects`); `library` then lists the library's objects.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objects: Option<SynthObjects>,
    /// The sensor models the rendered images pass through before candidates are drawn from them
    /// and labelled (absent in sets made before 2026-12-18: none).
    #[serde(default)]
    pub sensor: SensorModel,
    /// The domain randomisation of lights, surfaces, camera and sensor noise
    /// ([`super::domain`]; absent in sets made before 2026-12-18 and with `--no-randomise`:
    /// none, every image in the library scene's own lights, surfaces and camera).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomisation: Option<Randomisation>,
}

/// How `synth --objects` draws its scenes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthObjects {
    /// The library's folder, as given.
    pub dir: String,
    /// How the objects are put on the table (as `simgrasp bench` does).
    pub scenario: crate::runs::bench::Scenario,
    /// Objects per packed or pile scene.
    pub objects_per_scene: usize,
}

/// Where a synth run's scenes come from.
#[derive(Clone, Copy)]
pub enum SceneSource<'a> {
    /// A scene library, each scene randomised ([`image_scene`]); trials about each scene's first
    /// object.
    Library {
        /// The scenes.
        scenes: &'a [LoadedScene],
        /// Their grippers.
        grippers: &'a [GripperModel],
    },
    /// A generated object library: each draw a fresh table state of a scenario ([`objects_scene`]);
    /// a candidate is positive when exactly one object is lifted and held.
    Objects {
        /// The library.
        library: &'a crate::runs::bench::ObjectLibrary,
        /// The gripper.
        gripper: &'a GripperModel,
        /// The scenario and scene size.
        settings: &'a SynthObjects,
    },
}

/// The table state of a draw from an object library: the library objects (isolated: one; packed
/// and pile: `objects_per_scene` distinct ones) drawn from the seed, put on the table as the
/// scenario does and settled; the first object's index is the image's object id.
pub fn objects_scene(
    library: &crate::runs::bench::ObjectLibrary,
    settings: &SynthObjects,
    view: View,
    draw_seed: u64,
) -> Result<(usize, String, LoadedScene)> {
    use crate::runs::bench::Scenario;
    let mut rng = SplitMix64::new(draw_seed);
    let count = library.objects.len();
    let members: Vec<usize> = if settings.scenario == Scenario::Isolated {
        vec![rng.below(count as u64) as usize]
    } else {
        let mut all: Vec<usize> = (0..count).collect();
        rng.shuffle(&mut all);
        all.truncate(settings.objects_per_scene.max(1));
        all
    };
    let name = format!("synth_{}", settings.scenario.as_str());
    let template = library.scene(
        &name,
        &members,
        &vec![nalgebra::Isometry3::identity(); members.len()],
        view,
    )?;
    let (scene, _) =
        crate::runs::bench::table_state(library, &template, settings.scenario, &members, &mut rng)?;
    let names: Vec<&str> = members
        .iter()
        .map(|&m| library.objects[m].meta.name.as_str())
        .collect();
    Ok((members[0], names.join("+"), scene))
}

impl SynthConfig {
    /// `images` images of `candidates` candidates each from `seed` over the scenes `library`
    /// names, the rest as `simgrasp synth` has it unless told otherwise: the top view, the
    /// Kinect v1 sensor models, randomised, the whole set (no shard), scenes from a library.
    pub fn new(images: usize, candidates: usize, seed: u64, library: Vec<String>) -> Self {
        Self {
            images,
            candidates,
            seed,
            library,
            view: View::Top,
            content_hash: None,
            shard: None,
            objects: None,
            sensor: SensorModel::kinect_v1(),
            randomisation: Some(Randomisation::default()),
        }
    }

    /// The ids this folder holds when complete, in order. `images` of 0, or more than the 4-digit
    /// Cornell ids hold ([`MAX_IMAGES`]), is refused before anything is allocated.
    pub fn ids(&self) -> Result<Vec<u32>> {
        if self.images == 0 || self.images > MAX_IMAGES {
            return Err(Error::invalid(
                "--images",
                format!(
                    "{} images asked for; a set holds 1 to {MAX_IMAGES} (4-digit Cornell ids from pcd{FIRST_ID:04})",
                    self.images
                ),
            ));
        }
        let shard = self.shard.unwrap_or(crate::runs::shard::Shard::WHOLE);
        Ok((0..self.images)
            .filter(|&p| shard.holds(p))
            .map(|p| FIRST_ID + p as u32)
            .collect())
    }
}

pub(super) fn tilted() -> View {
    View::Tilted
}

/// How many candidates of one kind were tried and how many lifted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct KindCount {
    /// Tried (rejected by the projection included: they count as failed).
    pub tried: usize,
    /// Lifted the object.
    pub lifted: usize,
}

impl KindCount {
    pub(super) fn add(&mut self, other: KindCount) {
        self.tried += other.tried;
        self.lifted += other.lifted;
    }

    /// lifted / tried (`None` when none was tried).
    pub fn rate(&self) -> Option<f64> {
        (self.tried > 0).then(|| self.lifted as f64 / self.tried as f64)
    }
}

/// One finished image (a line of `synth.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthRecord {
    /// Its id (`pcdNNNN`).
    pub id: u32,
    /// The seed of the draw that was kept (rebuild its scene with [`image_scene`]).
    pub seed: u64,
    /// The library scene it came from.
    pub scene: String,
    /// Its object id (the scene's index in the library).
    pub object_id: usize,
    /// Draws discarded because no candidate lifted.
    pub redrawn: usize,
    /// Candidates tried: run in physics, or rejected by the projection (a failed attempt,
    /// written as a negative).
    pub tried: usize,
    /// Of those, rejected by the projection.
    #[serde(default)]
    pub rejected: usize,
    /// The rejections by reason.
    #[serde(default)]
    pub rejections: BTreeMap<RejectionKind, usize>,
    /// Candidates whose rectangle could not be written and read back (not tried, not written).
    pub unprojected: usize,
    /// Tried and lifted, by candidate kind.
    #[serde(default)]
    pub by_kind: BTreeMap<CandidateKind, KindCount>,
    /// Positive rectangles written.
    pub positives: usize,
    /// Negative rectangles written.
    pub negatives: usize,
    /// What the domain randomisation drew for it (absent without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<DrawnDomain>,
    /// The gripper's URDF robot name (absent in records written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<String>,
}

/// A labelled image.
pub struct LabelledImage {
    /// What the camera saw.
    pub rgbd: Rgbd,
    /// Rectangles that lifted the object.
    pub positives: Vec<Grasp5>,
    /// Rectangles that did not.
    pub negatives: Vec<Grasp5>,
    /// Candidates whose rectangle could not be written and read back.
    pub unprojected: usize,
    /// Of the negatives, those the projection rejected.
    pub rejected: usize,
    /// The rejections by reason.
    pub rejections: BTreeMap<RejectionKind, usize>,
    /// Tried and lifted, by candidate kind.
    pub by_kind: BTreeMap<CandidateKind, KindCount>,
    /// The library scene's index.
    pub scene_index: usize,
    /// The randomised scene.
    pub scene: LoadedScene,
    /// What the domain randomisation drew (none without one).
    pub domain: Option<DrawnDomain>,
}

/// Reads a set's `synth.json`.
pub fn read_settings(path: &Path) -> Result<SynthConfig> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::dataset(path, format!("not synth settings: {e}")))
}

/// Reads `synth.jsonl` (see [`crate::util::jsonl`]: missing = empty, a torn last line cut so its image
/// is made again).
pub fn read_manifest(path: &Path) -> Result<Vec<SynthRecord>> {
    crate::util::jsonl::read(path, "a synth record")
}
