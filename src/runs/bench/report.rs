//! A scenario run's report: grasp success (successes / attempts) and clearance (objects the
//! gripper removed / objects placed) with Wilson 95% intervals, attempts per cleared object, the
//! outcome counts, per object and per kind for isolated; its Markdown, JUnit and console forms;
//! every attempt's key and outcome; and the gate against a baseline report (a one-sided
//! two-proportion test at [`crate::util::stats::REGRESSION_LEVEL`] on success and on clearance,
//! and attempt by attempt when the run is an exact rerun of the baseline: [`super::exact`]).

use super::Scenario;
use super::exact::{BaselineAttempts, BenchAttempt, compare};
use super::results::RoundRecord;
use crate::grasp::outcome::OutcomeKind;
use crate::runs::exact::Exact;
use crate::runs::machine::{Machine, Recorded};
use crate::util::error::{Error, Result};
use crate::util::stats::{REGRESSION_LEVEL, p_value_below, wilson_95};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Successes of a number of tries, with the rate and its Wilson 95% interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// Successes.
    pub k: usize,
    /// Tries.
    pub n: usize,
    /// k / n (0 when n is 0).
    pub rate: f64,
    /// Wilson 95% interval.
    pub ci95: [f64; 2],
}

impl Rate {
    /// `k` of `n`.
    pub fn new(k: usize, n: usize) -> Self {
        Self {
            k,
            n,
            rate: if n == 0 { 0.0 } else { k as f64 / n as f64 },
            ci95: wilson_95(k, n),
        }
    }

    /// What is wrong with a rate read from a file (`k` above `n`, a `rate` that is not `k / n`),
    /// for the error naming `what`.
    fn check(&self, what: &str) -> std::result::Result<(), String> {
        let expected = Self::new(self.k, self.n).rate;
        if self.k > self.n || (self.rate - expected).abs() > 1e-9 {
            return Err(format!(
                "{what}: {} successes of {} tries at a rate of {}: successes must not exceed tries and the rate must be their ratio",
                self.k, self.n, self.rate
            ));
        }
        Ok(())
    }

    /// `62.5% [40.9, 80.0] (10/16)`.
    pub fn text(&self) -> String {
        format!(
            "{:.1}% [{:.1}, {:.1}] ({}/{})",
            100.0 * self.rate,
            100.0 * self.ci95[0],
            100.0 * self.ci95[1],
            self.k,
            self.n
        )
    }
}

/// Isolated: one object's or one kind's tries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupRow {
    /// The object's name, or the kind.
    pub name: String,
    /// Its grasp success.
    pub success: Rate,
}

/// The report of one scenario run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioReport {
    /// The scenario.
    pub scenario: Scenario,
    /// The predictor's name.
    pub predictor: String,
    /// The benchmark rules preset (absent in reports written before presets: `simgrasp`).
    #[serde(default)]
    pub protocol: super::Protocol,
    /// The gripper's URDF robot name (absent in reports written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<String>,
    /// Rounds reported.
    pub rounds: usize,
    /// Grasp success: successful attempts of all attempts.
    pub success: Rate,
    /// Packed and pile: objects the gripper removed (alone or two at once) of the objects
    /// placed; none for isolated, whose tries start afresh.
    pub clearance: Option<Rate>,
    /// Attempts per object removed (none when nothing was).
    pub attempts_per_cleared_object: Option<f64>,
    /// Rounds that ended with the table clear.
    pub rounds_cleared: usize,
    /// Attempts by outcome.
    pub outcomes: BTreeMap<String, usize>,
    /// Objects that ended off the table.
    pub fell_off: usize,
    /// Isolated: each object's success, in library order.
    pub per_object: Vec<GroupRow>,
    /// Isolated: each kind's success, by kind.
    pub per_kind: Vec<GroupRow>,
    /// The predicted widths against the objects' and the clamped openings (absent when no
    /// attempt carries them: records written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<crate::grasp::WidthError>,
    /// Every attempt, by round and attempt (absent in reports written before 2026-12-24: such a
    /// baseline is compared by its rates alone).
    #[serde(default)]
    pub attempts: Vec<BenchAttempt>,
    /// Why and by which simgrasp this report was recorded as a baseline (`--write-baseline`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded: Option<Recorded>,
}

