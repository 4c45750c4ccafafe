//! The regression gate: a batch report compared with a baseline report, per scene and overall.
//!
//! - **Paired** when a scene's trials are the baseline's (the same trial indices and seeds: the
//!   same perturbed scenes, rerun; the batch is deterministic): the trials are compared one by one,
//!   every flip listed with its key, and an exact one-sided McNemar test on the discordant pairs
//!   (b successes that became failures, c the other way: p = P(X >= b), X ~ Binomial(b + c, 1/2))
//!   says whether the drop is significant.
//! - **Unpaired** otherwise (another seed, another trial count, a baseline without trial records):
//!   the one-sided pooled two-proportion z-test. The report says which test it used and why.
//! - Significant means p < [`REGRESSION_LEVEL`]; a significant rise is reported as an improvement
//!   (not a failure), so a baseline can be re-recorded on purpose (`batch --write-baseline`).
//! - **The whole report** is gated: every scene, the overall rate (the same tests over all trials),
//!   the overall mean lift (at most [`LIFT_TOLERANCE_M`] lower; none measured where the baseline
//!   measured one fails too) and mean slip (at most [`SLIP_TOLERANCE_M`] higher; each mean over the
//!   trials that measured it), and a scene missing on either side is a failure naming it.
//! - **Exact** when the run is a deterministic rerun of the baseline (its trials and settings, on
//!   the machine the baseline was recorded on: [`super::exact`]): besides the tests, every trial
//!   whose outcome changed, or whose lift, slip or grasp moved, is a failure listing it.
//! - **Power**: each row states the smallest drop the test detects with 80% power at its trial
//!   counts and level: unpaired, by the normal approximation (Fleiss, Levin and Paik 2003, eq. 4.14
//!   without continuity correction: power = Phi((|p0 - p1| sqrt(n) - z_a sqrt(2 pbar qbar)) /
//!   sqrt(p0 q0 + p1 q1)) for n trials a side, generalised to n0, n1); paired, the drop d at which
//!   Binomial(n, d) reaches the flips a significant McNemar result needs (with no flip back) with
//!   probability 0.8.

use super::exact::compare;
use super::report::BatchReport;
use crate::runs::exact::Exact;
use crate::runs::machine::Machine;
use crate::util::stats::{REGRESSION_LEVEL, normal_upper_tail, p_value_below};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// How far the overall mean lift may fall below the baseline's, m (10% of the default 0.2 m lift:
/// more means objects are held lower or dropped higher up).
pub const LIFT_TOLERANCE_M: f64 = 0.02;
/// How far the overall mean slip may rise above the baseline's, m (a quarter of the default 20 mm
/// slip threshold).
pub const SLIP_TOLERANCE_M: f64 = 0.005;
/// The power the detectable drops are stated at.
pub const POWER: f64 = 0.8;

