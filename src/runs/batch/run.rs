//! Running a batch: every scene x `trials_per_scene` perturbed trials of the closed loop, in
//! parallel (rayon), each appended to a JSONL results file as it finishes: one line per trial and
//! nothing else, so a killed batch resumes where it stopped (a half-written last line is cut off and
//! that trial rerun) and rerunning a finished batch adds nothing. `--shard I/N` takes the trials
//! whose position in the batch's fixed order is I modulo N.
//!
//! Every record carries the settings that made it ([`TrialSettings`]); a resumed run checks them
//! against its own before running anything, and [`check_same_batch`] checks merged files.

use super::perturb::{PerturbPolicy, perturb, trial_seed};
use super::settings::TrialSettings;
use crate::grasp::outcome::OutcomeKind;
use crate::grasp::{Approach, Grasp5, OpeningFigures, Pose7, Rejection};
use crate::gripper::GripperModel;
use crate::predict::Predictor;
use crate::runs::closed_loop::{ClosedLoopConfig, Screened, run_closed_loop};
use crate::scene::{LoadedScene, View};
use crate::util::error::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// One finished trial: a line of the results file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// The scene's name.
    pub scene: String,
    /// The trial's index within its scene (0-based).
    pub index: usize,
    /// The trial's own seed (rerun it alone with `trial --perturb POLICY --seed SEED`).
    pub seed: u64,
    /// The perturbation policy.
    pub policy: PerturbPolicy,
    /// The predictor's name.
    pub predictor: String,
    /// What happened.
    pub outcome: OutcomeKind,
    /// `outcome == Success`.
    pub success: bool,
    /// How far the object rose, m; `null` when not measured: no trial (the projection refused
    /// the rectangle, or the predictor proposed none), or the trial measured none (see
    /// `sim::TrialResult`). Records written before 2026-12-24 hold 0 there, except for the
    /// physically unstable.
    pub lift_height_m: Option<f64>,
    /// In-hand slip, m; `null` when not measured: no trial, or the fingers never closed on the
    /// object (as `lift_height_m`, 0 in records before 2026-12-24).
    pub slip_m: Option<f64>,
    /// The rectangle tried (the best the predictor proposed), if any.
    pub rectangle: Option<Grasp5>,
    /// The pose it projected to, if any.
    pub grasp: Option<Pose7>,
    /// The view the scene was rendered from (records written before views existed used the
    /// scenes' only camera, today's `tilted`).
    #[serde(default = "tilted")]
    pub view: View,
    /// How the gripper approached (records written before this field: along the optical axis).
    #[serde(default = "optical_axis")]
    pub approach: Approach,
    /// Why the trial ended as it did, in words (empty in records written before this field).
    #[serde(default)]
    pub reason: String,
    /// When the projection refused the rectangle: why (the outcome then says what it counts as).
    #[serde(default)]
    pub rejection: Option<Rejection>,
    /// The predicted width, the commanded opening and the object's width, when the rectangle
    /// reached the grasp plane (absent in records written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening: Option<OpeningFigures>,
    /// The gripper's URDF robot name (absent in records written before 2026-12-23, all of
    /// robots/parallel_gripper.urdf).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<String>,
    /// With `--screen`: the rectangle's rank among the predictor's (1 = best; absent, 1, in
    /// records without screening).
    #[serde(default = "first_rank", skip_serializing_if = "is_first_rank")]
    pub rank: usize,
    /// With `--screen`: the better-ranked rectangles the projection refused before this one,
    /// never executed (absent when none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub screened: Vec<Screened>,
    /// The settings the trial was made with (absent in records written before 2026-12-15).
    #[serde(default)]
    pub settings: Option<TrialSettings>,
    /// [`TrialSettings::hash`] of them.
    #[serde(default)]
    pub settings_hash: Option<String>,
    /// The batch it belongs to: trials per scene and scenes (absent in records written
    /// before 2026-12-24; `merge` then cannot tell what is missing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<super::settings::BatchPlan>,
}

fn first_rank() -> usize {
    1
}

fn is_first_rank(rank: &usize) -> bool {
    *rank == 1
}

