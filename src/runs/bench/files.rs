//! The report files of a `bench` run (or of a `merge` of its shards): which ones to write, the
//! baseline they are checked against, and writing them ([`BenchReportFiles`], a `clap::Args` group
//! that `bench` flattens and `merge` fills from its own flags).

use super::Scenario;
use super::report::{ScenarioGate, ScenarioReport, gate};
use super::results::RoundRecord;
use crate::runs::machine::{Machine, Recorded};
use crate::util::error::Result;
use crate::util::fsutil::{write_atomic, write_json};
use std::path::{Path, PathBuf};

/// The report files of `bench`, and of `merge` given bench results.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct BenchReportFiles {
    /// Write the report as JSON (usable later as --baseline).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write JUnit XML: one test case per measure (failed when it regressed).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write the Markdown table.
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// A previous `bench --json` (or --write-baseline) report of the same scenario: exit 1 when
    /// grasp success or clearance is significantly below it (one-sided two-proportion test,
    /// p < 0.01), or, when this run is an exact rerun of it, any attempt changed (docs/bench.md).
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
    /// Record this run's report as a baseline, with the simgrasp version, this machine and
    /// --reason.
    #[arg(long, value_name = "FILE", requires = "reason")]
    pub write_baseline: Option<PathBuf>,
    /// Why the baseline is recorded (kept in it).
    #[arg(long, value_name = "TEXT")]
    pub reason: Option<String>,
}

/// A baseline report and the file it came from.
pub type Baseline = (PathBuf, ScenarioReport);

impl BenchReportFiles {
    /// Adds the baseline read and the report files written to `plan`.
    pub fn plan(&self, plan: &mut crate::util::distinct::PathPlan) {
        plan.reads("--baseline", self.baseline.as_deref())
            .writes("--json", self.json.as_deref())
            .writes("--junit", self.junit.as_deref())
            .writes("--markdown", self.markdown.as_deref())
            .writes("--write-baseline", self.write_baseline.as_deref());
    }

    /// Reads the baseline, before anything runs (the command's path plan,
    /// [`BenchReportFiles::plan`], has checked every file first).
    pub fn read_baseline(&self) -> Result<Option<Baseline>> {
        self.baseline
            .as_deref()
            .map(|path| Ok((path.to_path_buf(), ScenarioReport::read(path)?)))
            .transpose()
    }

    /// Refuses a baseline of another scenario before any round runs (the gate would refuse it at
    /// the end).
    pub fn check_scenario(baseline: Option<&Baseline>, scenario: Scenario) -> Result<()> {
        if let Some((path, base)) = baseline {
            gate(&ScenarioReport::new(scenario, &[]), base, path, None)?;
        }
        Ok(())
    }

    /// The report of `records`, run on `machine` (none for a merge), and its verdict against the
    /// baseline, the files asked for written; `note`, when given, opens the Markdown (a partial
    /// merge says so there).
    pub fn write(
        &self,
        scenario: Scenario,
        records: &[RoundRecord],
        baseline: Option<&Baseline>,
        machine: Option<&Machine>,
        note: Option<&str>,
    ) -> Result<(ScenarioReport, Option<ScenarioGate>)> {
        let report = ScenarioReport::new(scenario, records);
        let verdict = baseline
            .map(|(path, base)| gate(&report, base, path, machine))
            .transpose()?;
        if let Some(path) = &self.json {
            write_json(path, &report)?;
        }
        if let Some(path) = &self.write_baseline {
            let recorded = ScenarioReport {
                recorded: Some(Recorded::now(self.reason.as_deref(), machine)),
                ..report.clone()
            };
            write_json(path, &recorded)?;
        }
        if let Some(path) = &self.markdown {
            let body = report.markdown(verdict.as_ref());
            let text = match note {
                Some(note) => format!("{note}\n\n{body}"),
                None => body,
            };
            write_atomic(path, text.as_bytes())?;
        }
        if let Some(path) = &self.junit {
            write_atomic(path, report.junit(verdict.as_ref()).as_bytes())?;
        }
        Ok((report, verdict))
    }
}

impl ScenarioGate {
    /// One line per check against the baseline: the measure, now and then, the p-value, and
    /// whether it regressed; then whether the run is an exact rerun and every attempt it changed.
    pub fn text(&self) -> String {
        let checks = self.checks.iter().map(|c| {
            format!(
                "  {} against the baseline: {:.1}% now, {:.1}% then (p = {:.4}){}\n",
                c.measure,
                100.0 * c.now.rate,
                100.0 * c.baseline.rate,
                c.p_worse,
                if c.regressed { ": REGRESSED" } else { "" }
            )
        });
        let exact = std::iter::once(format!(
            "  {}\n",
            self.exact.line("attempt(s)", super::exact::COMPARED)
        ));
        let changes = self.exact.failures().map(|f| format!("  {f}: REGRESSED\n"));
        checks.chain(exact).chain(changes).collect()
    }
}

/// Whether `path` names a `bench` results file (its first record is a round record), for
/// `merge` to tell them from batch results; only the first non-blank line is read.
pub fn is_bench_results(path: &Path) -> bool {
    use std::io::BufRead;
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    std::io::BufReader::new(file)
        .lines()
        .map_while(std::result::Result::ok)
        .find(|l| !l.trim().is_empty())
        .and_then(|l| serde_json::from_str::<serde_json::Value>(&l).ok())
        .is_some_and(|v| v.get("round").is_some() && v.get("settings_hash").is_some())
}
