//! A scenario run's results file: one JSON line per finished round (for isolated, per object),
//! through the one JSON Lines implementation ([`crate::util::jsonl`]), so a killed run resumes where
//! it stopped, a finished one adds nothing, and shards (`--shard I/N`: the rounds whose index is
//! I modulo N) merge into what one unbroken run writes. Every record carries the settings that
//! made it and their hash; a resumed run, and a merge, refuse records of other settings, naming
//! the file, the line and the first setting that differs.

use super::round::{RoundOutcome, run_round};
use super::{ObjectLibrary, Scenario, ScenarioConfig};
use crate::grasp::ProjectionConfig;
use crate::gripper::GripperModel;
use crate::predict::Predictor;
use crate::runs::shard::Shard;
use crate::scene::View;
use crate::util::error::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// What a round's result depends on, besides its index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioSettings {
    /// The scenario.
    pub scenario: Scenario,
    /// The bench seed.
    pub seed: u64,
    /// Objects per packed or pile round.
    pub objects_per_round: usize,
    /// Tries per object (isolated).
    pub attempts: usize,
    /// The failures in a row that end a packed or pile round.
    pub max_consecutive_failures: usize,
    /// The predictor's fingerprint (its name; a network's weights hash, device and precision).
    pub predictor: String,
    /// The view the table is rendered from.
    pub view: View,
    /// The projection settings.
    pub projection: ProjectionConfig,
    /// The object library's content hash.
    pub library_hash: String,
    /// The gripper's content hash (URDF and meshes).
    pub gripper_hash: String,
    /// The benchmark rules preset (absent: `simgrasp`, as in records written before presets).
    #[serde(default, skip_serializing_if = "is_simgrasp")]
    pub protocol: super::Protocol,
    /// The success rule, approach contact and lift (absent: the defaults).
    #[serde(default, skip_serializing_if = "is_default_trial")]
    pub trial: super::BenchTrial,
    /// The camera, when not the library's top view.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<crate::scene::CameraSpec>,
    /// The objects' scale range (absent: (1, 1)).
    #[serde(default = "unit_scale", skip_serializing_if = "is_unit_scale")]
    pub object_scale: (f64, f64),
    /// The objects' friction, when not the library's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// How many of the predictor's rectangles an attempt screened (absent in records written
    /// before 2026-12-24, whose attempts looked at every rectangle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screen: Option<usize>,
    /// The ceiling search's candidates per attempt, in a `--ceiling` run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling: Option<usize>,
}

fn is_simgrasp(p: &super::Protocol) -> bool {
    *p == super::Protocol::Simgrasp
}

fn is_default_trial(t: &super::BenchTrial) -> bool {
    *t == super::BenchTrial::default()
}

fn unit_scale() -> (f64, f64) {
    (1.0, 1.0)
}

fn is_unit_scale(s: &(f64, f64)) -> bool {
    *s == (1.0, 1.0)
}

impl ScenarioSettings {
    /// FNV-1a of the settings' JSON, as hex.
    pub fn hash(&self) -> String {
        crate::util::jsonl::settings_hash(self)
    }

    /// [`ScenarioSettings::hash`] of these settings with the predictor's weights hash masked
    /// ([`crate::predict::without_weights`]): equal for two rounds that differ only in the weights.
    pub fn hash_but_weights(&self) -> String {
        let mut masked = self.clone();
        masked.predictor = crate::predict::without_weights(&self.predictor);
        masked.hash()
    }

    /// The first setting (dotted path) whose value differs from `other`'s: (name, ours, theirs).
    pub fn first_difference(&self, other: &Self) -> Option<(String, String, String)> {
        crate::util::jsonl::first_difference(self, other, &[])
    }
}

/// One finished round: a line of the results file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundRecord {
    /// The round's index (isolated: the object's index in the library).
    pub round: usize,
    /// The round's seed (derived from the bench seed, the scenario and the index).
    pub seed: u64,
    /// The predictor's name.
    pub predictor: String,
    /// The gripper's URDF robot name (absent in records written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<String>,
    /// What the round did.
    #[serde(flatten)]
    pub outcome: RoundOutcome,
    /// The settings that made it.
    pub settings: ScenarioSettings,
    /// [`ScenarioSettings::hash`] of them.
    pub settings_hash: String,
    /// The rounds of the whole run, every shard's (absent in records written before 2026-12-24:
    /// `merge` then cannot tell what is missing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rounds: Option<usize>,
}

