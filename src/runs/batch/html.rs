//! One self-contained HTML page for a batch (`batch --html`, `merge --html`): the summary with
//! Wilson intervals and ceilings, success by scene and predictor (table and chart), the outcome
//! breakdown, and every failed trial with its reason, its input image with the rectangle and its
//! replay. Images are inlined as data URLs, so the page needs no network and no other file.
//!
//! The page checks itself when it loads: the `<html>` element gets `data-check="done"`,
//! `data-images` (how many), `data-broken-images` (how many failed to decode) and
//! `data-script-errors` (errors any script raised), so a headless browser can tell a broken page
//! from a good one.

use super::media::{TrialMedia, media_stem};
use super::report::BatchReport;
use super::run::TrialRecord;
use crate::util::markup::escape as esc;
use crate::util::measured::show_mean;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;

/// Standard base64 (RFC 4648, with padding).
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn data_url(mime: &str, bytes: &[u8]) -> String {
    format!("data:{mime};base64,{}", base64(bytes))
}

fn percent(p: f64) -> String {
    format!("{:.1}%", 100.0 * p)
}

const STYLE: &str = "body{font-family:'DejaVu Sans',Arial,sans-serif;margin:24px;color:#222;max-width:1400px}\
table{border-collapse:collapse;margin:8px 0 20px}th,td{border:1px solid #bbb;padding:4px 8px;text-align:right;vertical-align:top}\
th{background:#eef}td.l,th.l{text-align:left}.fail{margin:14px 0;padding:10px;border:1px solid #ccc;border-radius:4px}\
.fail img{margin-right:10px;vertical-align:top;border:1px solid #999}.note{color:#a33}code{font-size:90%}";

/// Records every script error and, once everything loaded, how many images there are and how
/// many failed to decode (see the module docs).
const SELF_CHECK: &str = "<script>(function(){var root=document.documentElement;var errors=0;\
window.addEventListener('error',function(e){if(!(e instanceof ErrorEvent)){return;}errors+=1;root.dataset.scriptErrors=String(errors);});\
root.dataset.scriptErrors='0';window.addEventListener('load',function(){var images=document.images;var broken=0;\
for(var i=0;i<images.length;i++){if(!images[i].complete||images[i].naturalWidth===0){broken+=1;}}\
root.dataset.images=String(images.length);root.dataset.brokenImages=String(broken);root.dataset.check='done';});})();</script>";

/// The page (see the module docs). `chart_png` is the success-by-scene chart; `media` holds the
/// failed trials' pictures by [`media_stem`].
pub fn html_report(
    title: &str,
    report: &BatchReport,
    records: &[TrialRecord],
    chart_png: &[u8],
    media: &HashMap<String, TrialMedia>,
) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>{SELF_CHECK}<style>{STYLE}</style></head><body>",
        esc(title)
    );
    let _ = write!(h, "<h1>{}</h1>", esc(title));
    let predictors: std::collections::BTreeSet<&str> =
        records.iter().map(|r| r.predictor.as_str()).collect();
    let _ = write!(
        h,
        "<p>{} trials over {} scenes; predictors: {}. Success = the object lifted and held (see docs/trial.md); intervals are 95% Wilson score intervals.</p>",
        report.overall.trials,
        report.scenes.len(),
        esc(&predictors.into_iter().collect::<Vec<_>>().join(", "))
    );
    summary_table(&mut h, report);
    by_predictor(&mut h, records, chart_png);
    outcomes(&mut h, report);
    failed_trials(&mut h, records, media);
    h.push_str("</body></html>\n");
    h
}

fn summary_table(h: &mut String, report: &BatchReport) {
    h.push_str("<h2>Summary</h2><table><tr><th class=\"l\">scene</th><th>trials</th><th>successes</th><th>success</th><th>95% interval</th><th>ceiling</th><th>mean lift (mm)</th><th>mean slip (mm)</th></tr>");
    for s in report.scenes.iter().chain(std::iter::once(&report.overall)) {
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} - {}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&s.scene),
            s.trials,
            s.successes,
            percent(s.success_rate),
            percent(s.wilson_95[0]),
            percent(s.wilson_95[1]),
            s.ceiling.map_or_else(|| "-".to_string(), percent),
            show_mean(s.mean_lift_m, s.lift_measured, s.trials, 1000.0, 1, ""),
            show_mean(s.mean_slip_m, s.slip_measured, s.successes, 1000.0, 1, "")
        );
    }
    h.push_str("</table>");
}

