//! A bench rerun compared exactly with its baseline, attempt by attempt ([`crate::runs::exact`]
//! has the rule and the tolerances): the same attempts (round, round seed, attempt) with the same
//! settings hashes (the scenario's settings: the library's and the gripper's content, the
//! predictor's fingerprint, the view, the projection, the rules; the weights' hash may differ) on
//! the machine the baseline was recorded on; every attempt's outcome, target, lifted objects and
//! grasp compared.

use crate::grasp::Pose7;
use crate::grasp::outcome::OutcomeKind;
use crate::runs::exact::{Change, Exact, SameSettings, grasp_moved, same_machine};
use crate::runs::machine::{Machine, Recorded};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// One attempt of a bench report: its key and what it did (what an exact rerun compares).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchAttempt {
    /// The round (isolated: the object's index).
    pub round: usize,
    /// The round's seed.
    pub seed: u64,
    /// The attempt's index in its round.
    pub attempt: usize,
    /// What happened.
    pub outcome: OutcomeKind,
    /// Exactly one object lifted and held.
    pub success: bool,
    /// The object the fingers closed on, if any.
    pub target: Option<String>,
    /// The objects that rose with the gripper.
    pub lifted: Vec<String>,
    /// The pose the rectangle projected to, if one did.
    pub grasp: Option<Pose7>,
    /// The round's settings hash ([`super::ScenarioSettings::hash`]).
    pub settings_hash: String,
    /// [`super::ScenarioSettings::hash_but_weights`] of the round's settings (absent in reports
    /// before 2026-12-25).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hash_but_weights: Option<String>,
    /// The predictor's fingerprint, as the round's settings hold it (its name; a network's weights
    /// hash after `@`, device, decoding and precision; absent in reports before 2026-12-24).
    #[serde(default)]
    pub predictor: String,
}

/// What of an attempt is compared, for the report's line.
pub const COMPARED: &str = "an outcome, the object closed on or lifted, or a grasp";

/// A baseline's attempts and how it was recorded.
#[derive(Debug, Clone, Copy)]
pub struct BaselineAttempts<'a> {
    /// Its attempts.
    pub attempts: &'a [BenchAttempt],
    /// How it was recorded (`--write-baseline`), if it was.
    pub recorded: Option<&'a Recorded>,
}