/// The z with upper tail `p` (bisection on [`normal_upper_tail`], to 1e-10).
pub fn normal_quantile_upper(p: f64) -> f64 {
    let (mut lo, mut hi) = (-10.0f64, 10.0f64);
    for _ in 0..200 {
        let mid = (lo + hi) / 2.0;
        if normal_upper_tail(mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo + hi) / 2.0
}

/// ln 0!, ln 1!, ..., ln n!, each summed in order from ln 1 (as a sum of `(1..=m).ln()` is).
fn ln_factorials(n: usize) -> Vec<f64> {
    let mut table = Vec::with_capacity(n + 1);
    table.push(0.0);
    for i in 1..=n {
        table.push(table[i - 1] + (i as f64).ln());
    }
    table
}

/// P(X >= k) for X ~ Binomial(n, p), in O(n).
pub fn binomial_upper(k: usize, n: usize, p: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n || p <= 0.0 {
        return 0.0;
    }
    if p >= 1.0 {
        return 1.0;
    }
    let ln_fact = ln_factorials(n);
    let ln_choose = |i: usize| ln_fact[n] - ln_fact[i] - ln_fact[n - i];
    (k..=n)
        .map(|i| (ln_choose(i) + i as f64 * p.ln() + (n - i) as f64 * (1.0 - p).ln()).exp())
        .sum::<f64>()
        .min(1.0)
}

/// The exact one-sided McNemar p-value that `b` flips down against `c` flips up are a real drop.
///
/// Seven trials turned failures and none back: each discordant pair is a fair coin under no
/// change, so p = (1/2)^7 = 1/128; one flip back makes it 9/256.
///
/// ```
/// use simgrasp::runs::batch::mcnemar_p;
/// assert!((mcnemar_p(7, 0) - 1.0 / 128.0).abs() < 1e-15);
/// assert!((mcnemar_p(7, 1) - 9.0 / 256.0).abs() < 1e-15);
/// ```
pub fn mcnemar_p(b: usize, c: usize) -> f64 {
    binomial_upper(b, b + c, 0.5)
}

/// The power of the one-sided unpaired test at `alpha` to see `p0` (n0 trials) fall to `p1` (n1).
pub fn power_unpaired(p0: f64, p1: f64, n0: usize, n1: usize, alpha: f64) -> f64 {
    if p1 >= p0 || n0 == 0 || n1 == 0 {
        return 0.0;
    }
    let (n0, n1) = (n0 as f64, n1 as f64);
    let pbar = (p0 * n0 + p1 * n1) / (n0 + n1);
    let null_se = (pbar * (1.0 - pbar) * (1.0 / n0 + 1.0 / n1)).sqrt();
    let alt_se = (p0 * (1.0 - p0) / n0 + p1 * (1.0 - p1) / n1).sqrt();
    if alt_se == 0.0 {
        return 1.0;
    }
    let z_a = normal_quantile_upper(alpha);
    1.0 - normal_upper_tail(((p0 - p1) - z_a * null_se) / alt_se)
}

/// The flips down a paired test on `n` trials needs for significance when nothing flips back.
pub fn paired_flips_needed(n: usize, alpha: f64) -> Option<usize> {
    (1..=n).find(|&b| mcnemar_p(b, 0) < alpha)
}

/// The power of the paired test on `n` trials to see a drop `d` (each trial flipping down with
/// probability d, none back).
pub fn power_paired(n: usize, d: f64, alpha: f64) -> f64 {
    paired_flips_needed(n, alpha).map_or(0.0, |b| binomial_upper(b, n, d))
}

/// The smallest drop (to 0.01) detected with [`POWER`]: unpaired from rate `p0` with n0 and n1
/// trials, or paired on n1 trials; `None` when no drop down to 0 would be.
pub fn detectable_drop(paired: bool, p0: f64, n0: usize, n1: usize) -> Option<f64> {
    (1..=100).map(|i| f64::from(i) / 100.0).find(|&d| {
        if d > p0 + 1e-12 {
            return false;
        }
        let power = if paired {
            power_paired(n1, d, REGRESSION_LEVEL)
        } else {
            power_unpaired(p0, p0 - d, n0, n1, REGRESSION_LEVEL)
        };
        power >= POWER
    })
}

/// Trials per scene (both sides alike) for the unpaired test to see `p0` fall by `drop` with
/// [`POWER`] at [`REGRESSION_LEVEL`], and the paired test's count; `None` beyond 100,000.
pub fn trials_needed(p0: f64, drop: f64) -> (Option<usize>, Option<usize>) {
    const MOST: usize = 100_000;
    let unpaired =
        (2..=MOST).find(|&n| power_unpaired(p0, p0 - drop, n, n, REGRESSION_LEVEL) >= POWER);
    // The paired power only grows with n (more trials, more chances for the flips it needs), so
    // the first n that reaches POWER is found by bisection: 17 evaluations, not 100,000.
    let reaches = |n: usize| power_paired(n, drop, REGRESSION_LEVEL) >= POWER;
    let paired = reaches(MOST).then(|| {
        let (mut lo, mut hi) = (2, MOST);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if reaches(mid) { hi = mid } else { lo = mid + 1 }
        }
        lo
    });
    (unpaired, paired)
}

/// The test a row used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Test {
    /// Trial by trial, exact McNemar.
    Paired,
    /// Two proportions, pooled z-test.
    Unpaired,
}