/// The settings of this run's rounds.
pub fn settings(
    library: &ObjectLibrary,
    predictor: &dyn Predictor,
    config: &ScenarioConfig,
) -> Result<ScenarioSettings> {
    Ok(ScenarioSettings {
        scenario: config.scenario,
        seed: config.seed,
        objects_per_round: config.objects_per_round,
        attempts: config.attempts,
        max_consecutive_failures: config.max_consecutive_failures,
        predictor: predictor.fingerprint(),
        view: config.view,
        projection: config.projection,
        library_hash: library.content_hash.clone(),
        gripper_hash: crate::gripper::content_hash(&library.gripper_urdf)?,
        protocol: config.protocol,
        trial: config.trial,
        camera: config.camera.clone(),
        object_scale: config.object_scale,
        friction: config.friction,
        screen: Some(config.screen),
        ceiling: config.ceiling,
    })
}

/// The rounds of the run in order (isolated: every object of the library unless `rounds` says
/// fewer), this shard's only.
/// More rounds than [`MAX_ROUNDS`], or isolated rounds beyond the library's objects (each object
/// is one round), are refused before anything is allocated.
pub fn plan(library: &ObjectLibrary, config: &ScenarioConfig, shard: Shard) -> Result<Vec<usize>> {
    let rounds = total_rounds(library, config)?;
    Ok((0..rounds).filter(|&r| shard.holds(r)).collect())
}

/// The rounds of the whole run (every shard's), checked against the limits.
fn total_rounds(library: &ObjectLibrary, config: &ScenarioConfig) -> Result<usize> {
    let objects = library.objects.len();
    let rounds = match config.scenario {
        Scenario::Isolated => config.rounds.unwrap_or(objects),
        _ => config.rounds.unwrap_or(super::DEFAULT_ROUNDS),
    };
    if rounds > MAX_ROUNDS {
        return Err(Error::invalid(
            "--rounds",
            format!("{rounds} is more than a run takes ({MAX_ROUNDS})"),
        ));
    }
    if config.scenario == Scenario::Isolated && rounds > objects {
        return Err(Error::invalid(
            "--rounds",
            format!(
                "{rounds} isolated rounds, but the library holds {objects} objects: each round is one object alone (its first R objects), so at most {objects}"
            ),
        ));
    }
    Ok(rounds)
}

/// The most rounds a scenario run takes (the field's protocols run 100 to 200).
pub const MAX_ROUNDS: usize = 100_000;

/// A record's settings checked against its hash, and against `reference`: an error naming the
/// file and line when the line was edited or holds another run's round.
fn check_record(
    path: &Path,
    line: usize,
    record: &RoundRecord,
    reference: &ScenarioSettings,
    other: &str,
) -> Result<()> {
    if record.settings.hash() != record.settings_hash {
        return Err(Error::parse(
            path,
            line,
            format!(
                "its settings_hash ({}) is not the hash of its settings ({}): the line was edited",
                record.settings_hash,
                record.settings.hash()
            ),
        ));
    }
    if let Some((name, theirs, ours)) = record.settings.first_difference(reference) {
        return Err(Error::parse(
            path,
            line,
            format!(
                "was made with {name} = {theirs}, {other} has {ours}: one results file holds one scenario run; write to another --results file"
            ),
        ));
    }
    Ok(())
}

/// What a run writes besides its report.
#[derive(Debug, Clone, Copy, Default)]
pub struct Outputs<'a> {
    /// The JSONL results file (none: the rounds are kept in memory only, nothing resumes).
    pub results: Option<&'a Path>,
    /// The folder for each attempt's picture.
    pub pictures: Option<&'a Path>,
}