fn tilted() -> View {
    View::Tilted
}

fn optical_axis() -> Approach {
    Approach::OpticalAxis
}

/// What identifies a trial across runs and shards: scene, index, seed, policy, predictor, view
/// and approach.
pub type TrialKey = (String, usize, u64, PerturbPolicy, String, View, Approach);

impl TrialRecord {
    /// What identifies a trial across runs and shards.
    pub fn key(&self) -> TrialKey {
        (
            self.scene.clone(),
            self.index,
            self.seed,
            self.policy,
            self.predictor.clone(),
            self.view,
            self.approach,
        )
    }
}

/// Settings of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchConfig {
    /// Trials per scene (default 5).
    pub trials_per_scene: usize,
    /// How each trial varies its scene (default standard).
    pub policy: PerturbPolicy,
    /// The batch seed; each trial's seed derives from it (default 0).
    pub seed: u64,
    /// This shard and the shard count, (0, 1) for the whole batch.
    pub shard: (usize, usize),
    /// The loop's settings.
    pub loop_config: ClosedLoopConfig,
    /// The view every scene is rendered from (default `top`).
    pub view: View,
}

impl Default for BatchConfig {
    fn default() -> Self {
        Self {
            trials_per_scene: 5,
            policy: PerturbPolicy::Standard,
            seed: 0,
            shard: (0, 1),
            loop_config: ClosedLoopConfig::default(),
            view: View::Top,
        }
    }
}

/// One planned trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlannedTrial {
    /// Index into the scenes.
    pub scene: usize,
    /// Index within the scene.
    pub index: usize,
    /// Its seed.
    pub seed: u64,
}

/// The most trials per scene a batch takes: what `--plan-power` plans up to.
pub const MAX_TRIALS_PER_SCENE: usize = 100_000;

/// The most trials a batch takes, all scenes together (about a CPU-week at 0.5 s a trial).
pub const MAX_BATCH_TRIALS: usize = 1_000_000;

/// The batch's trials in their fixed order (scene by scene), this shard's only. More than
/// [`MAX_TRIALS_PER_SCENE`] or [`MAX_BATCH_TRIALS`] is refused before anything is allocated.
pub fn plan(scenes: &[LoadedScene], config: &BatchConfig) -> Result<Vec<PlannedTrial>> {
    let per_scene = config.trials_per_scene;
    if per_scene > MAX_TRIALS_PER_SCENE {
        return Err(Error::invalid(
            "--trials-per-scene",
            format!("{per_scene} is more than a batch takes ({MAX_TRIALS_PER_SCENE} per scene)"),
        ));
    }
    if per_scene.saturating_mul(scenes.len()) > MAX_BATCH_TRIALS {
        return Err(Error::invalid(
            "--trials-per-scene",
            format!(
                "{per_scene} trials for each of {} scenes is more than a batch takes ({MAX_BATCH_TRIALS} in all): split the library",
                scenes.len()
            ),
        ));
    }
    let (shard, count) = config.shard;
    Ok(scenes
        .iter()
        .enumerate()
        .flat_map(|(s, scene)| {
            (0..config.trials_per_scene).map(move |index| PlannedTrial {
                scene: s,
                index,
                seed: trial_seed(config.seed, &scene.scene.name, index),
            })
        })
        .enumerate()
        .filter(|(position, _)| position % count.max(1) == shard)
        .map(|(_, t)| t)
        .collect())
}

