//! Batch reports: per scene and overall, the success rate with a 95% Wilson score interval, the
//! outcome counts, mean lift and slip; as JSON (for machines and as a later `--baseline`), JUnit XML
//! (one test case per scene) and Markdown (a pull-request comment). The report keeps every trial's
//! key and outcome, so a later run of the same trials can be compared with it one by one (the
//! gate: [`super::gate`]).

use super::run::TrialRecord;
use crate::grasp::WidthError;
use crate::grasp::outcome::OutcomeKind;
use crate::runs::machine::Recorded;
use crate::util::draw::Proportion;
use crate::util::error::{Error, Result};
use crate::util::measured::mean_of_measured;
use crate::util::stats::wilson_95;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The figures of one scene, or of all.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The scene's name (`all` for the overall row).
    pub scene: String,
    /// Trials.
    pub trials: usize,
    /// Successful trials.
    pub successes: usize,
    /// successes / trials.
    pub success_rate: f64,
    /// 95% Wilson score interval of the success rate, [low, high].
    pub wilson_95: [f64; 2],
    /// Trials by outcome.
    pub outcomes: BTreeMap<String, usize>,
    /// Mean object rise over the trials that measured one (`lift_measured` of them: not those
    /// without a trial, nor the physically unstable), m; `null` when none did.
    pub mean_lift_m: Option<f64>,
    /// How many trials `mean_lift_m` is over (absent, 0, in reports written before 2026-12-24,
    /// whose mean counted a trial without one as 0).
    #[serde(default)]
    pub lift_measured: usize,
    /// Mean in-hand slip over the trials that lifted (`slip_measured` of them), m; `null` when
    /// none did.
    pub mean_slip_m: Option<f64>,
    /// How many trials `mean_slip_m` is over (absent, 0, in reports before 2026-12-24).
    #[serde(default)]
    pub slip_measured: usize,
    /// The scene's ceiling (the fraction of its trials in which some rectangle lifts: `simgrasp
    /// ceiling`), when given; the overall row holds the mean over the scenes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling: Option<f64>,
    /// The predicted widths against the objects' and the clamped openings (absent when no record
    /// carries them: records written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<WidthError>,
}

/// A batch report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchReport {
    /// Per scene, in name order.
    pub scenes: Vec<Summary>,
    /// All trials together.
    pub overall: Summary,
    /// Every trial's key and outcome, in key order (absent in reports written before 2026-12-17:
    /// such a baseline is compared unpaired).
    #[serde(default)]
    pub trials: Vec<TrialOutcome>,
    /// Why and by which simgrasp this report was recorded as a baseline (`--write-baseline`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded: Option<Recorded>,
}

/// One trial of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialOutcome {
    /// The scene.
    pub scene: String,
    /// Its index in the scene.
    pub index: usize,
    /// Its seed (the batch seed, the scene and the index: the perturbed scene).
    pub seed: u64,
    /// Whether it lifted the object.
    pub success: bool,
    /// Its outcome (snake_case).
    pub outcome: String,
    /// How far the object rose, m (`null` when not measured; absent in reports written before
    /// 2026-12-24).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_height_m: Option<f64>,
    /// In-hand slip, m (as `lift_height_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slip_m: Option<f64>,
    /// The pose the rectangle projected to, when it did (absent in reports before 2026-12-24).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp: Option<crate::grasp::Pose7>,
    /// The trial's settings hash (scene, gripper, predictor fingerprint and weights, projection,
    /// seed: [`super::TrialSettings::hash`]; absent in reports before 2026-12-24).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings_hash: Option<String>,
    /// [`super::TrialSettings::hash_but_weights`]: the settings hash with the predictor's weights
    /// hash masked (absent in reports before 2026-12-25, and for records without settings).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hash_but_weights: Option<String>,
    /// The predictor's fingerprint (its name; a network's weights hash after `@`, its device, its
    /// decoding and precision), as the trial's settings hold it (absent in reports before
    /// 2026-12-24, and for records without settings).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predictor: Option<String>,
}

