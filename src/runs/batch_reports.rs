//! The report files of a batch run (or of a `merge` of its shards): which ones to write, what they
//! read besides the results (a baseline, a rival predictor's report, the scenes' ceilings), and
//! writing them. One flag group ([`ReportFiles`], a `clap::Args`) that `batch` and `merge` both
//! flatten into their flags.

use super::batch::{
    BatchReport, Claim, Gate, TrialMedia, TrialRecord, claim, gate, html_report, success_chart,
};
use crate::runs::machine::{Machine, Recorded};
use crate::util::error::Result;
use crate::util::fsutil::{png_bytes, write_atomic, write_json, write_png};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

/// The report files of a batch, as `batch` and `merge` take them.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ReportFiles {
    /// Write the report as JSON (usable later as --baseline).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write JUnit XML, one test case per scene (failed when the scene regressed).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write the Markdown table (for a pull-request comment).
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// A previous --json (or --write-baseline) report: exit 1 when a scene, the overall rate, the
    /// mean lift or slip is significantly worse than it, or a scene is missing on either side
    /// (trial by trial when the trials are the same; see docs/batch.md).
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
    /// Record this run's report as a baseline, with the simgrasp version and --reason.
    #[arg(long, value_name = "FILE", requires = "reason")]
    pub write_baseline: Option<PathBuf>,
    /// Why the baseline is recorded (kept in it).
    #[arg(long, value_name = "TEXT")]
    pub reason: Option<String>,
    /// Another predictor's `--json` report of the same trials: exit 1 unless this run lifts more
    /// often by at least --margin, paired trial by trial (one-sided McNemar, p < 0.01; see
    /// docs/batch.md#claims).
    #[arg(long, value_name = "FILE")]
    pub must_beat: Option<PathBuf>,
    /// How far this run's success rate must be above --must-beat's (a fraction: 0.05 is 5 points).
    #[arg(long, value_name = "FRACTION", requires = "must_beat", default_value_t = 0.0, value_parser = crate::util::fraction::parse_fraction)]
    pub margin: f64,
    /// Draw the success rate by scene as a PNG, one bar per predictor in the results (and the
    /// ceiling's, with --ceiling).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// A `simgrasp ceiling --json` report: show each scene's ceiling beside its success rate.
    #[arg(long, value_name = "FILE")]
    pub ceiling: Option<PathBuf>,
    /// Write one self-contained HTML page: the summary with intervals and ceilings, success by
    /// scene and predictor, the outcomes, and every failed trial with its reason, its input image
    /// with the rectangle and its replay (see docs/replays.md).
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
}

/// What the reports read besides the results: read, and every output path checked, before any
/// trial runs, so a bad path costs nothing.
#[derive(Debug, Clone, Default)]
pub struct ReportInputs {
    /// The `--baseline` report.
    pub baseline: Option<BatchReport>,
    /// The `--must-beat` report and its file.
    pub rival: Option<(PathBuf, BatchReport)>,
    /// Each scene's ceiling, from `--ceiling`.
    pub ceilings: Option<BTreeMap<String, f64>>,
    /// A line the Markdown report opens with (a `merge --partial` says in it what is missing).
    pub note: Option<String>,
    /// The machine the trials ran on, when this process ran them (a batch; a merge cannot
    /// know): recorded with `--write-baseline`, and matched against a baseline's for an exact
    /// comparison.
    pub machine: Option<Machine>,
}

/// The reports of one set of records, written but for the HTML page (which waits for the media).
#[derive(Debug, Clone)]
pub struct WrittenReports {
    /// The report.
    pub report: BatchReport,
    /// The baseline's verdict, with a baseline.
    pub gate: Option<Gate>,
    /// The claim's verdict, with `--must-beat`.
    pub claim: Option<Claim>,
    /// The Markdown table (printed by `batch`).
    pub markdown: String,
}

impl WrittenReports {
    /// Why the run fails its baseline or its `--must-beat` claim, one line per failure (empty
    /// without either, or when it passes both).
    pub fn failures(&self) -> Vec<String> {
        let mut failures = self.gate.as_ref().map_or_else(Vec::new, Gate::failures);
        failures.extend(
            (self.claim.iter())
                .filter(|c| !c.holds)
                .map(|c| format!("the claim over --must-beat: {}", c.line())),
        );
        failures
    }
}

