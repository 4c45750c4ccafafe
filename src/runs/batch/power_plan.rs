//! `batch --plan-power`: the trials per scene the baseline gate needs to catch a given drop in
//! success rate with [`POWER`], as a Markdown table (docs/batch.md).

use super::gate::{POWER, trials_needed};
use super::report::BatchReport;
use crate::util::error::{Error, Result};
use crate::util::stats::REGRESSION_LEVEL;

/// The table for a drop of `drop` (a fraction in (0, 1]): one row per scene of `baseline`, or
/// without one, for rates of 50 to 100%. `-` where the rate cannot fall that far.
pub fn power_plan(baseline: Option<&BatchReport>, drop: f64) -> Result<String> {
    if !(drop > 0.0 && drop <= 1.0) {
        return Err(Error::invalid(
            "detect-drop",
            format!("must be in (0, 1], found {drop}"),
        ));
    }
    let rates: Vec<(String, f64)> = match baseline {
        Some(b) => b
            .scenes
            .iter()
            .map(|s| (s.scene.clone(), s.success_rate))
            .collect(),
        None => [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
            .iter()
            .map(|r| (format!("a scene at {:.0}%", 100.0 * r), *r))
            .collect(),
    };
    let mut table = String::from(
        "| scene | baseline rate | trials per scene, unpaired | trials per scene, paired (same trials rerun) |\n|---|---|---|---|\n",
    );
    let show = |n: Option<usize>| n.map_or_else(|| "-".to_string(), |n| n.to_string());
    for (scene, rate) in rates {
        let (unpaired, paired) = if rate >= drop - 1e-12 {
            trials_needed(rate, drop)
        } else {
            (None, None)
        };
        table += &format!(
            "| {scene} | {:.0}% | {} | {} |\n",
            100.0 * rate,
            show(unpaired),
            show(paired)
        );
    }
    table += &format!(
        "\nTo catch a drop of {} points with {:.0}% power at p < {REGRESSION_LEVEL} (one-sided); `-`: the rate cannot fall that far.\n",
        (1000.0 * drop).round() / 10.0,
        100.0 * POWER,
    );
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_per_rate_and_a_dash_where_the_rate_cannot_fall_that_far() {
        let table = power_plan(None, 0.6).unwrap();
        // Header, separator, six rates; 50% cannot fall by 60 points.
        let rows: Vec<&str> = table
            .lines()
            .filter(|l| l.starts_with("| a scene"))
            .collect();
        assert_eq!(rows.len(), 6);
        assert_eq!(rows[0], "| a scene at 50% | 50% | - | - |");
        let (unpaired, _) = trials_needed(1.0, 0.6);
        assert!(rows[5].contains(&format!("| {} |", unpaired.unwrap())));
        assert!(power_plan(None, 0.0).is_err());
        assert!(power_plan(None, 1.5).is_err());
    }
}
