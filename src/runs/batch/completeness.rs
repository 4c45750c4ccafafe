//! `merge`'s account of a batch: every trial its plan holds, found once. Each record carries its
//! batch's plan (trials per scene, scene count); from it the merge knows which trials of which
//! scenes it should have (a shard left out is its trials missing), and two records of one trial
//! must agree.

use super::run::{TrialRecord, check_same_batch};
use super::settings::BatchPlan;
use crate::util::error::{Error, Result};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::PathBuf;

/// The records of a batch's shards' results files (`merge`): each file must exist and not be
/// still written, the records must be one batch ([`check_same_batch`](super::check_same_batch)),
/// a trial in several files counts once (its records must agree) and what the plan holds but no
/// file does is counted ([`account`]).
pub fn merge_shard_results(paths: &[PathBuf]) -> Result<Merged> {
    let mut numbered = Vec::new();
    for path in paths {
        if !path.is_file() {
            return Err(Error::dataset(path, "no such results file"));
        }
        crate::util::jsonl::Appender::check_not_being_written(path)?;
        for (line, r) in crate::util::jsonl::read_numbered(path, "a trial record")? {
            numbered.push((path.clone(), line, r));
        }
    }
    check_same_batch(&numbered)?;
    account(numbered)
}

/// The merged records and what of the plan they lack.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// Each trial once, in file order.
    pub records: Vec<TrialRecord>,
    /// What is missing, or `None` when the plan is whole (or unknown: see `unplanned`).
    pub missing: Option<Missing>,
    /// Records written before plans were recorded: how many (completeness is then not checked).
    pub unplanned: usize,
}

/// What a merge lacks of its plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Missing {
    /// Trials the plan holds.
    pub planned: usize,
    /// Trials found.
    pub found: usize,
    /// Scenes with no record at all.
    pub scenes_without_records: usize,
    /// The first missing trials of the scenes that have records, as `scene #index`.
    pub first_trials: Vec<String>,
}

impl Missing {
    /// One line: how much is missing and the first of it.
    pub fn line(&self) -> String {
        let mut parts = vec![];
        if self.scenes_without_records > 0 {
            parts.push(format!(
                "{} scene(s) without any record",
                self.scenes_without_records
            ));
        }
        if !self.first_trials.is_empty() {
            parts.push(format!("missing trials {}", self.first_trials.join(", ")));
        }
        format!(
            "{} of {} planned trials found ({} missing): {}",
            self.found,
            self.planned,
            self.planned - self.found,
            parts.join("; ")
        )
    }
}

/// The records, each trial once; refused (naming both lines) when two records of one trial
/// disagree, or (naming one) when the records' plans do not make one batch.
pub fn account(numbered: Vec<(PathBuf, usize, TrialRecord)>) -> Result<Merged> {
    // Each trial's first record, as (file, line, position in `records`).
    let mut first: HashMap<_, (PathBuf, usize, usize)> = HashMap::new();
    let mut records = Vec::new();
    let mut plan: Option<(PathBuf, usize, BatchPlan)> = None;
    let (mut unplanned, mut most_per_scene) = (0, 0);
    for (path, line, record) in numbered {
        if let Some((other_path, other_line, at)) = first.get(&record.key()) {
            // As JSON, so that two unmeasured (NaN, written null) figures are equal.
            let json = |r: &TrialRecord| {
                serde_json::to_value(r).map_err(|e| Error::serialise("a trial record", e))
            };
            if json(&records[*at])? != json(&record)? {
                return Err(Error::parse(
                    &path,
                    line,
                    format!(
                        "records trial #{} of `{}` again, differently from {}:{other_line}: one of the two runs is not this batch's; remove the wrong line",
                        record.index,
                        record.scene,
                        other_path.display()
                    ),
                ));
            }
            continue;
        }
        match (record.plan, &plan) {
            (None, _) => unplanned += 1,
            (Some(p), None) => plan = Some((path.clone(), line, p)),
            (Some(p), Some((first_path, first_line, q))) if p.scenes != q.scenes => {
                return Err(Error::parse(
                    &path,
                    line,
                    format!(
                        "belongs to a batch of {} scenes, {}:{first_line} to one of {}: not one batch",
                        p.scenes,
                        first_path.display(),
                        q.scenes
                    ),
                ));
            }
            (Some(_), Some(_)) => {}
        }
        if let Some(p) = record.plan {
            most_per_scene = most_per_scene.max(p.trials_per_scene);
        }
        first.insert(record.key(), (path, line, records.len()));
        records.push(record);
    }
    let missing = match (&plan, unplanned) {
        (Some((_, _, p)), 0) => missing(&records, *p, most_per_scene),
        _ => None,
    };
    Ok(Merged {
        records,
        missing,
        unplanned,
    })
}

/// What `records` lack of the plan (the most trials per scene any record says: a batch resumed
/// with more trials per scene plans them all).
fn missing(records: &[TrialRecord], plan: BatchPlan, per_scene: usize) -> Option<Missing> {
    let planned = plan.scenes * per_scene;
    let mut by_scene: BTreeMap<&str, BTreeSet<usize>> = BTreeMap::new();
    for r in records {
        by_scene
            .entry(r.scene.as_str())
            .or_default()
            .insert(r.index);
    }
    let first_trials: Vec<String> = (by_scene.iter())
        .flat_map(|(scene, have)| {
            (0..per_scene)
                .filter(|i| !have.contains(i))
                .map(move |i| format!("`{scene}` #{i}"))
        })
        .take(5)
        .collect();
    let found = records.len();
    (found < planned).then(|| Missing {
        planned,
        found,
        scenes_without_records: plan.scenes.saturating_sub(by_scene.len()),
        first_trials,
    })
}