/// Runs the planned rounds not yet in `outputs.results` (when given), appending each as it finishes;
/// returns every record of the plan (old and new), in round order. With `outputs.pictures`, each
/// attempt's input image and rectangle is drawn there. `on_done` is called per finished round.
pub fn run_scenario(
    library: &ObjectLibrary,
    gripper: &GripperModel,
    predictor: &dyn Predictor,
    config: &ScenarioConfig,
    shard: Shard,
    outputs: Outputs,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<RoundRecord>> {
    let Outputs { results, pictures } = outputs;
    if let Some(dir) = pictures {
        crate::util::fsutil::create_dir_all(dir)?;
    }
    let current = settings(library, predictor, config)?;
    let hash = current.hash();
    // The lock first, so that nobody appends between the check and the run.
    let planned = plan(library, config, shard)?;
    let total = total_rounds(library, config)?;
    let appender = results
        .map(crate::util::jsonl::Appender::open)
        .transpose()?;
    let mut done: BTreeMap<usize, RoundRecord> = BTreeMap::new();
    if let Some(path) = results {
        for (line, record) in
            crate::util::jsonl::read_numbered::<RoundRecord>(path, "a round record")?
        {
            check_record(path, line, &record, &current, "this run")?;
            done.insert(record.round, record);
        }
    }
    let todo: Vec<usize> = planned
        .iter()
        .copied()
        .filter(|r| !done.contains_key(r))
        .collect();
    let new: Vec<RoundRecord> = todo
        .par_iter()
        .map(|&round| {
            let pictures = pictures.map(|dir| super::round::Pictures { dir });
            let outcome = run_round(library, gripper, predictor, config, round, pictures)?;
            let record = RoundRecord {
                round,
                seed: super::round::round_seed(config.seed, config.scenario, round),
                predictor: predictor.name().to_string(),
                gripper: Some(gripper.name.clone()),
                outcome,
                settings: current.clone(),
                settings_hash: hash.clone(),
                rounds: Some(total),
            };
            if let Some(appender) = &appender {
                appender.append(&record)?;
            }
            on_done();
            Ok(record)
        })
        .collect::<Result<_>>()?;
    if let Some(appender) = appender {
        appender.finish()?;
    }
    for record in new {
        done.insert(record.round, record);
    }
    Ok(planned.iter().filter_map(|r| done.remove(r)).collect())
}

/// What a merge of a scenario run's results found.
#[derive(Debug, Clone, PartialEq)]
pub struct MergedRounds {
    /// Every round found, in round order.
    pub records: Vec<RoundRecord>,
    /// The rounds the run planned that no file holds (empty when it is whole, or unknown).
    pub missing: Vec<usize>,
    /// The rounds the run planned, when its records say (records written before 2026-12-24 do
    /// not).
    pub planned: Option<usize>,
}

impl MergedRounds {
    /// `3 of 10 rounds are missing (2, 5, 8)`: what is missing, in words (the first 10 named).
    pub fn missing_line(&self) -> String {
        let named: Vec<String> = self
            .missing
            .iter()
            .take(10)
            .map(|r| r.to_string())
            .collect();
        let more = if self.missing.len() > 10 { ", ..." } else { "" };
        format!(
            "{} of {} rounds are missing ({}{more})",
            self.missing.len(),
            self.planned.unwrap_or(0),
            named.join(", ")
        )
    }
}

/// Reads results files of one scenario run (shards, or a run and its resumption) into one set
/// of rounds in round order, and says which planned rounds none holds (of the most any record
/// planned: a run resumed with more rounds extends it); refuses files of other settings than the
/// first record's, naming the file and line, and a round recorded twice with different outcomes.
pub fn merge_results(paths: &[PathBuf]) -> Result<MergedRounds> {
    let mut reference: Option<(PathBuf, usize, ScenarioSettings)> = None;
    let mut rounds: BTreeMap<usize, (PathBuf, usize, RoundRecord)> = BTreeMap::new();
    let mut files = HashSet::new();
    for path in paths {
        if !path.is_file() {
            return Err(Error::dataset(path, "no such results file"));
        }
        if !files.insert(path.clone()) {
            return Err(Error::invalid(
                "results",
                format!("{} is given twice", path.display()),
            ));
        }
        for (line, record) in
            crate::util::jsonl::read_numbered::<RoundRecord>(path, "a round record")?
        {
            let (first_path, first_line, first) = reference
                .get_or_insert_with(|| (path.clone(), line, record.settings.clone()))
                .clone();
            check_record(
                path,
                line,
                &record,
                &first,
                &format!("{}:{first_line}", first_path.display()),
            )?;
            if let Some((other_path, other_line, other)) = rounds.get(&record.round)
                && other.outcome != record.outcome
            {
                return Err(Error::parse(
                    path,
                    line,
                    format!(
                        "round {} is also at {}:{other_line} with another outcome: the same settings must give the same round",
                        record.round,
                        other_path.display()
                    ),
                ));
            }
            rounds.insert(record.round, (path.clone(), line, record));
        }
    }
    let found: Vec<RoundRecord> = rounds.into_values().map(|(_, _, r)| r).collect();
    // The plan is known only when every record carries it; a run resumed with more rounds
    // planned the most of them.
    let planned = found
        .iter()
        .map(|r| r.rounds)
        .collect::<Option<Vec<usize>>>()
        .and_then(|counts| counts.into_iter().max());
    // Merged, every round belongs to the one run of that plan.
    let records: Vec<RoundRecord> = found
        .into_iter()
        .map(|r| RoundRecord {
            rounds: planned.or(r.rounds),
            ..r
        })
        .collect();
    let missing = planned.map_or_else(Vec::new, |n| {
        let found: HashSet<usize> = records.iter().map(|r| r.round).collect();
        (0..n).filter(|r| !found.contains(r)).collect()
    });
    Ok(MergedRounds {
        records,
        missing,
        planned,
    })
}
