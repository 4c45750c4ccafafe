//! Deterministic reruns compared exactly. A batch trial is the same bits on the same machine
//! whatever the thread count of the physics, so a rerun of the baseline's trials with the same
//! settings is not a sample: any changed outcome, any lift or slip that moved more than
//! [`EXACT_TOLERANCE_M`], and any grasp pose that moved more than that (or turned by more than
//! [`EXACT_TOLERANCE_RAD`]), is a change the gate fails on, each listed with its key.
//!
//! A rerun is exact when the machine's fingerprint ([`Machine`]: CPU model and features, the
//! libtorch build and its threads, the physics threads) is the one recorded with the baseline
//! (`--write-baseline`), and every trial's key and settings hash (scene and gripper content, the
//! predictor's fingerprint with its weights' hash, the projection, the seed) are the baseline's.
//! Otherwise the comparison says why it is not exact, and the statistical tests decide alone.

use super::machine::Machine;
use super::report::{BatchReport, TrialOutcome};
use serde::Serialize;
use std::collections::BTreeMap;

/// How far a rerun's lift or slip may move before it counts as a change, m (a micrometre: far
/// below anything a grasp shows, far above nothing, which is what a rerun on the same machine
/// moves).
pub const EXACT_TOLERANCE_M: f64 = 1e-6;

/// How far a rerun's grasp may turn before it counts as a change, rad (a microradian).
pub const EXACT_TOLERANCE_RAD: f64 = 1e-6;

/// One trial that changed in an exact rerun.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// The scene.
    pub scene: String,
    /// Its index.
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// What changed, in words (`outcome success -> missed`, `lift 0.200000 -> 0.198100 m`).
    pub what: String,
}

/// The exact comparison, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exact {
    /// Whether this run is an exact rerun of the baseline.
    pub applies: bool,
    /// Why, or why not.
    pub why: String,
    /// Every trial that changed (empty unless it applies).
    pub changes: Vec<Change>,
}

/// Compares `now`, run on `machine`, with `baseline` trial by trial (see the module docs).
pub fn compare(now: &BatchReport, baseline: &BatchReport, machine: Option<&Machine>) -> Exact {
    let not = |why: String| Exact {
        applies: false,
        why,
        changes: Vec::new(),
    };
    let recorded = baseline.recorded.as_ref().and_then(|r| r.machine.as_ref());
    let (Some(then), Some(here)) = (recorded, machine) else {
        return not(match recorded {
            None => "the baseline records no machine (recorded before 2026-12-24, or not with --write-baseline)".into(),
            Some(_) => "this run's machine is unknown (a merge)".into(),
        });
    };
    if then != here {
        return not(format!(
            "the baseline was recorded on another machine ({}); this one is {}",
            then.describe(),
            here.describe()
        ));
    }
    let key = |t: &TrialOutcome| (t.scene.clone(), t.index, t.seed);
    let base: BTreeMap<_, &TrialOutcome> = baseline.trials.iter().map(|t| (key(t), t)).collect();
    let ours: BTreeMap<_, &TrialOutcome> = now.trials.iter().map(|t| (key(t), t)).collect();
    if ours.is_empty() || !base.keys().eq(ours.keys()) {
        return not(
            "the trials differ from the baseline's (another seed, count or perturbation)".into(),
        );
    }
    if let Some((k, _)) = ours
        .iter()
        .find(|(k, t)| t.settings_hash.is_none() || t.settings_hash != base[*k].settings_hash)
    {
        return not(format!(
            "`{}` #{}: made with other settings than the baseline's (an edited scene or gripper, other weights, another projection), or without a settings hash",
            k.0, k.1
        ));
    }
    let mut changes = Vec::new();
    for (k, t) in &ours {
        let was = base[k];
        let mut said = Vec::new();
        if t.outcome != was.outcome {
            said.push(format!("outcome {} -> {}", was.outcome, t.outcome));
        }
        for (name, a, b) in [
            ("lift", was.lift_height_m, t.lift_height_m),
            ("slip", was.slip_m, t.slip_m),
        ] {
            let moved = match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() > EXACT_TOLERANCE_M,
                (None, None) => false,
                _ => true,
            };
            if moved {
                let show = |v: Option<f64>| v.map_or("null".to_string(), |v| format!("{v:.6}"));
                said.push(format!("{name} {} -> {} m", show(a), show(b)));
            }
        }
        if let Some(moved) = grasp_moved(was.grasp.as_ref(), t.grasp.as_ref()) {
            said.push(moved);
        }
        if !said.is_empty() {
            changes.push(Change {
                scene: k.0.clone(),
                index: k.1,
                seed: k.2,
                what: said.join(", "),
            });
        }
    }
    Exact {
        applies: true,
        why: format!(
            "the baseline's trials and settings, on the machine it was recorded on ({})",
            here.describe()
        ),
        changes,
    }
}

/// How a trial's grasp changed, in words, when it moved or turned beyond the tolerances, or
/// appeared or went.
fn grasp_moved(
    was: Option<&crate::grasp::Pose7>,
    now: Option<&crate::grasp::Pose7>,
) -> Option<String> {
    match (was, now) {
        (None, None) => None,
        (Some(_), None) => Some("grasp -> none".into()),
        (None, Some(_)) => Some("none -> a grasp".into()),
        (Some(a), Some(b)) => {
            let moved_m = (a.position_m - b.position_m).norm();
            let turned_rad = a.orientation.angle_to(&b.orientation);
            let opened_m = (a.opening_m - b.opening_m).abs();
            (moved_m > EXACT_TOLERANCE_M
                || turned_rad > EXACT_TOLERANCE_RAD
                || opened_m > EXACT_TOLERANCE_M)
                .then(|| {
                    format!(
                        "grasp moved {:.3} mm, turned {:.4} degrees, opening {:+.3} mm",
                        moved_m * 1000.0,
                        turned_rad.to_degrees(),
                        (b.opening_m - a.opening_m) * 1000.0
                    )
                })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn machine(threads: usize) -> Machine {
        Machine {
            cpu: "a cpu".into(),
            cpu_features: "0123".into(),
            libtorch: "none".into(),
            threads,
        }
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
            (changed.changes[0].index, changed.changes[0].what.as_str()),
            (1, "outcome success -> missed, slip 0.001000 -> null m")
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
        let mut fewer = report(None);
        fewer.trials.pop();
        assert!(!compare(&fewer, &baseline, Some(&machine(2))).applies);
        assert!(!compare(&report(None), &baseline, None).applies);
    }
}