impl ScenarioReport {
    /// The report of `records` (one run's rounds, any order); `scenario` names the run when
    /// there are no records.
    pub fn new(scenario: Scenario, records: &[RoundRecord]) -> Self {
        let attempts: Vec<_> = records.iter().flat_map(|r| &r.outcome.attempts).collect();
        let successes = attempts.iter().filter(|a| a.success).count();
        let placed: usize = records.iter().map(|r| r.outcome.objects.len()).sum();
        let removed: usize = attempts.iter().map(|a| a.lifted.len()).sum();
        let mut outcomes: BTreeMap<String, usize> = OutcomeKind::ALL
            .iter()
            .map(|k| (k.as_str().to_string(), 0))
            .collect();
        for a in &attempts {
            *outcomes.entry(a.outcome.as_str().to_string()).or_default() += 1;
        }
        let isolated = scenario == Scenario::Isolated;
        let mut per_object = Vec::new();
        let mut by_kind: BTreeMap<String, (usize, usize)> = BTreeMap::new();
        if isolated {
            let mut sorted: Vec<&RoundRecord> = records.iter().collect();
            sorted.sort_by_key(|r| r.round);
            for r in sorted {
                let k = r.outcome.attempts.iter().filter(|a| a.success).count();
                let n = r.outcome.attempts.len();
                per_object.push(GroupRow {
                    name: r.outcome.objects.join(", "),
                    success: Rate::new(k, n),
                });
                for kind in &r.outcome.kinds {
                    let e = by_kind.entry(kind.clone()).or_default();
                    e.0 += k;
                    e.1 += n;
                }
            }
        }
        Self {
            scenario,
            predictor: records
                .first()
                .map_or_else(String::new, |r| r.predictor.clone()),
            protocol: records
                .first()
                .map_or(super::Protocol::Simgrasp, |r| r.settings.protocol),
            gripper: records.first().and_then(|r| r.gripper.clone()),
            rounds: records.len(),
            success: Rate::new(successes, attempts.len()),
            clearance: (!isolated).then(|| Rate::new(removed, placed)),
            attempts_per_cleared_object: (!isolated && removed > 0)
                .then(|| attempts.len() as f64 / removed as f64),
            rounds_cleared: records
                .iter()
                .filter(|r| r.outcome.ended == super::RoundEnd::Cleared)
                .count(),
            outcomes,
            fell_off: attempts.iter().map(|a| a.fell_off.len()).sum::<usize>()
                + records
                    .iter()
                    .map(|r| r.outcome.fell_off_placing.len())
                    .sum::<usize>(),
            per_object,
            per_kind: by_kind
                .into_iter()
                .map(|(name, (k, n))| GroupRow {
                    name,
                    success: Rate::new(k, n),
                })
                .collect(),
            width: {
                let w = crate::grasp::WidthError::of(attempts.iter().map(|a| a.opening.as_ref()));
                (w.attempts > 0).then_some(w)
            },
            attempts: attempt_keys(records),
            recorded: None,
        }
    }

