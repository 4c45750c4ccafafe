//! A claim that this batch's predictor lifts more often than another's, gated (`--must-beat
//! FILE --margin FRACTION`): this run's trials paired one by one with another batch report's
//! (another predictor on the same trials: the same scenes, indices and seeds). The claim holds
//! when this run's success rate is at least `margin` above the other's and the exact one-sided
//! McNemar test on the discordant pairs (c trials this run lifted and the other did not, b the
//! other way: p = P(X >= c), X ~ Binomial(b + c, 1/2)) puts the rise below
//! [`REGRESSION_LEVEL`]. CI gates the README's headline claim so: the learned default against the
//! analytic baseline on the two regression batches' trials (docs/batch.md#claims).

use super::gate::mcnemar_p;
use super::report::{BatchReport, TrialOutcome};
use crate::util::error::{Error, Result};
use crate::util::stats::REGRESSION_LEVEL;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The claim's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// The other report's file.
    pub other: String,
    /// This run's successes and trials.
    pub now: (usize, usize),
    /// The other report's, on the same trials.
    pub then: (usize, usize),
    /// How far this run's rate must be above the other's (a fraction: 0.05 is 5 points).
    pub margin: f64,
    /// Trials this run lifted and the other did not.
    pub only_now: usize,
    /// Trials the other lifted and this run did not.
    pub only_then: usize,
    /// The one-sided McNemar p-value that this run's rise is chance.
    pub p_better: f64,
    /// Whether the claim holds.
    pub holds: bool,
}

impl Claim {
    /// The rate difference, this run's less the other's.
    pub fn difference(&self) -> f64 {
        let rate = |(k, n): (usize, usize)| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        rate(self.now) - rate(self.then)
    }

    /// `Claim: 403 of 410 against 369 of 410 in `out/a.json` on the same trials: +8.3 points
    /// (margin 5.0), 36 lifted only now, 2 only then, McNemar p = 0.0000: holds.`
    pub fn line(&self) -> String {
        format!(
            "Claim: {} of {} against {} of {} in `{}` on the same trials: {:+.1} points (margin {:.1}), {} lifted only now, {} only then, one-sided McNemar p = {:.4}: {}.",
            self.now.0,
            self.now.1,
            self.then.0,
            self.then.1,
            self.other,
            100.0 * self.difference(),
            100.0 * self.margin,
            self.only_now,
            self.only_then,
            self.p_better,
            if self.holds { "holds" } else { "DOES NOT HOLD" }
        )
    }
}

/// Refuses `other` (read from `path`) unless its trials are exactly `ours` (scene, index, seed):
/// run before any trial with the planned keys, and again on the finished report.
pub fn check_pairs(ours: &[(String, usize, u64)], other: &BatchReport, path: &Path) -> Result<()> {
    let mut ours = ours.to_vec();
    ours.sort();
    let mut theirs: Vec<_> = other.trials.iter().map(key).collect();
    theirs.sort();
    if ours.is_empty() || ours != theirs {
        return Err(Error::dataset(
            path,
            format!(
                "holds {} trial records, this run {}, not the same trials (scene, index, seed): a claim compares two predictors on the same trials (the same --scenes, --trials-per-scene, --seed and --perturb, unsharded)",
                theirs.len(),
                ours.len()
            ),
        ));
    }
    Ok(())
}

fn key(t: &TrialOutcome) -> (String, usize, u64) {
    (t.scene.clone(), t.index, t.seed)
}

/// `now` against `other` (read from `path`), paired trial by trial; an error naming `path` when
/// its trials are not this run's.
pub fn claim(now: &BatchReport, other: &BatchReport, path: &Path, margin: f64) -> Result<Claim> {
    let keys: Vec<_> = now.trials.iter().map(key).collect();
    check_pairs(&keys, other, path)?;
    let theirs: BTreeMap<_, bool> = other.trials.iter().map(|t| (key(t), t.success)).collect();
    let ours: BTreeMap<_, bool> = now.trials.iter().map(|t| (key(t), t.success)).collect();
    let count = |want: (bool, bool)| {
        (ours.iter())
            .filter(|(k, s)| (**s, theirs[*k]) == want)
            .count()
    };
    let (only_now, only_then) = (count((true, false)), count((false, true)));
    let n = ours.len();
    let now_k = ours.values().filter(|s| **s).count();
    let then_k = theirs.values().filter(|s| **s).count();
    let p_better = mcnemar_p(only_now, only_then);
    let mut c = Claim {
        other: path.display().to_string(),
        now: (now_k, n),
        then: (then_k, n),
        margin,
        only_now,
        only_then,
        p_better,
        holds: false,
    };
    c.holds = c.difference() >= margin && p_better < REGRESSION_LEVEL;
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A report of `successes`, one trial each, of the `box` scene.
    fn report(successes: &[bool]) -> BatchReport {
        let trials: Vec<_> = (successes.iter().enumerate())
            .map(|(i, s)| {
                serde_json::json!({"scene": "box", "index": i, "seed": i, "success": s,
                    "outcome": if *s { "success" } else { "missed" }})
            })
            .collect();
        let summary = serde_json::json!({"scene": "all", "trials": 0, "successes": 0,
            "success_rate": 0.0, "wilson_95": [0.0, 1.0], "outcomes": {}});
        serde_json::from_value(serde_json::json!({"scenes": [], "overall": summary,
            "trials": trials}))
        .unwrap()
    }

    #[test]
    fn holds_by_the_margin_and_the_paired_test() {
        // 40 trials: both lift the first 20; only this run the next 10; only the other the
        // next 2; neither the last 8. Now 30 of 40, then 22: +20 points; McNemar p = P(X >= 10),
        // X ~ Binomial(12, 1/2) = (66 + 12 + 1) / 4096.
        let mut now = vec![true; 30];
        now.extend([false; 10]);
        let mut then = vec![true; 20];
        then.extend([false; 10]);
        then.extend([true; 2]);
        then.extend([false; 8]);
        let c = claim(&report(&now), &report(&then), Path::new("a.json"), 0.1).unwrap();
        assert_eq!(
            (c.now, c.then, c.only_now, c.only_then),
            ((30, 40), (22, 40), 10, 2)
        );
        assert!((c.p_better - 79.0 / 4096.0).abs() < 1e-12, "{c:?}");
        // 0.0193 is above the 0.01 level: a 20-point rise on 12 discordant trials is not enough.
        assert!(!c.holds, "{}", c.line());
        // Drop the two the other lifted alone: p = 1/1024, holds at 10 points, not at 30.
        then[30] = false;
        then[31] = false;
        let c = claim(&report(&now), &report(&then), Path::new("a.json"), 0.1).unwrap();
        assert!(
            (c.p_better - 1.0 / 1024.0).abs() < 1e-15 && c.holds,
            "{}",
            c.line()
        );
        let c = claim(&report(&now), &report(&then), Path::new("a.json"), 0.3).unwrap();
        assert!(!c.holds && c.line().ends_with("+25.0 points (margin 30.0), 10 lifted only now, 0 only then, one-sided McNemar p = 0.0010: DOES NOT HOLD."), "{}", c.line());
    }

    #[test]
    fn other_trials_are_refused_naming_the_file() {
        let e = claim(
            &report(&[true; 3]),
            &report(&[true; 4]),
            Path::new("rival.json"),
            0.0,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("rival.json") && e.contains("holds 4 trial records, this run 3"),
            "{e}"
        );
    }
}