/// Runs one planned trial: perturb, then the closed loop with its best rectangle. `scene` is
/// already in the batch's view.
pub fn run_one(
    scene: &LoadedScene,
    gripper: &GripperModel,
    predictor: &dyn Predictor,
    policy: PerturbPolicy,
    seed: u64,
    index: usize,
    loop_config: &ClosedLoopConfig,
) -> Result<TrialRecord> {
    let varied = perturb(scene, policy, seed)?;
    let config = ClosedLoopConfig {
        top_k: 1,
        ..*loop_config
    };
    let result = run_closed_loop(&varied, gripper, predictor, &config)?;
    let attempt = result.attempts.first();
    let trial = attempt.and_then(|a| a.trial.as_ref());
    Ok(TrialRecord {
        scene: scene.scene.name.clone(),
        index,
        seed,
        policy,
        predictor: predictor.name().to_string(),
        outcome: attempt.map_or(OutcomeKind::NoGrasp, |a| a.outcome()),
        success: trial.is_some_and(|t| t.success),
        lift_height_m: trial.and_then(|t| t.lift_height_m),
        slip_m: trial.and_then(|t| t.slip_m),
        rectangle: attempt.map(|a| a.rectangle),
        grasp: attempt.and_then(|a| a.projection.map(|p| p.pose)),
        view: scene.view,
        approach: config.projection.approach,
        reason: attempt.map_or_else(|| "the predictor proposed no grasp".into(), |a| a.reason()),
        rejection: attempt.and_then(|a| a.rejection.clone()),
        opening: attempt.and_then(|a| a.opening().copied()),
        gripper: Some(gripper.name.clone()),
        rank: attempt.map_or(1, |a| a.rank),
        screened: attempt.map(|a| a.screened.clone()).unwrap_or_default(),
        settings: None,
        settings_hash: None,
        plan: None,
    })
}

/// The settings of every trial of `scene` in this batch.
pub fn batch_settings(
    scene: &LoadedScene,
    predictor: &dyn Predictor,
    config: &BatchConfig,
) -> Result<TrialSettings> {
    Ok(TrialSettings {
        batch_seed: config.seed,
        policy: config.policy,
        predictor: predictor.fingerprint(),
        view: config.view,
        projection: config.loop_config.projection,
        screen: config.loop_config.screen,
        scene_hash: scene.content_hash()?,
        gripper_hash: crate::gripper::content_hash(&scene.gripper_urdf)?,
    })
}

/// A record's settings, checked against its hash; an error naming the file and line when they
/// are missing (a file written before records carried them) or do not match it.
fn settings_of<'r>(path: &Path, line: usize, record: &'r TrialRecord) -> Result<&'r TrialSettings> {
    let Some(settings) = &record.settings else {
        return Err(Error::parse(
            path,
            line,
            "was written before results carried the settings that made them (simgrasp before 2026-12-15), so they cannot be checked: write to another --results file",
        ));
    };
    if record.settings_hash.as_deref() != Some(settings.hash().as_str()) {
        return Err(Error::parse(
            path,
            line,
            format!(
                "its settings_hash ({}) is not the hash of its settings ({}): the line was edited",
                record.settings_hash.as_deref().unwrap_or("absent"),
                settings.hash()
            ),
        ));
    }
    Ok(settings)
}

fn refuse_difference(
    path: &Path,
    line: usize,
    (name, theirs, ours): (String, String, String),
    other: &str,
) -> Error {
    Error::parse(
        path,
        line,
        format!(
            "was made with {name} = {theirs}, {other} has {ours}: one results file holds one batch; write to another --results file"
        ),
    )
}

/// Refuses to resume from records made with other settings than `current` (one per scene of the
/// run, by name): see [`super::settings`].
fn check_resumable(
    path: &Path,
    existing: &[(usize, TrialRecord)],
    scenes: &[LoadedScene],
    current: &[TrialSettings],
) -> Result<()> {
    for (line, record) in existing {
        let settings = settings_of(path, *line, record)?;
        let same = scenes.iter().position(|s| s.scene.name == record.scene);
        let ours = &current[same.unwrap_or(0)];
        if let Some(d) = settings.first_difference(ours, same.is_some()) {
            return Err(refuse_difference(path, *line, d, "this run"));
        }
    }
    Ok(())
}

