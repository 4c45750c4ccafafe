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

use crate::grasp::candidates::CandidateKind;
use crate::grasp::{ProjectionConfig, RejectionKind};
use crate::gripper::GripperModel;
use crate::scene::LoadedScene;
use crate::sim::TargetRule;
use crate::util::error::{Error, Result};
use crate::util::fsutil::{create_dir_all, write_atomic, write_json};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use super::labelling::*;
use super::settings::*;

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

/// [`run_synth`] on tables drawn from the generated object library in `settings.dir`, for the
/// gripper `gripper_urdf` (`synth --objects`); `config` records the library's object names and
/// the settings.
pub fn run_synth_on_objects(
    settings: &SynthObjects,
    gripper_urdf: &Path,
    out_dir: &Path,
    config: &SynthConfig,
    projection: &ProjectionConfig,
    on_image: &(dyn Fn() + Sync),
) -> Result<SynthSummary> {
    let library = crate::runs::bench::ObjectLibrary::open(Path::new(&settings.dir), gripper_urdf)?;
    let gripper = GripperModel::load(&library.gripper_urdf)?;
    library.check_table_size(
        settings.scenario,
        settings.objects_per_scene,
        "objects-per-scene",
    )?;
    let config = SynthConfig {
        library: library
            .objects
            .iter()
            .map(|o| o.meta.name.clone())
            .collect(),
        objects: Some(settings.clone()),
        ..config.clone()
    };
    let source = SceneSource::Objects {
        library: &library,
        gripper: &gripper,
        settings,
    };
    run_synth_from(&source, out_dir, &config, projection, on_image)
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
        .ids()?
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
    let mine: std::collections::HashSet<u32> = config.ids()?.into_iter().collect();
    if config.candidates == 0 {
        return Err(Error::invalid("candidates", "must be at least 1"));
    }
    create_dir_all(out_dir)?;
    // The manifest's lock first: one run at a time writes a set.
    let manifest_path = out_dir.join("synth.jsonl");
    let manifest = crate::util::jsonl::Appender::open(&manifest_path)?;
    let settings_path = out_dir.join("synth.json");
    if settings_path.is_file() {
        check_same_set(&settings_path, config)?;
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

/// Refuses to extend the set whose settings are at `settings_path` with a run of `config` that
/// would not make the same images: other settings, another shard, other scene contents.
fn check_same_set(settings_path: &Path, config: &SynthConfig) -> Result<()> {
    let old = read_settings(settings_path)?;
    let same = old.seed == config.seed
        && old.candidates == config.candidates
        && old.library == config.library
        && old.view == config.view
        && old.objects == config.objects
        && old.sensor == config.sensor
        && old.randomisation == config.randomisation;
    if !same {
        return Err(Error::dataset(
            settings_path,
            "holds a set made with another seed, candidate count, view, scene library sensor model or domain randomisation (sets made before 2026-12-18 have none: resume them with --no-rgb-sensor --no-depth-sensor --no-randomise): choose another --out",
        ));
    }
    if old.shard != config.shard {
        let name = |s: Option<crate::runs::shard::Shard>| {
            s.map_or("the whole set".to_string(), |s| format!("shard {s}"))
        };
        return Err(Error::dataset(
            settings_path,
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
                settings_path,
                "holds a set made before synth.json recorded its scenes' content: it cannot be checked against today's scenes, so it is not extended; choose another --out",
            ));
        }
        Some(old_hash) if Some(old_hash) != config.content_hash.as_ref() => {
            return Err(Error::dataset(
                settings_path,
                format!(
                    "holds a set made from other scene, mesh, gripper or projection settings (content hash {old_hash}, this run has {}): its labels would not match; choose another --out",
                    config.content_hash.as_deref().unwrap_or("-")
                ),
            ));
        }
        Some(_) => {}
    }
    Ok(())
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
