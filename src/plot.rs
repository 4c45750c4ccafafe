//! Small line plots as PNG pictures (no fonts): a white canvas, axes with tick marks, grey
//! vertical marks for events, and one dark blue line.

use crate::overlay::draw_line;
use crate::scene::TrialConfig;
use crate::sim::TrialSample;
use image::{Rgb, RgbImage};

/// A trial's object height over time (640 x 360): x the simulated time (ticks every 0.5 s, to the
/// last sample), y the rise of the scene's first object from its first sample (-2 cm to 1.2 x the
/// lift height, ticks every 5 cm), grey marks at the phase changes and the success height as the
/// reference line. `None` without samples.
pub fn height_plot(samples: &[TrialSample], trial: &TrialConfig) -> Option<RgbImage> {
    let first = samples.first()?;
    let start_z = first.objects.first()?.position_m[2];
    let points: Vec<(f64, f64)> = samples
        .iter()
        .filter_map(|s| Some((s.t_s, s.objects.first()?.position_m[2] - start_z)))
        .collect();
    let marks: Vec<f64> = samples
        .windows(2)
        .filter(|pair| pair[0].phase != pair[1].phase)
        .map(|pair| pair[1].t_s)
        .collect();
    let last_t = points.last().map_or(0.0, |p| p.0);
    let axes = Axes {
        x_range: (0.0, ((last_t * 2.0).ceil() / 2.0).max(0.5)),
        y_range: (-0.02, trial.lift_height_m * 1.2),
        x_tick: 0.5,
        y_tick: 0.05,
    };
    Some(line_plot(
        &points,
        &axes,
        &marks,
        Some(trial.success_lift_fraction * trial.lift_height_m),
        640,
        360,
    ))
}

/// A plot's axes: data ranges and tick spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// x range shown.
    pub x_range: (f64, f64),
    /// y range shown.
    pub y_range: (f64, f64),
    /// Distance between x ticks, in data units.
    pub x_tick: f64,
    /// Distance between y ticks, in data units.
    pub y_tick: f64,
}

const MARGIN: f64 = 30.0;

/// Plots `points` (x, y) on `axes` in a `width` x `height` picture, with vertical grey marks at
/// `marks_x` (e.g. phase changes) and a light horizontal line at `reference_y` (e.g. a threshold).
pub fn line_plot(
    points: &[(f64, f64)],
    axes: &Axes,
    marks_x: &[f64],
    reference_y: Option<f64>,
    width: u32,
    height: u32,
) -> RgbImage {
    let mut img = RgbImage::from_pixel(width, height, Rgb([255, 255, 255]));
    let (w, h) = (f64::from(width), f64::from(height));
    let (x0, x1) = axes.x_range;
    let (y0, y1) = axes.y_range;
    let px = |x: f64| MARGIN + (x - x0) / (x1 - x0) * (w - 2.0 * MARGIN);
    let py = |y: f64| h - MARGIN - (y - y0) / (y1 - y0) * (h - 2.0 * MARGIN);
    let grey = Rgb([190, 190, 190]);
    for &m in marks_x {
        draw_line(&mut img, (px(m), py(y0)), (px(m), py(y1)), 0, grey);
    }
    if let Some(r) = reference_y {
        draw_line(
            &mut img,
            (px(x0), py(r)),
            (px(x1), py(r)),
            0,
            Rgb([240, 170, 170]),
        );
    }
    let black = Rgb([0, 0, 0]);
    draw_line(&mut img, (px(x0), py(y0)), (px(x1), py(y0)), 0, black);
    draw_line(&mut img, (px(x0), py(y0)), (px(x0), py(y1)), 0, black);
    if axes.x_tick > 0.0 {
        let mut x = x0;
        while x <= x1 + 1e-9 {
            draw_line(&mut img, (px(x), py(y0)), (px(x), py(y0) + 5.0), 0, black);
            x += axes.x_tick;
        }
    }
    if axes.y_tick > 0.0 {
        let mut y = y0;
        while y <= y1 + 1e-9 {
            draw_line(&mut img, (px(x0) - 5.0, py(y)), (px(x0), py(y)), 0, black);
            y += axes.y_tick;
        }
    }
    let blue = Rgb([20, 60, 170]);
    for pair in points.windows(2) {
        draw_line(
            &mut img,
            (px(pair[0].0), py(pair[0].1)),
            (px(pair[1].0), py(pair[1].1)),
            1,
            blue,
        );
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_the_line_where_the_data_is() {
        let axes = Axes {
            x_range: (0.0, 1.0),
            y_range: (0.0, 1.0),
            x_tick: 0.5,
            y_tick: 0.5,
        };
        let img = line_plot(
            &[(0.0, 0.0), (1.0, 1.0)],
            &axes,
            &[0.5],
            Some(0.75),
            200,
            200,
        );
        // The diagonal passes through the middle of the plot area.
        assert_eq!(*img.get_pixel(100, 100), Rgb([20, 60, 170]));
        assert_eq!(*img.get_pixel(190, 10), Rgb([255, 255, 255]));
    }
}
