//! `simgrasp synth`: physics-labelled images in the Cornell layout.
//!
//! For image id `100 + i` (i = 0..N): a randomised scene (see [`super::randomise`]) from the
//! image's seed, settled and rendered from its camera; candidate rectangles from the depth (see
//! [`super::candidates`]); each projected to a 7-D pose and tried in physics (a fresh copy of the
//! settled scene each, the rectangle as its label file will give it back). Lifted = positive, anything else = negative; a candidate that cannot be
//! projected is not tried and not written (counted). An image where no candidate lifted is drawn
//! again with the next seed (up to 20 times, counted), so every image written has a positive.
//!
//! Written, in folders of 100 (`01` holds ids 100-199): `pcdNNNNr.png`, `pcdNNNNd.tiff`
//! (camera-frame Z, metres, NaN = no reading), `pcdNNNNcpos.txt`, `pcdNNNNcneg.txt` (candidate
//! order: antipodal first), `pcdNNNNcamera.json`; at the top, `synth.json` (the settings),
//! `synth.jsonl` (one line per finished image: its seed, scene and counts; what resuming reads) and
//! `z.txt` (`image_id object_id scene`: one object id per library scene, so object-wise folds keep
//! a scene's images together). Images are made in parallel; each depends only on its id and the
//! seed, so the set is the same for any thread count, and a killed run resumes where it stopped.

use super::domain::{DrawnDomain, Randomisation, randomise_scene, randomise_sensor};
use super::randomise::randomised_scene;
use crate::cornell::{format_rectangles, parse_rectangles, write_rectangles};
use crate::grasp::candidates::{CandidateConfig, CandidateKind, candidates};
use crate::grasp::{Grasp5, Projection, ProjectionConfig, RejectionKind, project};
use crate::gripper::GripperModel;
use crate::perception::depth_tiff::write_depth_tiff;
use crate::perception::render::camera_json;
use crate::perception::rgbd::Rgbd;
use crate::perception::sensor::SensorModel;
use crate::scene::{LoadedScene, View};
use crate::sim::capture::render_world;
use crate::sim::{TargetRule, Trial};
use crate::util::error::{Error, Result};
use crate::util::fsutil::{create_dir_all, write_atomic, write_json, write_png};
use crate::util::rng::SplitMix64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Draws per image before giving up on it.
pub const MAX_DRAWS: usize = 20;
/// The first image id (Cornell's numbering starts at pcd0100).
pub const FIRST_ID: u32 = 100;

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
    /// The ids this folder holds when complete, in order.
    pub fn ids(&self) -> Vec<u32> {
        let shard = self.shard.unwrap_or(crate::runs::shard::Shard::WHOLE);
        (0..self.images)
            .filter(|&p| shard.holds(p))
            .map(|p| FIRST_ID + p as u32)
            .collect()
    }
}

