//! Each scene's ceiling: in every perturbed trial (the same perturbations, seeds and view as a
//! batch with the same settings), many candidate rectangles (antipodal pairs, wall and rim
//! pinches, random ones: see [`crate::grasp::candidates`]) go through the same projection and physics as a
//! predictor's; the scene's ceiling is the fraction of trials in which some rectangle lifts the
//! object. It tells which scenes a predictor can be expected to lift at all, so a batch's success
//! rate can be read against it.
//!
//! In each trial the candidates are tried in an order that alternates their kinds, until the first
//! that lifts (or all `candidates` have been tried). A scene's best rectangle is, among the
//! lifting ones found, the one that slipped least in the hand (ties: the earliest trial).

use crate::grasp::candidates::{CandidateConfig, CandidateKind, search_order};
use crate::grasp::{Grasp5, Pose7, Projection, ProjectionConfig, project};
use crate::gripper::GripperModel;
use crate::runs::batch::{PerturbPolicy, perturb, trial_seed};
use crate::scene::{LoadedScene, View};
use crate::sim::Trial;
use crate::sim::capture::render_settled;
use crate::util::error::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Settings of a ceiling run; every default is on its field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CeilingConfig {
    /// Perturbed trials per scene (default 10).
    pub trials_per_scene: usize,
    /// The most candidates tried per trial (default 300).
    pub candidates: usize,
    /// How each trial varies its scene (default standard).
    pub policy: PerturbPolicy,
    /// The batch seed each trial's seed derives from, as in `batch` (default 0).
    pub seed: u64,
    /// The view (default top).
    pub view: View,
    /// The projection (its defaults).
    pub projection: ProjectionConfig,
    /// The candidate generator (its defaults; the pad width is the gripper's).
    pub generator: CandidateConfig,
}

impl Default for CeilingConfig {
    fn default() -> Self {
        Self {
            trials_per_scene: 10,
            candidates: 300,
            policy: PerturbPolicy::Standard,
            seed: 0,
            view: View::Top,
            projection: ProjectionConfig::default(),
            generator: CandidateConfig {
                antipodal_share: 0.4,
                pinch_share: 0.4,
                ..CandidateConfig::default()
            },
        }
    }
}

/// A rectangle that lifted the object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LiftingGrasp {
    /// The trial it lifted in (index within the scene) and that trial's seed.
    pub trial: usize,
    /// The trial's seed (`trial --perturb POLICY --seed SEED` rebuilds the scene).
    pub seed: u64,
    /// Where it came from.
    pub kind: CandidateKind,
    /// The rectangle in the rendered image.
    pub rectangle: Grasp5,
    /// The pose it projected to.
    pub grasp: Pose7,
    /// How far the object rose, m.
    pub lift_height_m: f64,
    /// How far it moved in the hand, m.
    pub slip_m: f64,
}

/// One trial of the search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CeilingTrial {
    /// Index within the scene.
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// Candidates tried (rejected ones included).
    pub tried: usize,
    /// Of those, rejected by the projection.
    pub rejected: usize,
    /// The rectangle that lifted, if one did.
    pub lifted: Option<LiftingGrasp>,
}

/// A scene's ceiling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneCeiling {
    /// The scene's name.
    pub scene: String,
    /// The gripper's URDF robot name (absent in reports written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<String>,
    /// Trials.
    pub trials: usize,
    /// Trials in which some rectangle lifted.
    pub lifted: usize,
    /// lifted / trials.
    pub ceiling: f64,
    /// Candidates tried per trial, mean (a measure of how hard the scene is to grasp).
    pub mean_tried: f64,
    /// The lifting rectangle that slipped least.
    pub best: Option<LiftingGrasp>,
    /// Lifting rectangles found, by kind.
    pub lifted_by_kind: BTreeMap<CandidateKind, usize>,
    /// Every trial.
    pub trial_results: Vec<CeilingTrial>,
}

/// The ceilings of a scene library.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CeilingReport {
    /// The settings.
    pub config: CeilingConfig,
    /// Per scene, in the library's order.
    pub scenes: Vec<SceneCeiling>,
}

/// Searches one perturbed trial.
fn search(
    scene: &LoadedScene,
    gripper: &GripperModel,
    index: usize,
    seed: u64,
    config: &CeilingConfig,
) -> Result<CeilingTrial> {
    let varied = perturb(scene, config.policy, seed)?;
    let rgbd = render_settled(&varied)?;
    let geometry = gripper.geometry();
    let generator = CandidateConfig {
        pad_width_m: geometry.pad_width_m(),
        ..config.generator
    };
    let list = search_order(
        &rgbd,
        varied.scene.table.height_m,
        config.candidates,
        &generator,
        seed,
    );
    let trial = Trial::new(&varied, gripper);
    let mut out = CeilingTrial {
        index,
        seed,
        tried: 0,
        rejected: 0,
        lifted: None,
    };
    for c in list {
        out.tried += 1;
        match project(&c.rect, &rgbd, &geometry, &config.projection)? {
            Projection::Grasp(g) => {
                let result = trial.run(&g.pose, None)?;
                // A success measured both (it closed, lifted and held).
                if let (true, Some(lift_height_m), Some(slip_m)) =
                    (result.success, result.lift_height_m, result.slip_m)
                {
                    out.lifted = Some(LiftingGrasp {
                        trial: index,
                        seed,
                        kind: c.kind,
                        rectangle: c.rect,
                        grasp: g.pose,
                        lift_height_m,
                        slip_m,
                    });
                    break;
                }
            }
            Projection::Rejected(_) => out.rejected += 1,
        }
    }
    Ok(out)
}