    /// Reads a report written with `--json` (a baseline).
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let report: Self = serde_json::from_str(&text).map_err(|e| {
            Error::dataset(
                path,
                format!(
                    "not a `simgrasp bench --json` report: {e} (line {})",
                    e.line()
                ),
            )
        })?;
        let rows = (report.per_object.iter()).chain(&report.per_kind);
        let rates = [
            ("success", Some(&report.success)),
            ("clearance", report.clearance.as_ref()),
        ];
        let rates = rates
            .into_iter()
            .filter_map(|(what, r)| Some((what.to_string(), r?)));
        let rates = rates.chain(rows.map(|g| (format!("`{}` success", g.name), &g.success)));
        for (what, rate) in rates {
            rate.check(&what)
                .map_err(|message| Error::dataset(path, message))?;
        }
        Ok(report)
    }

    /// `success 12, dropped 3`: the outcomes that occurred, with their counts.
    fn outcome_counts(&self) -> String {
        let counts: Vec<String> = self
            .outcomes
            .iter()
            .filter(|(_, n)| **n > 0)
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        counts.join(", ")
    }

    /// The console summary.
    pub fn text(&self) -> String {
        let mut t = format!(
            "{} with {} ({} rules, gripper {}): {} rounds\n  grasp success {}\n",
            self.scenario.as_str(),
            self.predictor,
            self.protocol.as_str(),
            self.gripper.as_deref().unwrap_or("not recorded"),
            self.rounds,
            self.success.text()
        );
        if let Some(c) = &self.clearance {
            let _ = writeln!(
                t,
                "  clearance {} ({} of {} rounds cleared; {} attempts per object removed)",
                c.text(),
                self.rounds_cleared,
                self.rounds,
                self.attempts_per_cleared_object
                    .map_or("no".into(), |a| format!("{a:.2}"))
            );
        }
        let _ = writeln!(t, "  outcomes: {}", self.outcome_counts());
        if let Some(w) = &self.width {
            let _ = writeln!(t, "  {}", w.text());
        }
        if self.fell_off > 0 {
            let _ = writeln!(t, "  objects off the table: {}", self.fell_off);
        }
        for row in &self.per_kind {
            let _ = writeln!(t, "  {:<14} {}", row.name, row.success.text());
        }
        t
    }

    /// The Markdown table (with the gate's verdict when given).
    pub fn markdown(&self, gate: Option<&ScenarioGate>) -> String {
        let mut t = format!(
            "### `{}` with `{}` ({} rounds)\n\n| measure | now | 95% interval |{}\n|---|---|---|{}\n",
            self.scenario.as_str(),
            self.predictor,
            self.rounds,
            if gate.is_some() {
                " baseline | p (worse) |"
            } else {
                ""
            },
            if gate.is_some() { "---|---|" } else { "" }
        );
        let mut row = |name: &str, rate: &Rate, check: Option<&GateCheck>| {
            let _ = write!(
                t,
                "| {name} | {:.1}% ({}/{}) | {:.1}-{:.1}% |",
                100.0 * rate.rate,
                rate.k,
                rate.n,
                100.0 * rate.ci95[0],
                100.0 * rate.ci95[1]
            );
            if let Some(c) = check {
                let _ = write!(
                    t,
                    " {:.1}% ({}/{}) | {:.4}{} |",
                    100.0 * c.baseline.rate,
                    c.baseline.k,
                    c.baseline.n,
                    c.p_worse,
                    if c.regressed { " **regressed**" } else { "" }
                );
            }
            t.push('\n');
        };
        row("grasp success", &self.success, gate.map(|g| &g.checks[0]));
        if let Some(c) = &self.clearance {
            row("clearance", c, gate.and_then(|g| g.checks.get(1)));
        }
        let _ = writeln!(t, "\nOutcomes: {}.", self.outcome_counts());
        if let Some(g) = gate {
            let _ = writeln!(
                t,
                "\n{}",
                g.exact.line("attempt(s)", super::exact::COMPARED)
            );
            for f in g.exact.failures() {
                let _ = writeln!(t, "\n**Regression** {f}");
            }
        }
        if !self.per_kind.is_empty() {
            t.push_str("\n| kind | grasp success |\n|---|---|\n");
            for r in &self.per_kind {
                let _ = writeln!(t, "| {} | {} |", r.name, r.success.text());
            }
        }
        t
    }

    /// JUnit XML: one test case per measure, failed when it regressed against the baseline.
    pub fn junit(&self, gate: Option<&ScenarioGate>) -> String {
        let checks = gate.map_or(&[][..], |g| g.checks.as_slice());
        let mut cases = String::new();
        let mut failures = 0;
        let measures = [
            Some(("grasp_success", self.success)),
            self.clearance.map(|c| ("clearance", c)),
        ];
        for (i, (name, rate)) in measures.into_iter().flatten().enumerate() {
            let _ = write!(
                cases,
                "    <testcase classname=\"simgrasp.bench.{}\" name=\"{name}\">",
                self.scenario.as_str()
            );
            match checks.get(i) {
                Some(c) if c.regressed => {
                    failures += 1;
                    let _ = write!(
                        cases,
                        "<failure message=\"{name} {:.1}% ({}/{}) is below the baseline's {:.1}% ({}/{}), p = {:.4}\"/>",
                        100.0 * rate.rate,
                        rate.k,
                        rate.n,
                        100.0 * c.baseline.rate,
                        c.baseline.k,
                        c.baseline.n,
                        c.p_worse
                    );
                }
                _ => {
                    let _ = write!(
                        cases,
                        "<system-out>{name} {:.1}% ({}/{})</system-out>",
                        100.0 * rate.rate,
                        rate.k,
                        rate.n
                    );
                }
            }
            cases.push_str("</testcase>\n");
        }
        if let Some(exact) = gate.map(|g| &g.exact).filter(|e| e.applies) {
            let _ = write!(
                cases,
                "    <testcase classname=\"simgrasp.bench.{}\" name=\"exact_rerun\">",
                self.scenario.as_str()
            );
            if exact.changes.is_empty() {
                let _ = write!(
                    cases,
                    "<system-out>{}</system-out>",
                    crate::util::markup::escape(&exact.line("attempt(s)", super::exact::COMPARED))
                );
            } else {
                failures += 1;
                let listed: Vec<String> = exact.failures().collect();
                let _ = write!(
                    cases,
                    "<failure message=\"{} attempt(s) changed in an exact rerun\">{}</failure>",
                    exact.changes.len(),
                    crate::util::markup::escape(&listed.join("\n"))
                );
            }
            cases.push_str("</testcase>\n");
        }
        let count = cases.matches("<testcase").count();
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n  <testsuite name=\"simgrasp bench {}\" tests=\"{count}\" failures=\"{failures}\">\n{cases}  </testsuite>\n</testsuites>\n",
            self.scenario.as_str()
        )
    }
}