impl ReportFiles {
    /// Adds the report files read (`--baseline`, `--ceiling`) and written to `plan`.
    pub fn plan(&self, plan: &mut crate::util::distinct::PathPlan) {
        plan.reads("--baseline", self.baseline.as_deref())
            .reads("--must-beat", self.must_beat.as_deref())
            .reads("--ceiling", self.ceiling.as_deref())
            .writes("--json", self.json.as_deref())
            .writes("--junit", self.junit.as_deref())
            .writes("--markdown", self.markdown.as_deref())
            .writes("--plot", self.plot.as_deref())
            .writes("--write-baseline", self.write_baseline.as_deref())
            .writes("--html", self.html.as_deref());
    }

    /// The flags given, as `--name`s (for a command that takes only some of them).
    pub fn given(&self) -> Vec<&'static str> {
        let flags = [
            (self.json.is_some(), "--json"),
            (self.junit.is_some(), "--junit"),
            (self.markdown.is_some(), "--markdown"),
            (self.baseline.is_some(), "--baseline"),
            (self.write_baseline.is_some(), "--write-baseline"),
            (self.must_beat.is_some(), "--must-beat"),
            (self.plot.is_some(), "--plot"),
            (self.ceiling.is_some(), "--ceiling"),
            (self.html.is_some(), "--html"),
        ];
        flags
            .into_iter()
            .filter_map(|(given, name)| given.then_some(name))
            .collect()
    }

    /// Reads the baseline and the ceilings (the command's path plan, [`ReportFiles::plan`], has
    /// checked every file first).
    pub fn read_inputs(&self) -> Result<ReportInputs> {
        Ok(ReportInputs {
            baseline: self
                .baseline
                .as_deref()
                .map(BatchReport::read)
                .transpose()?,
            rival: (self.must_beat.as_deref())
                .map(|p| BatchReport::read(p).map(|r| (p.to_path_buf(), r)))
                .transpose()?,
            ceilings: match &self.ceiling {
                Some(path) => Some(super::ceiling::CeilingReport::read(path)?.by_scene()),
                None => None,
            },
            note: None,
            machine: None,
        })
    }

    /// The report of `records` with its verdict against the baseline, and every file asked for
    /// written except the HTML page ([`ReportFiles::write_html`]).
    pub fn write(&self, records: &[TrialRecord], inputs: &ReportInputs) -> Result<WrittenReports> {
        let mut report = BatchReport::new(records);
        if let Some(c) = &inputs.ceilings {
            report = report.with_ceilings(c);
        }
        let gate = inputs
            .baseline
            .as_ref()
            .map(|b| gate(&report, b, inputs.machine.as_ref()));
        let claim = (inputs.rival.as_ref())
            .map(|(path, rival)| claim(&report, rival, path, self.margin))
            .transpose()?;
        let mut markdown = report.markdown(gate.as_ref());
        if let Some(note) = &inputs.note {
            markdown = format!("{note}\n\n{markdown}");
        }
        if let Some(c) = &claim {
            markdown.push_str(&format!("\n{}\n", c.line()));
        }
        if let Some(path) = &self.json {
            write_json(path, &report)?;
        }
        if let Some(path) = &self.write_baseline {
            let recorded = BatchReport {
                recorded: Some(Recorded::now(
                    self.reason.as_deref(),
                    inputs.machine.as_ref(),
                )),
                ..report.clone()
            };
            write_json(path, &recorded)?;
        }
        if let Some(path) = &self.junit {
            write_atomic(path, report.junit(gate.as_ref()).as_bytes())?;
        }
        if let Some(path) = &self.markdown {
            write_atomic(path, markdown.as_bytes())?;
        }
        if let Some(path) = &self.plot {
            write_png(path, &success_chart(records, inputs.ceilings.as_ref())?)?;
        }
        Ok(WrittenReports {
            report,
            gate,
            claim,
            markdown,
        })
    }

    /// Writes `--html` (when given) with the trials' `media` by stem; the page's size in bytes.
    pub fn write_html(
        &self,
        written: &WrittenReports,
        records: &[TrialRecord],
        inputs: &ReportInputs,
        media: &HashMap<String, TrialMedia>,
    ) -> Result<Option<usize>> {
        let Some(path) = &self.html else {
            return Ok(None);
        };
        let chart = png_bytes(&success_chart(records, inputs.ceilings.as_ref())?)?;
        let page = html_report(
            "simgrasp batch report",
            &written.report,
            records,
            &chart,
            media,
        );
        write_atomic(path, page.as_bytes())?;
        Ok(Some(page.len()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn given_names_exactly_the_flags_set() {
        let files = ReportFiles {
            junit: Some("a.xml".into()),
            ceiling: Some("c.json".into()),
            ..Default::default()
        };
        assert_eq!(files.given(), vec!["--junit", "--ceiling"]);
        assert!(ReportFiles::default().given().is_empty());
    }
}