/// Runs the search over every scene (in parallel over trials); `on_done` is called per trial.
pub fn run_ceiling(
    scenes: &[LoadedScene],
    grippers: &[GripperModel],
    config: &CeilingConfig,
    on_done: &(dyn Fn() + Sync),
) -> Result<CeilingReport> {
    if config.candidates == 0 || config.trials_per_scene == 0 {
        return Err(Error::invalid(
            "ceiling",
            "--candidates and --trials-per-scene must be at least 1",
        ));
    }
    let scenes: Vec<LoadedScene> = scenes
        .iter()
        .map(|s| s.with_view(config.view))
        .collect::<Result<_>>()?;
    let plan: Vec<(usize, usize)> = (0..scenes.len())
        .flat_map(|s| (0..config.trials_per_scene).map(move |i| (s, i)))
        .collect();
    let trials: Vec<(usize, CeilingTrial)> = plan
        .par_iter()
        .map(|&(s, i)| {
            let seed = trial_seed(config.seed, &scenes[s].scene.name, i);
            let t = search(&scenes[s], &grippers[s], i, seed, config)?;
            on_done();
            Ok((s, t))
        })
        .collect::<Result<_>>()?;
    let scenes = scenes
        .iter()
        .enumerate()
        .map(|(s, scene)| {
            let mine: Vec<CeilingTrial> = trials
                .iter()
                .filter(|(k, _)| *k == s)
                .map(|(_, t)| t.clone())
                .collect();
            let lifted: Vec<&LiftingGrasp> =
                mine.iter().filter_map(|t| t.lifted.as_ref()).collect();
            let mut lifted_by_kind = BTreeMap::new();
            for l in &lifted {
                *lifted_by_kind.entry(l.kind).or_insert(0) += 1;
            }
            let best = lifted
                .iter()
                .min_by(|a, b| a.slip_m.total_cmp(&b.slip_m).then(a.trial.cmp(&b.trial)))
                .map(|l| **l);
            SceneCeiling {
                scene: scene.scene.name.clone(),
                gripper: Some(grippers[s].name.clone()),
                trials: mine.len(),
                lifted: lifted.len(),
                ceiling: lifted.len() as f64 / mine.len().max(1) as f64,
                mean_tried: mine.iter().map(|t| t.tried).sum::<usize>() as f64
                    / mine.len().max(1) as f64,
                best,
                lifted_by_kind,
                trial_results: mine,
            }
        })
        .collect();
    Ok(CeilingReport {
        config: *config,
        scenes,
    })
}

impl CeilingReport {
    /// The ceiling of each scene by name.
    pub fn by_scene(&self) -> BTreeMap<String, f64> {
        self.scenes
            .iter()
            .map(|s| (s.scene.clone(), s.ceiling))
            .collect()
    }

    /// A Markdown table: scene, trials, ceiling, candidates tried per trial, best rectangle.
    pub fn markdown(&self) -> String {
        let mut t = String::from(
            "| scene | trials | ceiling | tried per trial | lifting kinds | best rectangle (x, y px, angle, opening px) |\n|---|---|---|---|---|---|\n",
        );
        for s in &self.scenes {
            let kinds: Vec<String> = s
                .lifted_by_kind
                .iter()
                .map(|(k, n)| format!("{} {n}", k.as_str()))
                .collect();
            let best = s.best.map_or_else(
                || "-".to_string(),
                |b| {
                    format!(
                        "{} in trial {}: ({:.1}, {:.1}), {:.1} deg, {:.1}",
                        b.kind.as_str(),
                        b.trial,
                        b.rectangle.x_px,
                        b.rectangle.y_px,
                        b.rectangle.angle_rad.to_degrees(),
                        b.rectangle.opening_px
                    )
                },
            );
            let _ = writeln!(
                t,
                "| {} | {} | {:.0}% | {:.1} | {} | {best} |",
                s.scene,
                s.trials,
                100.0 * s.ceiling,
                s.mean_tried,
                if kinds.is_empty() {
                    "-".into()
                } else {
                    kinds.join(", ")
                }
            );
        }
        t
    }

    /// Writes the report as JSON.
    pub fn write_json(&self, path: &Path) -> Result<()> {
        crate::util::fsutil::write_json(path, self)
    }

    /// Reads a report written by `ceiling --json`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        serde_json::from_str(&text)
            .map_err(|e| Error::parse(path, e.line(), format!("not a ceiling report: {e}")))
    }
}