/// Compares the attempts `now`, run on `machine`, with `baseline`'s attempt by attempt (see the
/// module docs).
pub fn compare(
    now: &[BenchAttempt],
    baseline: BaselineAttempts<'_>,
    machine: Option<&Machine>,
) -> Exact {
    let recorded = baseline.recorded.and_then(|r| r.machine.as_ref());
    let here = match same_machine(recorded, machine) {
        Ok(here) => here,
        Err(not) => return not,
    };
    let key = |a: &BenchAttempt| (a.round, a.seed, a.attempt);
    let base: BTreeMap<_, &BenchAttempt> = baseline.attempts.iter().map(|a| (key(a), a)).collect();
    let ours: BTreeMap<_, &BenchAttempt> = now.iter().map(|a| (key(a), a)).collect();
    let rounds = |attempts: &[BenchAttempt]| -> Vec<(usize, u64)> {
        let mut keys: Vec<_> = attempts.iter().map(|a| (a.round, a.seed)).collect();
        keys.dedup();
        keys
    };
    if ours.is_empty() || rounds(now) != rounds(baseline.attempts) {
        return Exact::not(
            "the rounds differ from the baseline's (another seed, round count or library), or the baseline holds no attempts (written before 2026-12-24)",
        );
    }
    // Every round's settings against the baseline's round of that index (the rounds are the
    // baseline's, checked above).
    fn first(attempts: &[BenchAttempt], round: usize) -> Option<&BenchAttempt> {
        attempts.iter().find(|a| a.round == round)
    }
    let mut weights = None;
    for (round, _) in rounds(now) {
        let (Some(was), Some(ours)) = (first(baseline.attempts, round), first(now, round)) else {
            continue;
        };
        match SameSettings::of(
            (Some(&was.settings_hash), was.hash_but_weights.as_deref()),
            (Some(&ours.settings_hash), ours.hash_but_weights.as_deref()),
        ) {
            SameSettings::Yes => {}
            SameSettings::ButWeights => {
                weights.get_or_insert((was.predictor.clone(), ours.predictor.clone()));
            }
            SameSettings::No => {
                let predictor = if was.predictor != ours.predictor {
                    format!(
                        ": the predictor is `{}`, the baseline's `{}`",
                        ours.predictor, was.predictor
                    )
                } else {
                    String::new()
                };
                return Exact::not(format!(
                    "round {round}: made with other settings than the baseline's (another library, gripper, predictor, view, projection or rules){predictor}"
                ));
            }
        }
    }
    let mut changes = Vec::new();
    let keys: BTreeSet<_> = base.keys().chain(ours.keys()).copied().collect();
    for k in keys {
        let said = match (base.get(&k), ours.get(&k)) {
            (Some(was), Some(now)) => attempt_changes(was, now),
            (Some(was), None) => vec![format!("{} -> not made", was.outcome.as_str())],
            (None, Some(now)) => vec![format!("not made -> {}", now.outcome.as_str())],
            (None, None) => Vec::new(),
        };
        if !said.is_empty() {
            changes.push(Change {
                trial: format!("round {}, attempt {} (seed {})", k.0, k.2, k.1),
                what: said.join(", "),
            });
        }
    }
    let exact = Exact::of(here, changes);
    match weights {
        Some((was, now)) => exact.with_other_weights(&was, &now),
        None => exact,
    }
}

/// What changed between two runs of one attempt, in words.
fn attempt_changes(was: &BenchAttempt, now: &BenchAttempt) -> Vec<String> {
    let mut said = Vec::new();
    if was.outcome != now.outcome {
        said.push(format!(
            "outcome {} -> {}",
            was.outcome.as_str(),
            now.outcome.as_str()
        ));
    }
    let name = |o: &Option<String>| o.clone().unwrap_or_else(|| "nothing".into());
    if was.target != now.target {
        said.push(format!(
            "target {} -> {}",
            name(&was.target),
            name(&now.target)
        ));
    }
    if was.lifted != now.lifted {
        said.push(format!(
            "lifted [{}] -> [{}]",
            was.lifted.join(", "),
            now.lifted.join(", ")
        ));
    }
    said.extend(grasp_moved(was.grasp.as_ref(), now.grasp.as_ref()));
    said
}

#[cfg(test)]
mod tests {
    use super::*;

    fn machine() -> Machine {
        Machine::fixture(2)
    }

    fn attempt(round: usize, attempt: usize, outcome: OutcomeKind) -> BenchAttempt {
        BenchAttempt {
            round,
            seed: 100 + round as u64,
            attempt,
            outcome,
            success: outcome == OutcomeKind::Success,
            target: Some(format!("obj{round}")),
            lifted: if outcome == OutcomeKind::Success {
                vec![format!("obj{round}")]
            } else {
                Vec::new()
            },
            grasp: None,
            settings_hash: "h".into(),
            hash_but_weights: None,
            predictor: "analytic".into(),
        }
    }

    /// Two rounds of a pile: round 0 a success then a miss, round 1 a success.
    fn attempts() -> Vec<BenchAttempt> {
        vec![
            attempt(0, 0, OutcomeKind::Success),
            attempt(0, 1, OutcomeKind::Missed),
            attempt(1, 0, OutcomeKind::Success),
        ]
    }

    fn recorded() -> Recorded {
        Recorded::now(Some("test"), Some(&machine()))
    }

