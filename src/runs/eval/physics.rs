//! The two scores side by side on a synth set: each scored image's top prediction is tried in the
//! physics scene the image was rendered from (rebuilt from its seed in `synth.jsonl`; rendering
//! and physics are deterministic, so it is the very scene the predictor saw), next to its
//! rectangle-metric hit; the 2 x 2 table says how often the two scores agree.

use super::report::Report;
use crate::grasp::outcome::OutcomeKind;
use crate::grasp::{Projection, ProjectionConfig, project};
use crate::gripper::GripperModel;
use crate::runs::synth::{image_domain, read_manifest, read_settings, sensor_seed};
use crate::scene::LoadedScene;
use crate::sim::Trial;
use crate::sim::capture::render_world;
use crate::util::error::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// One image's two scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysicalScore {
    /// The image's file stem.
    pub id: String,
    /// Its fold.
    pub fold: usize,
    /// The rectangle-metric hit of the top prediction.
    pub hit: bool,
    /// What the top prediction did in physics (`no_grasp`: no prediction or no depth under it;
    /// `unreachable` or `jaws_blocked`: rejected by the projection).
    pub outcome: OutcomeKind,
    /// `outcome == success`.
    pub lifted: bool,
}

/// How often the two scores agree, over the images tried.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Agreement {
    /// Metric hit, lifted.
    pub hit_lifted: usize,
    /// Metric hit, not lifted (dropped, slipped, collided, ...).
    pub hit_not_lifted: usize,
    /// Metric miss, lifted.
    pub miss_lifted: usize,
    /// Metric miss, not lifted.
    pub miss_not_lifted: usize,
}

impl Agreement {
    /// Counts over `scores`.
    pub fn of(scores: &[PhysicalScore]) -> Self {
        let mut a = Self::default();
        for s in scores {
            match (s.hit, s.lifted) {
                (true, true) => a.hit_lifted += 1,
                (true, false) => a.hit_not_lifted += 1,
                (false, true) => a.miss_lifted += 1,
                (false, false) => a.miss_not_lifted += 1,
            }
        }
        a
    }

    /// Images counted.
    pub fn total(&self) -> usize {
        self.hit_lifted + self.hit_not_lifted + self.miss_lifted + self.miss_not_lifted
    }

    /// The fraction of images where the two scores agree.
    pub fn agreement(&self) -> Option<f64> {
        let n = self.total();
        (n > 0).then(|| (self.hit_lifted + self.miss_not_lifted) as f64 / n as f64)
    }

    /// The table as Markdown.
    pub fn markdown(&self) -> String {
        let pct = |k: usize| {
            let n = self.total().max(1);
            format!("{k} ({:.1}%)", 100.0 * k as f64 / n as f64)
        };
        let mut t = String::new();
        let _ = writeln!(t, "| rectangle metric | lifted | not lifted |");
        let _ = writeln!(t, "|---|---|---|");
        let _ = writeln!(
            t,
            "| hit | {} | {} |",
            pct(self.hit_lifted),
            pct(self.hit_not_lifted)
        );
        let _ = writeln!(
            t,
            "| miss | {} | {} |",
            pct(self.miss_lifted),
            pct(self.miss_not_lifted)
        );
        t
    }
}

/// The physics half of a synth-set evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysicsReport {
    /// Images tried.
    pub images: Vec<PhysicalScore>,
    /// The 2 x 2 table.
    pub agreement: Agreement,
    /// Fraction of tried images whose top prediction lifted the object.
    pub lift_rate: Option<f64>,
    /// Lift rate per library scene, sorted by scene name: (scene, images, lifted).
    pub by_scene: Vec<(String, usize, usize)>,
}

impl PhysicsReport {
    /// The console text: how many images lifted, how often the scores agree, the 2 x 2 table and
    /// the lift count by scene.
    pub fn text(&self) -> String {
        let pct = |v: Option<f64>| v.map_or_else(|| "-".into(), |v| format!("{:.1}%", 100.0 * v));
        let mut t = format!(
            "physics: top prediction lifted the object in {} of {} images ({}); the two scores agree on {}\n",
            self.images.iter().filter(|s| s.lifted).count(),
            self.images.len(),
            pct(self.lift_rate),
            pct(self.agreement.agreement())
        );
        t.push_str(&self.agreement.markdown());
        for (scene, n, lifted) in &self.by_scene {
            let _ = writeln!(t, "  {scene:<14} {lifted:>3} of {n:>3} lifted");
        }
        t
    }
}

