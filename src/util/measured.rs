//! Figures a trial may not have measured (a rise when nothing was simulated, a slip when the
//! fingers never closed): `None` in memory, `null` in files, "not measured" in text, and means
//! taken over the trials that measured them, with their count.

use serde::{Deserialize, Serialize};

/// The mean of the measured values among `values`, and over how many.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeasuredMean {
    /// The mean (`None` when nothing was measured).
    pub mean: Option<f64>,
    /// How many values were measured (finite), of those given.
    pub measured: usize,
}

/// The mean of the finite values among `values` (a NaN counts as not measured), summed in the
/// order given.
///
/// ```
/// use simgrasp::util::measured::mean_of_measured;
/// let m = mean_of_measured([Some(0.2), None, Some(0.1), Some(f64::NAN)]);
/// assert_eq!((m.mean, m.measured), (Some((0.2 + 0.1) / 2.0), 2));
/// assert_eq!(mean_of_measured([None, None]).mean, None);
/// ```
pub fn mean_of_measured(values: impl IntoIterator<Item = Option<f64>>) -> MeasuredMean {
    let (mut sum, mut measured) = (0.0, 0);
    for v in values.into_iter().flatten().filter(|v| v.is_finite()) {
        sum += v;
        measured += 1;
    }
    MeasuredMean {
        mean: (measured > 0).then(|| sum / measured as f64),
        measured,
    }
}

/// `value` scaled by `scale` with `digits` decimals and `unit` after it, or `not measured`.
///
/// ```
/// use simgrasp::util::measured::show;
/// assert_eq!(show(Some(0.0123), 1000.0, 1, " mm"), "12.3 mm");
/// assert_eq!(show(None, 1.0, 3, " m"), "not measured");
/// ```
pub fn show(value: Option<f64>, scale: f64, digits: usize, unit: &str) -> String {
    match value.filter(|v| v.is_finite()) {
        Some(v) => format!("{:.digits$}{unit}", v * scale),
        None => "not measured".to_string(),
    }
}

/// A mean as [`show`], and when it is over fewer than all `of` trials, over how many.
///
/// ```
/// use simgrasp::util::measured::show_mean;
/// assert_eq!(show_mean(Some(0.18), 37, 41, 1.0, 3, " m"), "0.180 m (over 37 of 41)");
/// assert_eq!(show_mean(Some(0.18), 41, 41, 1.0, 3, " m"), "0.180 m");
/// assert_eq!(show_mean(None, 0, 41, 1.0, 3, " m"), "not measured");
/// ```
pub fn show_mean(
    mean: Option<f64>,
    measured: usize,
    of: usize,
    scale: f64,
    digits: usize,
    unit: &str,
) -> String {
    let text = show(mean, scale, digits, unit);
    if mean.is_some() && measured < of {
        format!("{text} (over {measured} of {of})")
    } else {
        text
    }
}