fn tilted() -> View {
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
    fn add(&mut self, other: KindCount) {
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

/// The seed of draw `draw` of image `id`.
pub fn draw_seed(seed: u64, id: u32, draw: usize) -> u64 {
    crate::util::rng::derive_seed(seed, &[0, u64::from(id), draw as u64 + 1])
}

/// The seed of the sensor models' noise on the image of the draw with `draw_seed`.
pub fn sensor_seed(draw_seed: u64) -> u64 {
    crate::util::rng::derive_seed(draw_seed, &[crate::util::rng::tags::SENSOR])
}

/// The seed of the domain randomisation of the draw with `draw_seed`.
pub fn domain_seed(draw_seed: u64) -> u64 {
    crate::util::rng::derive_seed(draw_seed, &[crate::util::rng::tags::DOMAIN])
}

/// A scene in its drawn domain: what an image is rendered from and through.
#[derive(Debug, Clone)]
pub struct DomainScene {
    /// The scene in the drawn lights, surfaces and camera.
    pub scene: LoadedScene,
    /// The sensor model at the drawn noise levels.
    pub sensor: SensorModel,
    /// What was drawn (`None` without a randomisation).
    pub domain: Option<DrawnDomain>,
}

/// `scene` in the lights, surfaces and camera the draw's domain randomisation gives it, and
/// `sensor` at its noise levels, with what was drawn; both unchanged without a randomisation.
pub fn randomised_domain(
    scene: LoadedScene,
    sensor: &SensorModel,
    randomisation: Option<&Randomisation>,
    draw_seed: u64,
) -> Result<DomainScene> {
    let Some(r) = randomisation else {
        return Ok(DomainScene {
            scene,
            sensor: *sensor,
            domain: None,
        });
    };
    let seed = domain_seed(draw_seed);
    let (scene, mut drawn) = randomise_scene(&scene, r, seed)?;
    drawn.sensor = randomise_sensor(sensor, r, seed);
    Ok(DomainScene {
        scene,
        sensor: drawn.sensor,
        domain: Some(drawn),
    })
}

/// How a draw is labelled: candidates per image, the projection they go through, and the sensor
/// model and domain randomisation its image is made with.
#[derive(Debug, Clone, Copy)]
pub struct Labelling<'a> {
    /// Candidate rectangles drawn from each image.
    pub candidate_count: usize,
    /// The 5-D to 7-D projection.
    pub projection: &'a ProjectionConfig,
    /// The sensor model before the randomisation's noise levels.
    pub sensor: &'a SensorModel,
    /// The domain randomisation, or `None` for the scene as written.
    pub randomisation: Option<&'a Randomisation>,
}

/// The randomised scene of a draw: the scene an image's labels were tried in (its objects varied,
/// then its domain when the set randomises one).
pub fn image_scene(
    library: &[LoadedScene],
    draw_seed: u64,
    randomisation: Option<&Randomisation>,
) -> Result<(usize, LoadedScene)> {
    let (index, drawn) = image_domain(library, draw_seed, &SensorModel::default(), randomisation)?;
    Ok((index, drawn.scene))
}

/// [`image_scene`] with the sensor model its image passed through (`sensor`, a set's
/// [`SynthConfig::sensor`], at the draw's noise levels): apply it with [`sensor_seed`] to a
/// render of the scene to get the image as written, the one its labels were drawn from and
/// projected with.
pub fn image_domain(
    library: &[LoadedScene],
    draw_seed: u64,
    sensor: &SensorModel,
    randomisation: Option<&Randomisation>,
) -> Result<(usize, DomainScene)> {
    let (index, scene) = randomised_scene(library, draw_seed)?;
    Ok((
        index,
        randomised_domain(scene, sensor, randomisation, draw_seed)?,
    ))
}

/// Renders and labels one draw: every candidate is projected and, when it projects, tried in
/// physics; lifted = positive, anything else (a rejection included) = negative.
pub fn label_draw(
    library: &[LoadedScene],
    grippers: &[GripperModel],
    draw_seed: u64,
    labelling: &Labelling<'_>,
) -> Result<LabelledImage> {
    let (scene_index, scene) = randomised_scene(library, draw_seed)?;
    let gripper = &grippers[scene_index];
    label_scene(
        randomised_domain(scene, labelling.sensor, labelling.randomisation, draw_seed)?,
        scene_index,
        gripper,
        TargetRule::First,
        draw_seed,
        labelling,
    )
}

/// Renders and labels one settled-to-be scene (see [`label_draw`]) with its sensor model and
/// domain draw ([`randomised_domain`]), its trials about the objects `target` says. The rendering
/// passes through the sensor model (seeded from the draw's seed) before the candidates are drawn
/// from it and projected with its depth, as a camera's image would be.
fn label_scene(
    drawn: DomainScene,
    scene_index: usize,
    gripper: &GripperModel,
    target: TargetRule,
    draw_seed: u64,
    labelling: &Labelling<'_>,
) -> Result<LabelledImage> {
    let DomainScene {
        scene,
        sensor,
        domain,
    } = drawn;
    let (candidate_count, projection) = (labelling.candidate_count, labelling.projection);
    let geometry = gripper.geometry();
    let trial = Trial::new(&scene, gripper).with_target(target);
    let mut rgbd = render_world(&scene, trial.settled()?)?;
    if sensor.is_active() {
        rgbd = sensor.apply(&rgbd, sensor_seed(draw_seed))?;
    }
    let mut rng = SplitMix64::new(draw_seed ^ crate::util::rng::tags::SYNTH_CANDIDATES);
    let config = CandidateConfig {
        pad_width_m: geometry.pad_width_m(),
        ..CandidateConfig::default()
    };
    let mut positives = Vec::new();
    let mut negatives = Vec::new();
    let mut unprojected = 0;
    let mut rejected = 0;
    let mut rejections = BTreeMap::new();
    let mut by_kind: BTreeMap<CandidateKind, KindCount> = BTreeMap::new();
    let table_top = scene.scene.table.height_m;
    for candidate in candidates(&rgbd, table_top, candidate_count, &config, &mut rng) {
        // Tried as it will read back from the label file (3 decimals), so a re-try of the file's
        // rectangle is the same trial bit for bit.
        let Some(rect) = as_written(&candidate.rect) else {
            unprojected += 1;
            continue;
        };
        let count = by_kind.entry(candidate.kind).or_default();
        count.tried += 1;
        let lifted = match project(&rect, &rgbd, &geometry, projection)? {
            Projection::Grasp(g) => trial.run(&g.pose, None)?.success,
            Projection::Rejected(r) => {
                rejected += 1;
                *rejections.entry(r.kind).or_insert(0) += 1;
                false
            }
        };
        if lifted {
            count.lifted += 1;
            positives.push(rect);
        } else {
            negatives.push(rect);
        }
    }
    Ok(LabelledImage {
        rgbd,
        positives,
        negatives,
        unprojected,
        rejected,
        rejections,
        by_kind,
        scene_index,
        scene,
        domain,
    })
}

/// A rectangle as the label file gives it back.
pub fn as_written(rect: &Grasp5) -> Option<Grasp5> {
    parse_rectangles(&format_rectangles(&[*rect]), Path::new("candidate"))
        .ok()
        .and_then(|f| f.rectangles.first().copied())
}

/// The file stem and folder of an id.
pub fn image_location(out_dir: &Path, id: u32) -> (PathBuf, String) {
    (
        out_dir.join(format!("{:02}", id / 100)),
        format!("pcd{id:04}"),
    )
}

fn write_image(out_dir: &Path, id: u32, image: &LabelledImage) -> Result<()> {
    let (dir, name) = image_location(out_dir, id);
    create_dir_all(&dir)?;
    write_png(&dir.join(format!("{name}r.png")), &image.rgbd.rgb)?;
    write_depth_tiff(&dir.join(format!("{name}d.tiff")), &image.rgbd.depth)?;
    write_rectangles(&dir.join(format!("{name}cpos.txt")), &image.positives)?;
    write_rectangles(&dir.join(format!("{name}cneg.txt")), &image.negatives)?;
    if let Some(camera) = camera_json(&image.rgbd, image.scene.clip()) {
        write_json(&dir.join(format!("{name}camera.json")), &camera)?;
    }
    Ok(())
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

/// What a run did.
#[derive(Debug, Clone, Serialize)]
pub struct SynthSummary {
    /// Images in the set now.
    pub images: usize,
    /// Images made by this run.
    pub made: usize,
    /// Draws discarded (no candidate lifted), over the whole set.
    pub redrawn: usize,
    /// Candidates tried per image, mean over the set.
    pub tried_per_image: f64,
    /// Fraction of tried candidates that lifted.
    pub positive_fraction: f64,
    /// Of the tried candidates, the share the projection rejected.
    pub rejected_fraction: f64,
    /// Tried and lifted by candidate kind, over the whole set.
    pub by_kind: BTreeMap<CandidateKind, KindCount>,
    /// The projection's rejections by reason, over the whole set.
    pub rejections: BTreeMap<RejectionKind, usize>,
    /// Images by library scene, over the whole set, and how many of their candidates lifted.
    pub by_scene: BTreeMap<String, (usize, KindCount)>,
    /// Wall time of this run, s (written as `seconds` before 2026-12-15).
    pub wall_s: f64,
    /// Images per minute in this run.
    pub images_per_minute: f64,
}

impl SynthSummary {
    /// The console text: the set, the speed, the lift and rejection rates, and the lift rate by
    /// candidate kind and by scene.
    pub fn text(&self, out_dir: &Path) -> String {
        use std::fmt::Write as _;
        let mut t = format!(
            "{} images in {} ({} made now in {:.1} s: {:.1} images/min); {:.1} candidates tried per image, {:.1}% lifted ({:.1}% rejected by the projection, counted as failed); {} draws redrawn for want of a positive\n",
            self.images,
            out_dir.display(),
            self.made,
            self.wall_s,
            self.images_per_minute,
            self.tried_per_image,
            100.0 * self.positive_fraction,
            100.0 * self.rejected_fraction,
            self.redrawn
        );
        if !self.rejections.is_empty() {
            let reasons: Vec<String> = self
                .rejections
                .iter()
                .map(|(k, n)| format!("{} {n}", k.as_str()))
                .collect();
            let _ = writeln!(t, "  rejected by the projection: {}", reasons.join(", "));
        }
        for (kind, count) in &self.by_kind {
            let _ = writeln!(
                t,
                "  {:<10} {:>6} tried, {:>6} lifted ({:.1}%)",
                kind.as_str(),
                count.tried,
                count.lifted,
                100.0 * count.rate().unwrap_or(0.0)
            );
        }
        for (scene, (images, count)) in &self.by_scene {
            let _ = writeln!(
                t,
                "  {scene:<14} {images:>5} images, {:>5} positives of {:>6} candidates ({:.1}%)",
                count.lifted,
                count.tried,
                100.0 * count.rate().unwrap_or(0.0)
            );
        }
        t
    }
}

/// Makes (or completes) a synth set in `out_dir`; `on_image` is called as each image is written.
pub fn run_synth(
    library: &[LoadedScene],
    grippers: &[GripperModel],
    out_dir: &Path,
    config: &SynthConfig,
    projection: &ProjectionConfig,
    on_image: &(dyn Fn() + Sync),
) -> Result<SynthSummary> {
    let source = SceneSource::Library {
        scenes: library,
        grippers,
    };
    run_synth_from(&source, out_dir, config, projection, on_image)
}

/// [`run_synth`] from any [`SceneSource`].
pub fn run_synth_from(
    source: &SceneSource,
    out_dir: &Path,
    config: &SynthConfig,
    projection: &ProjectionConfig,
    on_image: &(dyn Fn() + Sync),
) -> Result<SynthSummary> {
    let viewed: Vec<LoadedScene>;
    let source = match source {
        SceneSource::Library { scenes, grippers } => {
            viewed = scenes
                .iter()
                .map(|s| s.with_view(config.view))
                .collect::<Result<_>>()?;
            SceneSource::Library {
                scenes: &viewed,
                grippers,
            }
        }
        objects => *objects,
    };
    let source = &source;
    let hash = match source {
        SceneSource::Library { scenes, .. } => content_hash(scenes, projection)?,
        SceneSource::Objects { library, .. } => {
            let mut text = serde_json::to_string(projection)
                .map_err(|e| Error::serialise("the projection settings", e))?;
            text.push_str(&library.content_hash);
            text.push_str(&crate::gripper::content_hash(&library.gripper_urdf)?);
            format!("{:016x}", crate::util::rng::fnv1a(text.into_bytes()))
        }
    };
    let config = &SynthConfig {
        content_hash: Some(hash),
        ..config.clone()
    };
    let (done, manifest) = accept_run(out_dir, config)?;
    let have: std::collections::HashSet<u32> = done.iter().map(|r| r.id).collect();
    let todo: Vec<u32> = config
        .ids()
        .into_iter()
        .filter(|id| !have.contains(id))
        .collect();
    let start = Instant::now();
    let made: Vec<SynthRecord> = todo
        .par_iter()
        .map(|&id| {
            let record = make_image(source, out_dir, config, projection, id)?;
            manifest.append(&record)?;
            on_image();
            Ok(record)
        })
        .collect::<Result<_>>()?;
    let seconds = start.elapsed().as_secs_f64();
    let mut all: BTreeMap<u32, SynthRecord> = done.into_iter().map(|r| (r.id, r)).collect();
    for r in &made {
        all.insert(r.id, r.clone());
    }
    // Appended as images finished (in no fixed order); a finished set keeps them by id, so the
    // folder is the same bytes for any thread count, shard layout or interruption.
    let records: Vec<&SynthRecord> = all.values().collect();
    write_atomic(
        &out_dir.join("synth.jsonl"),
        &crate::util::jsonl::lines(&records)?,
    )?;
    manifest.finish()?;
    write_index(out_dir, &all)?;
    Ok(summarise(&all, made.len(), seconds))
}

/// Writes `z.txt`, the object id of each image of `all`.
pub(super) fn write_index(out_dir: &Path, all: &BTreeMap<u32, SynthRecord>) -> Result<()> {
    let z: String = all
        .values()
        .map(|r| format!("{} {} {}\n", r.id, r.object_id, r.scene))
        .collect();
    write_atomic(&out_dir.join("z.txt"), z.as_bytes())
}

/// The fingerprint of [`SynthConfig::content_hash`].
fn content_hash(library: &[LoadedScene], projection: &ProjectionConfig) -> Result<String> {
    let mut text = serde_json::to_string(projection)
        .map_err(|e| Error::serialise("the projection settings", e))?;
    for scene in library {
        text.push_str(&scene.content_hash()?);
        text.push_str(&crate::gripper::content_hash(&scene.gripper_urdf)?);
    }
    Ok(format!(
        "{:016x}",
        crate::util::rng::fnv1a(text.into_bytes())
    ))
}

/// Checks the settings and an existing set in `out_dir` against them (another seed, candidate
/// count, view or library, or images beyond `--images`, are refused), then records the settings;
/// the images already made.
fn accept_run(
    out_dir: &Path,
    config: &SynthConfig,
) -> Result<(Vec<SynthRecord>, crate::util::jsonl::Appender)> {
    if config.images == 0 || config.images > (10_000 - FIRST_ID) as usize {
        return Err(Error::invalid(
            "images",
            format!(
                "must be 1 to {} (4-digit Cornell ids from pcd0100)",
                10_000 - FIRST_ID
            ),
        ));
    }
    if config.candidates == 0 {
        return Err(Error::invalid("candidates", "must be at least 1"));
    }
    create_dir_all(out_dir)?;
    // The manifest's lock first: one run at a time writes a set.
    let manifest_path = out_dir.join("synth.jsonl");
    let manifest = crate::util::jsonl::Appender::open(&manifest_path)?;
    let settings_path = out_dir.join("synth.json");
    if settings_path.is_file() {
        let old = read_settings(&settings_path)?;
        let same = old.seed == config.seed
            && old.candidates == config.candidates
            && old.library == config.library
            && old.view == config.view
            && old.objects == config.objects
            && old.sensor == config.sensor
            && old.randomisation == config.randomisation;
        if !same {
            return Err(Error::dataset(
                &settings_path,
                "holds a set made with another seed, candidate count, view, scene library sensor model or domain randomisation (sets made before 2026-12-18 have none: resume them with --no-rgb-sensor --no-depth-sensor --no-randomise): choose another --out",
            ));
        }
        if old.shard != config.shard {
            let name = |s: Option<crate::runs::shard::Shard>| {
                s.map_or("the whole set".to_string(), |s| format!("shard {s}"))
            };
            return Err(Error::dataset(
                &settings_path,
                format!(
                    "holds {} and this run is {}: give the same --shard, or another --out",
                    name(old.shard),
                    name(config.shard)
                ),
            ));
        }
        match &old.content_hash {
            None => {
                return Err(Error::dataset(
                    &settings_path,
                    "holds a set made before synth.json recorded its scenes' content: it cannot be checked against today's scenes, so it is not extended; choose another --out",
                ));
            }
            Some(old_hash) if Some(old_hash) != config.content_hash.as_ref() => {
                return Err(Error::dataset(
                    &settings_path,
                    format!(
                        "holds a set made from other scene, mesh, gripper or projection settings (content hash {old_hash}, this run has {}): its labels would not match; choose another --out",
                        config.content_hash.as_deref().unwrap_or("-")
                    ),
                ));
            }
            Some(_) => {}
        }
    }
    let done = read_manifest(&manifest_path)?;
    let last = FIRST_ID + config.images as u32;
    if let Some(r) = done.iter().find(|r| r.id >= last) {
        return Err(Error::dataset(
            &manifest_path,
            format!(
                "already holds pcd{:04}, beyond --images {}",
                r.id, config.images
            ),
        ));
    }
    let mine: std::collections::HashSet<u32> = config.ids().into_iter().collect();
    if let Some(r) = done.iter().find(|r| !mine.contains(&r.id)) {
        return Err(Error::dataset(
            &manifest_path,
            format!(
                "holds pcd{:04}, which is not one of this shard's images",
                r.id
            ),
        ));
    }
    // Written only once the run is accepted: a refused run leaves the set as it was.
    write_json(&settings_path, config)?;
    Ok((done, manifest))
}

/// Draws image `id` until a draw has a positive (at most [`MAX_DRAWS`]), writes it, and returns
/// its record.
fn make_image(
    source: &SceneSource,
    out_dir: &Path,
    config: &SynthConfig,
    projection: &ProjectionConfig,
    id: u32,
) -> Result<SynthRecord> {
    let labelling = Labelling {
        candidate_count: config.candidates,
        projection,
        sensor: &config.sensor,
        randomisation: config.randomisation.as_ref(),
    };
    for draw in 0..MAX_DRAWS {
        let seed = draw_seed(config.seed, id, draw);
        let (image, scene_name, gripper_name) = match source {
            SceneSource::Library { scenes, grippers } => {
                let image = label_draw(scenes, grippers, seed, &labelling)?;
                let name = scenes[image.scene_index].scene.name.clone();
                let gripper = grippers[image.scene_index].name.clone();
                (image, name, gripper)
            }
            SceneSource::Objects {
                library,
                gripper,
                settings,
            } => {
                let (object_id, name, scene) = objects_scene(library, settings, config.view, seed)?;
                let image = label_scene(
                    randomised_domain(scene, &config.sensor, config.randomisation.as_ref(), seed)?,
                    object_id,
                    gripper,
                    TargetRule::Grasped,
                    seed,
                    &labelling,
                )?;
                (image, name, gripper.name.clone())
            }
        };
        if image.positives.is_empty() {
            continue;
        }
        write_image(out_dir, id, &image)?;
        return Ok(SynthRecord {
            id,
            seed,
            scene: scene_name,
            object_id: image.scene_index,
            redrawn: draw,
            tried: image.positives.len() + image.negatives.len(),
            rejected: image.rejected,
            rejections: image.rejections,
            unprojected: image.unprojected,
            by_kind: image.by_kind,
            positives: image.positives.len(),
            negatives: image.negatives.len(),
            domain: image.domain,
            gripper: Some(gripper_name),
        });
    }
    Err(Error::dataset(
        out_dir,
        format!(
            "pcd{id:04}: no candidate lifted an object in {MAX_DRAWS} randomised scenes: the scene library may hold no graspable scene"
        ),
    ))
}

/// The summary of a set's records; `made` of them in `seconds` by this run.
fn summarise(all: &BTreeMap<u32, SynthRecord>, made: usize, seconds: f64) -> SynthSummary {
    let tried: usize = all.values().map(|r| r.tried).sum();
    let positives: usize = all.values().map(|r| r.positives).sum();
    let rejected: usize = all.values().map(|r| r.rejected).sum();
    let mut by_kind: BTreeMap<CandidateKind, KindCount> = BTreeMap::new();
    let mut by_scene: BTreeMap<String, (usize, KindCount)> = BTreeMap::new();
    let mut rejections: BTreeMap<RejectionKind, usize> = BTreeMap::new();
    for r in all.values() {
        for (k, n) in &r.rejections {
            *rejections.entry(*k).or_insert(0) += n;
        }
        let scene = by_scene.entry(r.scene.clone()).or_default();
        scene.0 += 1;
        scene.1.add(KindCount {
            tried: r.tried,
            lifted: r.positives,
        });
        for (k, c) in &r.by_kind {
            by_kind.entry(*k).or_default().add(*c);
        }
    }
    SynthSummary {
        images: all.len(),
        made,
        redrawn: all.values().map(|r| r.redrawn).sum(),
        tried_per_image: tried as f64 / all.len().max(1) as f64,
        positive_fraction: positives as f64 / tried.max(1) as f64,
        rejected_fraction: rejected as f64 / tried.max(1) as f64,
        by_kind,
        rejections,
        by_scene,
        wall_s: seconds,
        images_per_minute: if seconds > 0.0 {
            made as f64 * 60.0 / seconds
        } else {
            0.0
        },
    }
}