/// Tries every scored image's top prediction of `report` (made on the synth set in
/// `dataset_root`) in its scene from `library` (the library the set was made from).
pub fn physical_scores(
    report: &Report,
    dataset_root: &Path,
    library: &[LoadedScene],
    grippers: &[GripperModel],
    projection: &ProjectionConfig,
) -> Result<PhysicsReport> {
    let manifest_path = dataset_root.join("synth.jsonl");
    if !manifest_path.is_file() {
        return Err(Error::dataset(
            dataset_root,
            "has no synth.jsonl: physical outcomes need a set made by `simgrasp synth`",
        ));
    }
    let settings = read_settings(&dataset_root.join("synth.json"))?;
    let view = settings.view;
    let library: Vec<LoadedScene> = library
        .iter()
        .map(|s| s.with_view(view))
        .collect::<Result<_>>()?;
    let library = library.as_slice();
    let records: HashMap<String, _> = read_manifest(&manifest_path)?
        .into_iter()
        .map(|r| (format!("pcd{:04}", r.id), r))
        .collect();
    let tried: Vec<(PhysicalScore, String)> = report
        .images
        .par_iter()
        .map(|image| {
            let record = records.get(&image.id).ok_or_else(|| {
                Error::dataset(&manifest_path, format!("has no line for {}", image.id))
            })?;
            let (index, drawn) = image_domain(
                library,
                record.seed,
                &settings.sensor,
                settings.randomisation.as_ref(),
            )?;
            let scene = drawn.scene;
            if library[index].scene.name != record.scene {
                return Err(Error::dataset(
                    &manifest_path,
                    format!(
                        "{} was made from scene `{}`, but this library gives `{}`: pass the scene folder the set was made from",
                        image.id, record.scene, library[index].scene.name
                    ),
                ));
            }
            let outcome = match &image.top {
                None => OutcomeKind::NoGrasp,
                Some(rect) => {
                    let sensor = (&drawn.sensor, sensor_seed(record.seed));
                    try_rectangle(rect, &scene, &grippers[index], sensor, projection)?
                }
            };
            Ok((
                PhysicalScore {
                    id: image.id.clone(),
                    fold: image.fold,
                    hit: image.hit,
                    outcome,
                    lifted: outcome == OutcomeKind::Success,
                },
                record.scene.clone(),
            ))
        })
        .collect::<Result<_>>()?;
    Ok(report_of(tried))
}

/// The report of the scored images, each with its scene.
fn report_of(tried: Vec<(PhysicalScore, String)>) -> PhysicsReport {
    let mut by_scene: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
    for (s, scene) in &tried {
        let e = by_scene.entry(scene.clone()).or_default();
        e.0 += 1;
        e.1 += usize::from(s.lifted);
    }
    let images: Vec<PhysicalScore> = tried.into_iter().map(|(s, _)| s).collect();
    let lifted = images.iter().filter(|s| s.lifted).count();
    PhysicsReport {
        agreement: Agreement::of(&images),
        lift_rate: (!images.is_empty()).then(|| lifted as f64 / images.len() as f64),
        by_scene: by_scene.into_iter().map(|(k, (n, l))| (k, n, l)).collect(),
        images,
    }
}

/// The outcome of `rect` tried in `scene`: projected with the image as written (through its
/// sensor model, with its seed), as synth projected its labels and as the predictor saw it.
fn try_rectangle(
    rect: &crate::grasp::Grasp5,
    scene: &LoadedScene,
    gripper: &GripperModel,
    (sensor, seed): (&crate::perception::sensor::SensorModel, u64),
    projection: &ProjectionConfig,
) -> Result<OutcomeKind> {
    let trial = Trial::new(scene, gripper);
    let mut rgbd = render_world(scene, trial.settled()?)?;
    if sensor.is_active() {
        rgbd = sensor.apply(&rgbd, seed)?;
    }
    Ok(
        match project(rect, &rgbd, &gripper.geometry(), projection)? {
            Projection::Grasp(g) => trial.run(&g.pose, None)?.outcome,
            Projection::Rejected(r) => r.kind.into(),
        },
    )
}

impl Agreement {
    /// The 2 x 2 table as a picture (`agreement.png`).
    pub fn chart(&self) -> crate::util::error::Result<image::RgbImage> {
        crate::util::draw::agreement_table(
            "Rectangle metric vs physical lift",
            ["metric hit", "metric miss"],
            ["lifted", "not lifted"],
            [
                [self.hit_lifted, self.hit_not_lifted],
                [self.miss_lifted, self.miss_not_lifted],
            ],
        )
    }
}

impl PhysicsReport {
    /// `agreement.png` (the 2 x 2 table of the two scores) and `lift_by_scene.png` (one bar per
    /// scene with its Wilson interval, labelled with `predictor`).
    pub fn charts(
        &self,
        predictor: &str,
    ) -> crate::util::error::Result<(image::RgbImage, image::RgbImage)> {
        let agreement = self.agreement.chart()?;
        let groups = self
            .by_scene
            .iter()
            .map(|(s, n, k)| {
                (
                    s.clone(),
                    vec![Some(crate::util::stats::proportion(*k, *n))],
                )
            })
            .collect();
        let by_scene = crate::util::draw::bar_chart(&crate::util::draw::BarChart {
            title: "Lift success by scene".into(),
            value_label: "lift success (%), whiskers: 95% Wilson interval".into(),
            series: vec![predictor.to_string()],
            groups,
        })?;
        Ok((agreement, by_scene))
    }
}