    /// The baseline of `attempts`, recorded on [`machine`] when `recorded` is given.
    fn base<'a>(
        attempts: &'a [BenchAttempt],
        recorded: Option<&'a Recorded>,
    ) -> BaselineAttempts<'a> {
        BaselineAttempts { attempts, recorded }
    }

    #[test]
    fn every_changed_made_or_unmade_attempt_is_listed() {
        let (then, r) = (attempts(), recorded());
        let same = compare(&attempts(), base(&then, Some(&r)), Some(&machine()));
        assert!(same.applies && same.changes.is_empty(), "{same:?}");
        let mut now = attempts();
        // Round 0's first attempt missed, so the round went on to a third attempt.
        now[0] = attempt(0, 0, OutcomeKind::Missed);
        now.insert(2, attempt(0, 2, OutcomeKind::Success));
        let c = compare(&now, base(&then, Some(&r)), Some(&machine()));
        let listed: Vec<(&str, &str)> = (c.changes.iter())
            .map(|c| (c.trial.as_str(), c.what.as_str()))
            .collect();
        assert_eq!(
            listed,
            [
                (
                    "round 0, attempt 0 (seed 100)",
                    "outcome success -> missed, lifted [obj0] -> []"
                ),
                ("round 0, attempt 2 (seed 100)", "not made -> success"),
            ]
        );
    }

    #[test]
    fn other_rounds_settings_or_no_machine_are_no_exact_rerun() {
        let (then, r) = (attempts(), recorded());
        let mut fewer = attempts();
        fewer.pop();
        let e = compare(&fewer, base(&then, Some(&r)), Some(&machine()));
        assert!(!e.applies && e.why.contains("rounds differ"), "{e:?}");
        let mut edited = attempts();
        edited[2].settings_hash = "other".into();
        edited[2].predictor = "analytic2".into();
        let e = compare(&edited, base(&then, Some(&r)), Some(&machine()));
        assert!(!e.applies && e.why.starts_with("round 1: made with other settings"));
        assert!(
            e.why
                .ends_with(": the predictor is `analytic2`, the baseline's `analytic`"),
            "{e:?}"
        );
        assert!(!compare(&attempts(), base(&then, None), Some(&machine())).applies);
        assert!(!compare(&attempts(), base(&then, Some(&r)), None).applies);
    }

    #[test]
    fn other_weights_of_the_same_predictor_are_compared_attempt_by_attempt() {
        let settings = |fingerprint: &str, library: &str| {
            let mut v = serde_json::json!({"scenario": "pile", "seed": 0, "objects_per_round": 5,
                "attempts": 1, "max_consecutive_failures": 3, "predictor": fingerprint,
                "view": "top", "library_hash": library, "gripper_hash": "g"});
            v["projection"] =
                serde_json::to_value(crate::grasp::ProjectionConfig::default()).unwrap();
            serde_json::from_value::<super::super::ScenarioSettings>(v).unwrap()
        };
        let with = |fingerprint: &str, library: &str| {
            let s = settings(fingerprint, library);
            let mut all = attempts();
            for a in &mut all {
                a.settings_hash = s.hash();
                a.hash_but_weights = Some(s.hash_but_weights());
                a.predictor = fingerprint.into();
            }
            all
        };
        let (was, now) = ("net@00000000000000aa:Cpu", "net@00000000000000bb:Cpu");
        let (then, r) = (with(was, "l"), recorded());
        let same = compare(&with(now, "l"), base(&then, Some(&r)), Some(&machine()));
        assert!(same.applies && same.changes.is_empty(), "{same:?}");
        assert!(
            same.why.contains("weights other than the baseline's"),
            "{same:?}"
        );
        let mut missed = with(now, "l");
        missed[2].outcome = OutcomeKind::Missed;
        let c = compare(&missed, base(&then, Some(&r)), Some(&machine()));
        assert_eq!(
            (c.changes.len(), c.changes[0].trial.as_str()),
            (1, "round 1, attempt 0 (seed 101)")
        );
        let other_library = compare(&with(now, "l2"), base(&then, Some(&r)), Some(&machine()));
        assert!(!other_library.applies, "{other_library:?}");
    }
}