/// Every attempt of `records`, by round and attempt.
fn attempt_keys(records: &[RoundRecord]) -> Vec<BenchAttempt> {
    let mut all: Vec<BenchAttempt> = (records.iter())
        .flat_map(|r| {
            (r.outcome.attempts.iter().enumerate()).map(|(i, a)| BenchAttempt {
                round: r.round,
                seed: r.seed,
                attempt: i,
                outcome: a.outcome,
                success: a.success,
                target: a.target.clone(),
                lifted: a.lifted.clone(),
                grasp: a.grasp,
                settings_hash: r.settings_hash.clone(),
                hash_but_weights: Some(r.settings.hash_but_weights()),
                predictor: r.settings.predictor.clone(),
            })
        })
        .collect();
    all.sort_by_key(|a| (a.round, a.attempt));
    all
}

/// One measure against its baseline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GateCheck {
    /// `grasp_success` or `clearance`.
    pub measure: String,
    /// The baseline's figure.
    pub baseline: Rate,
    /// This run's.
    pub now: Rate,
    /// One-sided p-value that this run's rate is below the baseline's.
    pub p_worse: f64,
    /// `p_worse` below [`REGRESSION_LEVEL`].
    pub regressed: bool,
}

/// The gate: each measure against the baseline's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioGate {
    /// Grasp success first, then clearance (packed and pile).
    pub checks: Vec<GateCheck>,
    /// The attempt-by-attempt comparison of an exact rerun, or why this run is not one: any
    /// change fails.
    pub exact: Exact,
}

impl ScenarioGate {
    /// Whether any measure regressed, or an exact rerun changed an attempt.
    pub fn regressed(&self) -> bool {
        self.checks.iter().any(|c| c.regressed) || !self.exact.changes.is_empty()
    }
}

/// Compares `now`, run on `machine` (none for a merge), with `baseline` (read from `path`, named
/// in the error when it reports another scenario).
pub fn gate(
    now: &ScenarioReport,
    baseline: &ScenarioReport,
    path: &Path,
    machine: Option<&Machine>,
) -> Result<ScenarioGate> {
    if now.scenario != baseline.scenario {
        return Err(Error::dataset(
            path,
            format!(
                "reports the {} scenario, this run is {}: compare a scenario with its own baseline",
                baseline.scenario.as_str(),
                now.scenario.as_str()
            ),
        ));
    }
    let check = |measure: &str, now: Rate, base: Rate| {
        let p = p_value_below(now.k, now.n, base.k, base.n);
        GateCheck {
            measure: measure.into(),
            baseline: base,
            now,
            p_worse: p,
            regressed: p < REGRESSION_LEVEL,
        }
    };
    let mut checks = vec![check("grasp_success", now.success, baseline.success)];
    if let (Some(n), Some(b)) = (now.clearance, baseline.clearance) {
        checks.push(check("clearance", n, b));
    }
    Ok(ScenarioGate {
        checks,
        exact: compare(
            &now.attempts,
            BaselineAttempts {
                attempts: &baseline.attempts,
                recorded: baseline.recorded.as_ref(),
            },
            machine,
        ),
    })
}
