//! Labelling one draw: the seeds a draw derives, the randomised scene and sensor it is rendered
//! with, its candidate rectangles each tried in simulation, and the image files it writes.

use super::domain::{DrawnDomain, Randomisation, randomise_scene, randomise_sensor};
use super::randomise::randomised_scene;
use super::settings::*;
use crate::cornell::{format_rectangles, parse_rectangles, write_rectangles};
use crate::grasp::candidates::{CandidateConfig, CandidateKind, candidates};
use crate::grasp::{Grasp5, Projection, ProjectionConfig, project};
use crate::gripper::GripperModel;
use crate::perception::depth_tiff::write_depth_tiff;
use crate::perception::render::camera_json;
use crate::perception::sensor::SensorModel;
use crate::scene::LoadedScene;
use crate::sim::capture::render_world;
use crate::sim::{TargetRule, Trial};
use crate::util::error::Result;
use crate::util::fsutil::{create_dir_all, write_json, write_png};
use crate::util::rng::SplitMix64;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
pub(super) fn label_scene(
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

/// The files of one image, after its stem (`pcd0100r.png`, ...), as [`write_image`] writes them
/// (a rendered image always has its camera).
pub const IMAGE_FILES: [&str; 5] = ["r.png", "d.tiff", "cpos.txt", "cneg.txt", "camera.json"];

pub(super) fn write_image(out_dir: &Path, id: u32, image: &LabelledImage) -> Result<()> {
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