fn summarise(scene: &str, records: &[&TrialRecord]) -> Summary {
    let trials = records.len();
    let successes = records.iter().filter(|r| r.success).count();
    let mut outcomes = BTreeMap::new();
    for r in records {
        *outcomes.entry(r.outcome.as_str().to_string()).or_insert(0) += 1;
    }
    let lift = mean_of_measured(records.iter().map(|r| r.lift_height_m));
    let slip = mean_of_measured(
        records
            .iter()
            .filter(|r| r.outcome == OutcomeKind::Success)
            .map(|r| r.slip_m),
    );
    Summary {
        scene: scene.to_string(),
        trials,
        successes,
        success_rate: if trials == 0 {
            0.0
        } else {
            successes as f64 / trials as f64
        },
        wilson_95: wilson_95(successes, trials),
        outcomes,
        mean_lift_m: lift.mean,
        lift_measured: lift.measured,
        mean_slip_m: slip.mean,
        slip_measured: slip.measured,
        ceiling: None,
        width: {
            let w = WidthError::of(records.iter().map(|r| r.opening.as_ref()));
            (w.attempts > 0).then_some(w)
        },
    }
}

impl BatchReport {
    /// The report of `records`, whatever their order (they are summed in key order, so a merge of
    /// shards gives the same bytes as the whole batch).
    pub fn new(records: &[TrialRecord]) -> Self {
        let mut sorted: Vec<&TrialRecord> = records.iter().collect();
        sorted.sort_by_key(|r| {
            (
                r.scene.clone(),
                r.index,
                r.seed,
                r.policy.as_str(),
                r.predictor.clone(),
            )
        });
        let mut by_scene: BTreeMap<&str, Vec<&TrialRecord>> = BTreeMap::new();
        for r in sorted.iter().copied() {
            by_scene.entry(r.scene.as_str()).or_default().push(r);
        }
        Self {
            scenes: by_scene.iter().map(|(s, rs)| summarise(s, rs)).collect(),
            overall: summarise("all", &sorted),
            trials: sorted
                .iter()
                .map(|r| TrialOutcome {
                    scene: r.scene.clone(),
                    index: r.index,
                    seed: r.seed,
                    success: r.success,
                    outcome: r.outcome.as_str().to_string(),
                    lift_height_m: r.lift_height_m,
                    slip_m: r.slip_m,
                    grasp: r.grasp,
                    settings_hash: r.settings_hash.clone(),
                    hash_but_weights: r.settings.as_ref().map(|s| s.hash_but_weights()),
                    predictor: r.settings.as_ref().map(|s| s.predictor.clone()),
                })
                .collect(),
            recorded: None,
        }
    }

    /// The report with each scene's ceiling beside its success rate (scenes the ceiling report
    /// lacks get none); the overall row gets the mean of the scenes' ceilings.
    pub fn with_ceilings(mut self, ceilings: &std::collections::BTreeMap<String, f64>) -> Self {
        for s in &mut self.scenes {
            s.ceiling = ceilings.get(&s.scene).copied();
        }
        let known: Vec<f64> = self.scenes.iter().filter_map(|s| s.ceiling).collect();
        self.overall.ceiling =
            (!known.is_empty()).then(|| known.iter().sum::<f64>() / known.len() as f64);
        self
    }

    /// Reads a report written by `--json`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        serde_json::from_str(&text)
            .map_err(|e| Error::parse(path, e.line(), format!("not a batch report: {e}")))
    }
}

/// Success rate by scene, one bar per predictor in the records, and a `ceiling` bar per scene
/// when `ceilings` is given (`batch --plot`).
pub fn success_chart(
    records: &[TrialRecord],
    ceilings: Option<&BTreeMap<String, f64>>,
) -> crate::util::error::Result<image::RgbImage> {
    let mut predictors: Vec<String> = records.iter().map(|r| r.predictor.clone()).collect();
    predictors.sort();
    predictors.dedup();
    let mut series = predictors.clone();
    if ceilings.is_some() {
        series.push("ceiling".into());
    }
    let mut counts: BTreeMap<String, BTreeMap<String, (usize, usize)>> = BTreeMap::new();
    for r in records {
        let e = counts
            .entry(r.scene.clone())
            .or_default()
            .entry(r.predictor.clone())
            .or_default();
        e.0 += 1;
        e.1 += usize::from(r.success);
    }
    let groups: Vec<(String, Vec<Option<Proportion>>)> = counts
        .into_iter()
        .map(|(scene, by)| {
            let mut values: Vec<Option<Proportion>> = predictors
                .iter()
                .map(|p| {
                    by.get(p)
                        .map(|&(n, k)| crate::util::stats::proportion(k, n))
                })
                .collect();
            if let Some(c) = ceilings {
                values.push(c.get(&scene).map(|&v| Proportion {
                    value: v,
                    low: v,
                    high: v,
                }));
            }
            (scene, values)
        })
        .collect();
    crate::util::draw::bar_chart(&crate::util::draw::BarChart {
        title: "Lift success by scene".into(),
        value_label: "lift success (%), whiskers: 95% Wilson interval".into(),
        series,
        groups,
    })
}