fn by_predictor(h: &mut String, records: &[TrialRecord], chart_png: &[u8]) {
    let mut counts: BTreeMap<(&str, &str), (usize, usize)> = BTreeMap::new();
    for r in records {
        let e = counts.entry((&r.scene, &r.predictor)).or_default();
        e.0 += 1;
        e.1 += usize::from(r.success);
    }
    h.push_str("<h2>Success by scene and predictor</h2><table><tr><th class=\"l\">scene</th><th class=\"l\">predictor</th><th>trials</th><th>success</th><th>95% interval</th></tr>");
    for ((scene, predictor), (n, k)) in &counts {
        let p = crate::util::stats::proportion(*k, *n);
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{n}</td><td>{}</td><td>{} - {}</td></tr>",
            esc(scene),
            esc(predictor),
            percent(p.value),
            percent(p.low),
            percent(p.high)
        );
    }
    let _ = write!(
        h,
        "</table><img alt=\"lift success by scene\" src=\"{}\">",
        data_url("image/png", chart_png)
    );
}

fn outcomes(h: &mut String, report: &BatchReport) {
    h.push_str(
        "<h2>Outcomes</h2><table><tr><th class=\"l\">outcome</th><th>trials</th><th>share</th>",
    );
    for s in &report.scenes {
        let _ = write!(h, "<th>{}</th>", esc(&s.scene));
    }
    h.push_str("</tr>");
    for (outcome, n) in &report.overall.outcomes {
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td>{n}</td><td>{}</td>",
            esc(outcome),
            percent(*n as f64 / report.overall.trials.max(1) as f64)
        );
        for s in &report.scenes {
            let _ = write!(
                h,
                "<td>{}</td>",
                s.outcomes.get(outcome).copied().unwrap_or(0)
            );
        }
        h.push_str("</tr>");
    }
    h.push_str("</table>");
}

fn failed_trials(h: &mut String, records: &[TrialRecord], media: &HashMap<String, TrialMedia>) {
    let failed: Vec<&TrialRecord> = records.iter().filter(|r| !r.success).collect();
    let _ = write!(h, "<h2>Failed trials ({})</h2>", failed.len());
    for r in failed {
        let stem = media_stem(r);
        let _ = write!(
            h,
            "<div class=\"fail\" id=\"{}\"><b>{} #{}</b> (seed {}, {}): <b>{}</b>: {}",
            esc(&stem),
            esc(&r.scene),
            r.index,
            r.seed,
            esc(&r.predictor),
            esc(r.outcome.as_str()),
            esc(&r.reason)
        );
        if let Some(g) = &r.grasp {
            let _ = write!(
                h,
                "<br><code>trial --scene SCENE --perturb {} --seed {}</code> reruns it; grasp at ({:.3}, {:.3}, {:.3}) m, opening {:.1} mm",
                esc(&serde_json::to_value(r.policy)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default()),
                r.seed,
                g.position_m.x,
                g.position_m.y,
                g.position_m.z,
                1000.0 * g.opening_m
            );
        }
        h.push_str("<br>");
        match media.get(&stem) {
            Some(m) => {
                let _ = write!(
                    h,
                    "<img alt=\"input with the rectangle tried\" width=\"320\" src=\"{}\">",
                    data_url("image/png", &m.input_png)
                );
                match &m.replay_gif {
                    Some(gif) => {
                        let _ = write!(
                            h,
                            "<img alt=\"replay: scene camera and side view\" src=\"{}\">",
                            data_url("image/gif", gif)
                        );
                    }
                    None => h.push_str("<span class=\"note\">no replay: no trial ran (the rectangle was refused or none was proposed)</span>"),
                }
                if m.reproduced == Some(false) {
                    h.push_str("<p class=\"note\">the rerun that made these pictures did not come to the recorded outcome: the pictures may not show this trial</p>");
                }
            }
            None => h.push_str("<span class=\"note\">no pictures recorded for this trial (run the batch with --videos DIR and pass the folder to merge --videos)</span>"),
        }
        h.push_str("</div>");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_4648_test_vectors() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), encoded);
        }
    }
}
