//! A batch rerun compared exactly with its baseline ([`crate::runs::exact`] has the rule and the
//! tolerances): the same trials (scene, index, seed) with the same settings hashes (scene and
//! gripper content, the predictor's fingerprint, the projection, the seed; the weights' hash may
//! differ) on the machine the baseline was recorded on; every outcome, lift, slip and grasp
//! compared.

use super::report::{BatchReport, TrialOutcome};
use crate::runs::exact::{Change, Exact, SameSettings, figure_moved, grasp_moved, same_machine};
use crate::runs::machine::Machine;
use std::collections::BTreeMap;

/// What of a trial is compared, for the report's line.
pub const COMPARED: &str = "an outcome, or a lift, slip or grasp";

/// Compares `now`, run on `machine`, with `baseline` trial by trial (see the module docs).
pub fn compare(now: &BatchReport, baseline: &BatchReport, machine: Option<&Machine>) -> Exact {
    let recorded = baseline.recorded.as_ref().and_then(|r| r.machine.as_ref());
    let here = match same_machine(recorded, machine) {
        Ok(here) => here,
        Err(not) => return not,
    };
    let key = |t: &TrialOutcome| (t.scene.clone(), t.index, t.seed);
    let base: BTreeMap<_, &TrialOutcome> = baseline.trials.iter().map(|t| (key(t), t)).collect();
    let ours: BTreeMap<_, &TrialOutcome> = now.trials.iter().map(|t| (key(t), t)).collect();
    if ours.is_empty() || !base.keys().eq(ours.keys()) {
        return Exact::not(
            "the trials differ from the baseline's (another seed, count or perturbation)",
        );
    }
    let same = |k: &_, t: &TrialOutcome| {
        let was = base[k];
        SameSettings::of(
            (
                was.settings_hash.as_deref(),
                was.hash_but_weights.as_deref(),
            ),
            (t.settings_hash.as_deref(), t.hash_but_weights.as_deref()),
        )
    };
    let fingerprints = |k: &_, t: &TrialOutcome| (base[k].predictor.clone(), t.predictor.clone());
    if let Some((k, t)) = ours.iter().find(|(k, t)| same(k, t) == SameSettings::No) {
        let predictor = match fingerprints(k, t) {
            (Some(a), Some(b)) if a != b => {
                format!(": the predictor is `{b}`, the baseline's `{a}`")
            }
            _ => String::new(),
        };
        return Exact::not(format!(
            "`{}` #{}: made with other settings than the baseline's (an edited scene or gripper, another predictor, another projection), or without a settings hash{predictor}",
            k.0, k.1
        ));
    }
    let weights = (ours.iter())
        .find(|(k, t)| same(k, t) == SameSettings::ButWeights)
        .map(|(k, t)| fingerprints(k, t));
    let mut changes = Vec::new();
    for (k, t) in &ours {
        let was = base[k];
        let mut said = Vec::new();
        if t.outcome != was.outcome {
            said.push(format!("outcome {} -> {}", was.outcome, t.outcome));
        }
        said.extend(figure_moved("lift", was.lift_height_m, t.lift_height_m));
        said.extend(figure_moved("slip", was.slip_m, t.slip_m));
        said.extend(grasp_moved(was.grasp.as_ref(), t.grasp.as_ref()));
        if !said.is_empty() {
            changes.push(Change {
                trial: format!("`{}` #{} (seed {})", k.0, k.1, k.2),
                what: said.join(", "),
            });
        }
    }
    let exact = Exact::of(here, changes);
    match weights {
        Some((Some(was), Some(now))) => exact.with_other_weights(&was, &now),
        _ => exact,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runs::exact::EXACT_TOLERANCE_M;

    fn machine(threads: usize) -> Machine {
        Machine::fixture(threads)
    }

    /// A report of two box trials (both lifted 0.2 m, slipped 1 mm), recorded on `recorded`.
    fn report(recorded: Option<Machine>) -> BatchReport {
        let trial = |index: usize| {
            serde_json::json!({"scene": "box", "index": index, "seed": 10 + index, "success": true,
                "outcome": "success", "lift_height_m": 0.2, "slip_m": 0.001, "settings_hash": "h"})
        };
        let summary = serde_json::json!({"scene": "all", "trials": 2, "successes": 2,
            "success_rate": 1.0, "wilson_95": [0.3, 1.0], "outcomes": {"success": 2}});
        let mut value = serde_json::json!({"scenes": [], "overall": summary,
            "trials": [trial(0), trial(1)]});
        if let Some(m) = recorded {
            value["recorded"] = serde_json::json!({"simgrasp_version": "0", "reason": "r",
                "machine": serde_json::to_value(m).unwrap()});
        }
        serde_json::from_value(value).unwrap()
    }

    #[test]
    fn a_rerun_on_the_recording_machine_lists_every_change_and_nothing_else() {
        let baseline = report(Some(machine(2)));
        let same = compare(&report(None), &baseline, Some(&machine(2)));
        assert!(same.applies && same.changes.is_empty(), "{same:?}");
        let mut now = report(None);
        now.trials[1].outcome = "missed".into();
        now.trials[1].slip_m = None;
        // Within the tolerance: not a change.
        now.trials[0].lift_height_m = Some(0.2 + 0.5 * EXACT_TOLERANCE_M);
        let changed = compare(&now, &baseline, Some(&machine(2)));
        assert_eq!(changed.changes.len(), 1, "{changed:?}");
        assert_eq!(
            (
                changed.changes[0].trial.as_str(),
                changed.changes[0].what.as_str()
            ),
            (
                "`box` #1 (seed 11)",
                "outcome success -> missed, slip 0.001000 -> null m"
            )
        );
        now.trials[0].lift_height_m = Some(0.2 + 2.0 * EXACT_TOLERANCE_M);
        assert_eq!(compare(&now, &baseline, Some(&machine(2))).changes.len(), 2);
        // A grasp planned 1 cm lower, the outcome and figures as they were.
        let pose = |z: f64| crate::grasp::Pose7 {
            position_m: nalgebra::Vector3::new(0.0, 0.0, z),
            orientation: nalgebra::UnitQuaternion::identity(),
            opening_m: 0.08,
        };
        let mut base_posed = report(Some(machine(2)));
        let mut lower = report(None);
        for (b, l) in base_posed.trials.iter_mut().zip(&mut lower.trials) {
            b.grasp = Some(pose(0.76));
            l.grasp = Some(pose(0.76));
        }
        lower.trials[0].grasp = Some(pose(0.75));
        let c = compare(&lower, &base_posed, Some(&machine(2)));
        assert_eq!(c.changes.len(), 1, "{c:?}");
        assert!(
            c.changes[0].what.starts_with("grasp moved 10.000 mm"),
            "{c:?}"
        );
    }

    #[test]
    fn another_machine_settings_or_trials_make_it_no_exact_rerun() {
        let baseline = report(Some(machine(2)));
        let other = compare(&report(None), &baseline, Some(&machine(4)));
        assert!(
            !other.applies && other.why.contains("another machine"),
            "{other:?}"
        );
        let unknown = compare(&report(None), &report(None), Some(&machine(2)));
        assert!(!unknown.applies && unknown.why.contains("records no machine"));
        let mut edited = report(None);
        edited.trials[0].settings_hash = Some("other".into());
        let e = compare(&edited, &baseline, Some(&machine(2)));
        assert!(!e.applies && e.why.contains("other settings"), "{e:?}");
        // Other weights: the predictor's fingerprint says which.
        let mut base_named = report(Some(machine(2)));
        base_named.trials[0].predictor = Some("net@aaaa".into());
        edited.trials[0].predictor = Some("net@bbbb".into());
        let e = compare(&edited, &base_named, Some(&machine(2)));
        assert!(
            e.why
                .ends_with(": the predictor is `net@bbbb`, the baseline's `net@aaaa`"),
            "{e:?}"
        );
        let mut fewer = report(None);
        fewer.trials.pop();
        assert!(!compare(&fewer, &baseline, Some(&machine(2))).applies);
        assert!(!compare(&report(None), &baseline, None).applies);
    }

    /// Hashes of real settings whose predictor is `fingerprint`, set on every trial of `report`.
    fn with_predictor(mut report: BatchReport, fingerprint: &str, scene_hash: &str) -> BatchReport {
        let settings = super::super::TrialSettings {
            batch_seed: 0,
            policy: super::super::perturb::PerturbPolicy::Standard,
            predictor: fingerprint.into(),
            view: crate::scene::View::Top,
            projection: crate::grasp::ProjectionConfig::default(),
            screen: 5,
            scene_hash: scene_hash.into(),
            gripper_hash: "g".into(),
        };
        for t in &mut report.trials {
            t.settings_hash = Some(settings.hash());
            t.hash_but_weights = Some(settings.hash_but_weights());
            t.predictor = Some(fingerprint.into());
        }
        report
    }

    #[test]
    fn other_weights_of_the_same_predictor_are_compared_trial_by_trial() {
        let (was, now) = ("net@00000000000000aa:Cpu", "net@00000000000000bb:Cpu");
        let baseline = with_predictor(report(Some(machine(2))), was, "s");
        let same = compare(
            &with_predictor(report(None), now, "s"),
            &baseline,
            Some(&machine(2)),
        );
        assert!(same.applies && same.changes.is_empty(), "{same:?}");
        assert!(
            same.why.contains(&format!(
                "weights other than the baseline's (`{now}`, the baseline's `{was}`)"
            )),
            "{same:?}"
        );
        // One trial the new weights drop: listed.
        let mut dropped = with_predictor(report(None), now, "s");
        dropped.trials[0].outcome = "dropped".into();
        let c = compare(&dropped, &baseline, Some(&machine(2)));
        assert_eq!(
            c.changes
                .iter()
                .map(|c| c.what.as_str())
                .collect::<Vec<_>>(),
            ["outcome success -> dropped"]
        );
        // Other weights and an edited scene, or another predictor: not exact.
        let edited = with_predictor(report(None), now, "edited");
        assert!(!compare(&edited, &baseline, Some(&machine(2))).applies);
        let other = with_predictor(report(None), "net@00000000000000aa:Cuda", "s");
        assert!(!compare(&other, &baseline, Some(&machine(2))).applies);
    }
}