/// One trial whose success changed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flip {
    /// The scene.
    pub scene: String,
    /// Its index in the scene.
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// The baseline's outcome.
    pub baseline: String,
    /// This run's outcome.
    pub now: String,
}

/// One scene's (or the overall) comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The scene (`all` for the overall row).
    pub scene: String,
    /// The test used.
    pub test: Test,
    /// Why that test.
    pub why: String,
    /// Successes and trials now.
    pub now: (usize, usize),
    /// Successes and trials in the baseline.
    pub baseline: (usize, usize),
    /// Successes that became failures (paired).
    pub down: Vec<Flip>,
    /// Failures that became successes (paired).
    pub up: Vec<Flip>,
    /// One-sided p-value of a drop.
    pub p_drop: f64,
    /// One-sided p-value of a rise.
    pub p_rise: f64,
    /// The smallest drop this row detects with 80% power.
    pub detectable_drop: Option<f64>,
}

impl Row {
    /// Significantly worse.
    pub fn regressed(&self) -> bool {
        self.p_drop < REGRESSION_LEVEL
    }

    /// Significantly better.
    pub fn improved(&self) -> bool {
        self.p_rise < REGRESSION_LEVEL
    }
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gate {
    /// Per scene present on both sides, in name order.
    pub scenes: Vec<Row>,
    /// All trials together.
    pub overall: Row,
    /// Why the run fails besides the rows: scenes missing on a side, the mean lift or slip, and
    /// every trial an exact rerun changed.
    pub other_failures: Vec<String>,
    /// The trial-by-trial comparison of an exact rerun, or why this run is not one.
    pub exact: Exact,
}

type Outcomes = BTreeMap<(usize, u64), (bool, String)>;

fn outcomes_of(report: &BatchReport, scene: Option<&str>) -> Outcomes {
    report
        .trials
        .iter()
        .filter(|t| scene.is_none_or(|s| t.scene == s))
        .map(|t| ((t.index, t.seed), (t.success, t.outcome.clone())))
        .collect()
}

/// successes / trials (0 for none).
fn rate((k, n): (usize, usize)) -> f64 {
    if n == 0 { 0.0 } else { k as f64 / n as f64 }
}

fn row(
    scene: &str,
    now_counts: (usize, usize),
    base_counts: (usize, usize),
    now: &BTreeMap<String, Outcomes>,
    base: &BTreeMap<String, Outcomes>,
) -> Row {
    let scenes: Vec<&String> = now.keys().collect();
    let keyed = |m: &BTreeMap<String, Outcomes>| -> BTreeSet<(String, usize, u64)> {
        m.iter()
            .flat_map(|(s, o)| o.keys().map(move |(i, seed)| (s.clone(), *i, *seed)))
            .collect()
    };
    let paired_ok = !now.is_empty()
        && scenes.iter().all(|s| base.contains_key(*s))
        && keyed(now) == keyed(base)
        && keyed(now).len() == now_counts.1
        && keyed(base).len() == base_counts.1;
    if paired_ok {
        let (mut down, mut up) = (Vec::new(), Vec::new());
        for (s, outcomes) in now {
            for (key, (success, outcome)) in outcomes {
                let (was, was_outcome) = &base[s][key];
                let flip = Flip {
                    scene: s.clone(),
                    index: key.0,
                    seed: key.1,
                    baseline: was_outcome.clone(),
                    now: outcome.clone(),
                };
                if *was && !success {
                    down.push(flip);
                } else if !was && *success {
                    up.push(flip);
                }
            }
        }
        let (b, c) = (down.len(), up.len());
        Row {
            scene: scene.to_string(),
            test: Test::Paired,
            why: "the same trials (indices and seeds) as the baseline: compared one by one".into(),
            now: now_counts,
            baseline: base_counts,
            p_drop: mcnemar_p(b, c),
            p_rise: mcnemar_p(c, b),
            detectable_drop: detectable_drop(true, rate(base_counts), base_counts.1, now_counts.1),
            down,
            up,
        }
    } else {
        let why = if base.values().all(|o| o.is_empty()) {
            "the baseline has no trial records (written before they were kept)".to_string()
        } else {
            "the trials differ from the baseline's (another seed, count or perturbation)"
                .to_string()
        };
        let (k1, n1) = now_counts;
        let (k0, n0) = base_counts;
        let p0 = rate(base_counts);
        Row {
            scene: scene.to_string(),
            test: Test::Unpaired,
            why,
            now: now_counts,
            baseline: base_counts,
            down: Vec::new(),
            up: Vec::new(),
            p_drop: p_value_below(k1, n1, k0, n0),
            p_rise: p_value_below(k0, n0, k1, n1),
            detectable_drop: detectable_drop(false, p0, n0, n1),
        }
    }
}

/// Compares `now`, run on `machine` (when known), with `baseline` (see the module docs).
pub fn gate(now: &BatchReport, baseline: &BatchReport, machine: Option<&Machine>) -> Gate {
    let mut other_failures = Vec::new();
    let names = |r: &BatchReport| -> BTreeSet<String> {
        r.scenes.iter().map(|s| s.scene.clone()).collect()
    };
    let (here, there) = (names(now), names(baseline));
    for missing in there.difference(&here) {
        other_failures.push(format!(
            "scene `{missing}` is in the baseline but not in this run"
        ));
    }
    for extra in here.difference(&there) {
        other_failures.push(format!(
            "scene `{extra}` is in this run but not in the baseline (record a new baseline with --write-baseline)"
        ));
    }
    let per_scene = |r: &BatchReport, s: &str| -> BTreeMap<String, Outcomes> {
        BTreeMap::from([(s.to_string(), outcomes_of(r, Some(s)))])
    };
    let counts = |r: &BatchReport, s: &str| {
        r.scenes
            .iter()
            .find(|x| x.scene == s)
            .map_or((0, 0), |x| (x.successes, x.trials))
    };
    let scenes: Vec<Row> = here
        .intersection(&there)
        .map(|s| {
            row(
                s,
                counts(now, s),
                counts(baseline, s),
                &per_scene(now, s),
                &per_scene(baseline, s),
            )
        })
        .collect();
    let all = |r: &BatchReport| -> BTreeMap<String, Outcomes> {
        names(r)
            .into_iter()
            .map(|s| {
                let o = outcomes_of(r, Some(&s));
                (s, o)
            })
            .collect()
    };
    let overall = row(
        "all",
        (now.overall.successes, now.overall.trials),
        (baseline.overall.successes, baseline.overall.trials),
        &all(now),
        &all(baseline),
    );
    other_failures.extend(mean_failures(now, baseline));
    let exact = compare(now, baseline, machine);
    other_failures.extend(exact.failures());
    Gate {
        scenes,
        overall,
        other_failures,
        exact,
    }
}

/// The overall mean lift fallen, or the mean slip risen, beyond their tolerances (each compared
/// only where both reports measured it; none measured now where the baseline measured one fails).
fn mean_failures(now: &BatchReport, baseline: &BatchReport) -> Vec<String> {
    let mut other_failures = Vec::new();
    match (now.overall.mean_lift_m, baseline.overall.mean_lift_m) {
        (Some(lift_now), Some(lift_base)) if lift_now < lift_base - LIFT_TOLERANCE_M => {
            other_failures.push(format!(
                "the mean lift fell from {lift_base:.3} m to {lift_now:.3} m (more than the {LIFT_TOLERANCE_M} m allowed)"
            ))
        }
        (None, Some(lift_base)) => other_failures.push(format!(
            "the baseline's mean lift was {lift_base:.3} m; no trial measured one now"
        )),
        _ => {}
    }
    match (now.overall.mean_slip_m, baseline.overall.mean_slip_m) {
        (Some(slip_now), Some(slip_base)) if slip_now > slip_base + SLIP_TOLERANCE_M => {
            other_failures.push(format!(
                "the mean slip rose from {:.1} mm to {:.1} mm (more than the {} mm allowed)",
                slip_base * 1000.0,
                slip_now * 1000.0,
                SLIP_TOLERANCE_M * 1000.0
            ))
        }
        _ => {}
    }
    other_failures
}

impl Gate {
    /// Every reason the run fails the gate, one sentence each (empty: it passes).
    pub fn failures(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .scenes
            .iter()
            .chain(std::iter::once(&self.overall))
            .filter(|r| r.regressed())
            .map(|r| {
                format!(
                    "`{}`: {} of {} now vs {} of {} in the baseline ({} test, one-sided p = {:.4} < {REGRESSION_LEVEL}{})",
                    r.scene,
                    r.now.0,
                    r.now.1,
                    r.baseline.0,
                    r.baseline.1,
                    match r.test {
                        Test::Paired => "paired McNemar",
                        Test::Unpaired => "unpaired z",
                    },
                    r.p_drop,
                    if r.test == Test::Paired {
                        format!(", {} trial(s) flipped to failure, {} back", r.down.len(), r.up.len())
                    } else {
                        String::new()
                    }
                )
            })
            .collect();
        out.extend(self.other_failures.iter().cloned());
        out
    }

