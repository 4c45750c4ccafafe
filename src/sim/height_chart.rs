//! A trial's object height over time as a chart (`trial --out DIR/height_K.png`): the target's rise
//! in millimetres against simulated time, the phase changes marked, and the success height as the
//! reference line.

use super::trial::TrialSample;
use crate::scene::TrialConfig;
use crate::util::error::Result;
use image::RgbImage;

/// The chart of `samples` (the scene's first object's rise from its first sample), 720 x 400;
/// `None` without samples.
pub fn height_chart(samples: &[TrialSample], trial: &TrialConfig) -> Result<Option<RgbImage>> {
    let Some(start_z) = samples
        .first()
        .and_then(|s| s.objects.first())
        .map(|o| o.position_m[2])
    else {
        return Ok(None);
    };
    let points: Vec<(f64, f64)> = samples
        .iter()
        .filter_map(|s| Some((s.t_s, 1000.0 * (s.objects.first()?.position_m[2] - start_z))))
        .collect();
    let marks = samples
        .windows(2)
        .filter(|pair| pair[0].phase != pair[1].phase)
        .map(|pair| (pair[1].t_s, pair[1].phase.to_string()))
        .collect();
    let t0 = points.first().map_or(0.0, |p| p.0);
    let t1 = points.last().map_or(1.0, |p| p.0).max(t0 + 0.1);
    let success_mm = 1000.0 * trial.success_lift_fraction * trial.lift_height_m;
    let lowest = points.iter().map(|p| p.1).fold(-20.0, f64::min);
    let highest = points
        .iter()
        .map(|p| p.1)
        .fold(1200.0 * trial.lift_height_m, f64::max);
    crate::util::draw::line_chart(&crate::util::draw::LineChart {
        title: "Object height during the trial".into(),
        x_label: "simulated time (s)".into(),
        y_label: "rise of the object (mm)".into(),
        x_range: (t0, t1),
        y_range: (lowest, highest),
        series: vec![crate::util::draw::LineSeries {
            name: "object rise".into(),
            points,
        }],
        marks,
        reference: Some((success_mm, format!("success height ({success_mm:.0} mm)"))),
        size: (720, 400),
    })
    .map(Some)
}