/// Refuses a set of records (file, line, record) that are not one batch: records with and without
/// settings mixed, batch settings that differ, or one scene's records made from different scene
/// or gripper contents (see [`super::settings`]). Records without settings (files written before
/// 2026-12-15) cannot be checked and pass when they all lack them.
pub fn check_same_batch(records: &[(PathBuf, usize, TrialRecord)]) -> Result<()> {
    let Some((first_path, first_line, first)) = records.first() else {
        return Ok(());
    };
    if first.settings.is_none() {
        if let Some((path, line, _)) = records.iter().find(|(_, _, r)| r.settings.is_some()) {
            return Err(Error::parse(
                path,
                *line,
                format!(
                    "carries its settings but {}:{first_line} does not (written before 2026-12-15): they are not one batch",
                    first_path.display()
                ),
            ));
        }
        return Ok(());
    }
    let reference = settings_of(first_path, *first_line, first)?;
    let mut by_scene: std::collections::HashMap<&str, &TrialSettings> = Default::default();
    for (path, line, record) in records {
        let settings = settings_of(path, *line, record)?;
        let scene_reference = *by_scene.entry(record.scene.as_str()).or_insert(settings);
        let other = format!("{}:{first_line}", first_path.display());
        if let Some(d) = reference.first_difference(settings, false) {
            let (name, ours, theirs) = d;
            return Err(refuse_difference(path, *line, (name, theirs, ours), &other));
        }
        if let Some(d) = scene_reference.first_difference(settings, true) {
            let (name, ours, theirs) = d;
            return Err(refuse_difference(
                path,
                *line,
                (name, theirs, ours),
                "an earlier record of its scene",
            ));
        }
    }
    Ok(())
}

/// Reads a results file (see [`crate::util::jsonl`]: missing = empty, a torn last line cut so its trial
/// runs again, any other bad line an error).
pub fn read_results(path: &Path) -> Result<Vec<TrialRecord>> {
    crate::util::jsonl::read(path, "a trial record")
}

/// Runs the planned trials not yet in `results_path`, appending each as it finishes; returns every
/// record of this plan (old and new), in plan order. `on_done` is called per finished trial.
pub fn run_batch(
    scenes: &[LoadedScene],
    grippers: &[GripperModel],
    predictor: &dyn Predictor,
    config: &BatchConfig,
    results_path: &Path,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<TrialRecord>> {
    let scenes: Vec<LoadedScene> = scenes
        .iter()
        .map(|s| s.with_view(config.view))
        .collect::<Result<_>>()?;
    let scenes = scenes.as_slice();
    let current: Vec<TrialSettings> = scenes
        .iter()
        .map(|s| batch_settings(s, predictor, config))
        .collect::<Result<_>>()?;
    let planned = plan(scenes, config)?;
    // The lock first, so that nobody appends between the check and the run.
    let results = crate::util::jsonl::Appender::open(results_path)?;
    let existing = crate::util::jsonl::read_numbered(results_path, "a trial record")?;
    check_resumable(results_path, &existing, scenes, &current)?;
    let done: HashSet<_> = existing.iter().map(|(_, r)| r.key()).collect();
    let name = predictor.name().to_string();
    let key_of = |t: &PlannedTrial| -> TrialKey {
        (
            scenes[t.scene].scene.name.clone(),
            t.index,
            t.seed,
            config.policy,
            name.clone(),
            config.view,
            config.loop_config.projection.approach,
        )
    };
    let todo: Vec<PlannedTrial> = planned
        .iter()
        .filter(|t| !done.contains(&key_of(t)))
        .copied()
        .collect();
    todo.par_iter()
        .map(|t| {
            let mut record = run_one(
                &scenes[t.scene],
                &grippers[t.scene],
                predictor,
                config.policy,
                t.seed,
                t.index,
                &config.loop_config,
            )?;
            let settings = current[t.scene].clone();
            record.settings_hash = Some(settings.hash());
            record.settings = Some(settings);
            record.plan = Some(super::settings::BatchPlan {
                trials_per_scene: config.trials_per_scene,
                scenes: scenes.len(),
            });
            results.append(&record)?;
            on_done();
            Ok(())
        })
        .collect::<Result<Vec<()>>>()?;
    results.finish()?;
    let mut all: std::collections::HashMap<_, TrialRecord> = read_results(results_path)?
        .into_iter()
        .map(|r| (r.key(), r))
        .collect();
    Ok(planned
        .iter()
        .filter_map(|t| all.remove(&key_of(t)))
        .collect())
}