    /// Rows significantly better than the baseline.
    pub fn improvements(&self) -> Vec<&Row> {
        self.scenes
            .iter()
            .chain(std::iter::once(&self.overall))
            .filter(|r| r.improved())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_binomial_is_the_term_by_term_one_and_the_bisection_the_scan() {
        // The sum as it was written before the table: each ln k! summed afresh.
        let ln_fact = |m: usize| (1..=m).map(|i| (i as f64).ln()).sum::<f64>();
        let slow = |k: usize, n: usize, p: f64| {
            (k..=n)
                .map(|i| {
                    let c = ln_fact(n) - ln_fact(i) - ln_fact(n - i);
                    (c + i as f64 * p.ln() + (n - i) as f64 * (1.0 - p).ln()).exp()
                })
                .sum::<f64>()
                .min(1.0)
        };
        for (k, n, p) in [(5, 40, 0.1), (1, 7, 0.5), (30, 300, 0.07), (3, 3, 0.9)] {
            assert_eq!(binomial_upper(k, n, p).to_bits(), slow(k, n, p).to_bits());
        }
        for drop in [0.05, 0.1, 0.3] {
            let scan = (2..=5_000).find(|&n| power_paired(n, drop, REGRESSION_LEVEL) >= POWER);
            assert_eq!(trials_needed(0.9, drop).1, scan, "drop {drop}");
        }
    }

    #[test]
    fn mcnemar_matches_hand_counts() {
        // 7 flips down, none back: (1/2)^7.
        assert!((mcnemar_p(7, 0) - 1.0 / 128.0).abs() < 1e-15);
        // 7 down, 1 back: P(X >= 7 | n = 8) = (C(8,7) + C(8,8)) / 256 = 9/256.
        assert!((mcnemar_p(7, 1) - 9.0 / 256.0).abs() < 1e-12);
        assert_eq!(mcnemar_p(0, 0), 1.0);
        assert_eq!(paired_flips_needed(50, 0.01), Some(7));
        assert_eq!(paired_flips_needed(6, 0.01), None);
    }

    #[test]
    fn trials_needed_match_the_closed_form() {
        // Fleiss, Levin and Paik eq. 4.14 (no continuity correction), alpha 0.01 one-sided
        // (z = 2.3263), power 0.8 (z = 0.8416):
        // 0.9 -> 0.6: pbar 0.75; (2.3263 sqrt(2 x 0.75 x 0.25) + 0.8416 sqrt(0.09 + 0.24))^2 / 0.09
        //   = (1.42456 + 0.48347)^2 / 0.09 = 40.45 -> 41 a side.
        // 0.5 -> 0.2: pbar 0.35; (2.3263 sqrt(0.455) + 0.8416 sqrt(0.41))^2 / 0.09
        //   = (1.56917 + 0.53889)^2 / 0.09 = 49.38 -> 50.
        assert_eq!(trials_needed(0.9, 0.3).0, Some(41));
        assert_eq!(trials_needed(0.5, 0.3).0, Some(50));
        assert!((normal_quantile_upper(0.01) - 2.326_348).abs() < 1e-5);
        // Paired: 7 flips needed; P(Binomial(n, 0.3) >= 7) first reaches 0.8 at n = 29
        // (P = 0.8120; at 28 it is 0.7798).
        assert_eq!(trials_needed(0.9, 0.3).1, Some(29));
    }
}
