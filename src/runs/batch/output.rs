//! The report's text forms: a Markdown table (with the gate's comparison when there is a
//! baseline) for a pull-request comment, and JUnit XML (a test case per scene and one for the
//! whole report) for CI.

use super::gate::{Flip, Gate, Row, Test};
use super::report::BatchReport;
use crate::util::measured::show_mean;
use std::fmt::Write as _;

impl BatchReport {
    /// A Markdown table, and the gate's comparison when there is one.
    pub fn markdown(&self, gate: Option<&Gate>) -> String {
        let regressed = |scene: &str| {
            gate.is_some_and(|g| {
                g.scenes
                    .iter()
                    .chain(std::iter::once(&g.overall))
                    .any(|r| r.scene == scene && r.regressed())
            })
        };
        let with_ceiling = self.scenes.iter().any(|s| s.ceiling.is_some());
        let mut t = if with_ceiling {
            String::from(
                "| scene | trials | success | ceiling | 95% interval | outcomes | mean lift |\n|---|---|---|---|---|---|---|\n",
            )
        } else {
            String::from(
                "| scene | trials | success | 95% interval | outcomes | mean lift |\n|---|---|---|---|---|---|\n",
            )
        };
        for s in self.scenes.iter().chain(std::iter::once(&self.overall)) {
            let outcomes: Vec<String> =
                s.outcomes.iter().map(|(k, v)| format!("{k} {v}")).collect();
            let flag = if regressed(&s.scene) {
                " (regressed)"
            } else {
                ""
            };
            let ceiling = if with_ceiling {
                s.ceiling
                    .map_or_else(|| " - |".to_string(), |c| format!(" {:.0}% |", 100.0 * c))
            } else {
                String::new()
            };
            let _ = writeln!(
                t,
                "| {}{flag} | {} | {:.1}% |{ceiling} {:.1}-{:.1}% | {} | {} |",
                s.scene,
                s.trials,
                100.0 * s.success_rate,
                100.0 * s.wilson_95[0],
                100.0 * s.wilson_95[1],
                outcomes.join(", "),
                show_mean(s.mean_lift_m, s.lift_measured, s.trials, 1.0, 3, " m")
            );
        }
        if let Some(w) = &self.overall.width {
            let _ = writeln!(t, "\nAll trials' {}.", w.text());
        }
        if let Some(g) = gate {
            t.push_str(&g.markdown());
        }
        t
    }

    /// JUnit XML: one test case per scene, failed when the scene regressed, and one for the
    /// whole report (the overall rate, the mean lift and slip, scenes missing on a side).
    pub fn junit(&self, gate: Option<&Gate>) -> String {
        let rows: Vec<&Row> = gate.map_or_else(Vec::new, |g| g.scenes.iter().collect());
        let overall_failures: Vec<String> = gate.map_or_else(Vec::new, |g| {
            let mut f = g.other_failures.clone();
            if g.overall.regressed() {
                f.insert(
                    0,
                    format!(
                        "overall: {} of {} vs {} of {} (p = {:.4})",
                        g.overall.now.0,
                        g.overall.now.1,
                        g.overall.baseline.0,
                        g.overall.baseline.1,
                        g.overall.p_drop
                    ),
                );
            }
            f
        });
        let failed_scenes = rows.iter().filter(|r| r.regressed()).count();
        let esc = crate::util::markup::escape;
        let mut x = format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"simgrasp batch\" tests=\"{}\" failures=\"{}\">\n",
            self.scenes.len() + 1,
            failed_scenes + usize::from(!overall_failures.is_empty())
        );
        for s in &self.scenes {
            let _ = write!(
                x,
                "  <testcase classname=\"simgrasp.batch\" name=\"{}\">",
                esc(&s.scene)
            );
            if let Some(r) = rows.iter().find(|r| r.scene == s.scene && r.regressed()) {
                let _ = write!(
                    x,
                    "<failure message=\"{} of {} vs baseline {} of {} ({:?} test, p = {:.4})\"/>",
                    r.now.0, r.now.1, r.baseline.0, r.baseline.1, r.test, r.p_drop
                );
            }
            let _ = writeln!(
                x,
                "<system-out>{} of {} succeeded ({:.1}%, 95% interval {:.1}-{:.1}%)</system-out></testcase>",
                s.successes,
                s.trials,
                100.0 * s.success_rate,
                100.0 * s.wilson_95[0],
                100.0 * s.wilson_95[1]
            );
        }
        let _ = write!(
            x,
            "  <testcase classname=\"simgrasp.batch\" name=\"whole report\">"
        );
        if !overall_failures.is_empty() {
            let _ = write!(
                x,
                "<failure message=\"{}\"/>",
                esc(&overall_failures.join("; "))
            );
        }
        let _ = writeln!(
            x,
            "<system-out>{} of {} succeeded overall</system-out></testcase>",
            self.overall.successes, self.overall.trials
        );
        x.push_str("</testsuite>\n");
        x
    }
}

impl Gate {
    /// The comparison as Markdown: a row per scene and overall, the flips, the verdict.
    pub fn markdown(&self) -> String {
        let mut t = String::from(
            "\n| vs baseline | test | now | baseline | flips down / up | p (drop) | detects with 80% power | verdict |\n|---|---|---|---|---|---|---|---|\n",
        );
        for r in self.scenes.iter().chain(std::iter::once(&self.overall)) {
            let verdict = if r.regressed() {
                "**regressed**"
            } else if r.improved() {
                "improved"
            } else {
                "ok"
            };
            let flips = match r.test {
                Test::Paired => format!("{} / {}", r.down.len(), r.up.len()),
                Test::Unpaired => "-".into(),
            };
            let _ = writeln!(
                t,
                "| {} | {} | {}/{} | {}/{} | {flips} | {:.4} | {} | {verdict} |",
                r.scene,
                match r.test {
                    Test::Paired => "paired",
                    Test::Unpaired => "unpaired",
                },
                r.now.0,
                r.now.1,
                r.baseline.0,
                r.baseline.1,
                r.p_drop,
                r.detectable_drop.map_or_else(
                    || "no drop".to_string(),
                    |d| format!("a drop of {:.0} points", 100.0 * d)
                ),
            );
        }
        let _ = writeln!(
            t,
            "\nTest: {} ({}).",
            match self.overall.test {
                Test::Paired => "paired",
                Test::Unpaired => "unpaired",
            },
            self.overall.why
        );
        let _ = writeln!(
            t,
            "\n{}",
            self.exact.line("trial(s)", super::exact::COMPARED)
        );
        let flips: Vec<&Flip> = self
            .scenes
            .iter()
            .flat_map(|r| r.down.iter().chain(&r.up))
            .collect();
        if !flips.is_empty() {
            t.push_str(
                "\n| flipped trial | index | seed | baseline | now |\n|---|---|---|---|---|\n",
            );
            for f in flips {
                let _ = writeln!(
                    t,
                    "| {} | {} | {} | {} | {} |",
                    f.scene, f.index, f.seed, f.baseline, f.now
                );
            }
        }
        for f in self.failures() {
            let _ = writeln!(t, "\n**Regression** {f}");
        }
        for r in self.improvements() {
            let _ = writeln!(
                t,
                "\n**Improved** `{}`: {} of {} vs {} of {} (one-sided p = {:.4}); record a new baseline on purpose with --write-baseline",
                r.scene, r.now.0, r.now.1, r.baseline.0, r.baseline.1, r.p_rise
            );
        }
        t
    }
}
