//! Charts with plotters, as RGB images: grouped horizontal bars with Wilson-interval whiskers
//! (success by scene, one colour per series), line charts over time with event marks and a
//! reference line (a trial's object height), box plots (accuracy per fold, as the paper's Fig. 4),
//! and the 2 x 2 agreement table of the two scores. Every chart has a title, labelled axes with
//! units, and a legend when it has more than one series.

use super::SERIES;
use super::draw_error;
use super::font::{FONT_FAMILY, ensure_font};
use crate::util::error::Result;
use image::RgbImage;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// A proportion with its confidence interval, each in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proportion {
    /// The estimate.
    pub value: f64,
    /// Lower bound of the interval.
    pub low: f64,
    /// Upper bound of the interval.
    pub high: f64,
}

/// Grouped horizontal bars (see [`bar_chart`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    /// The title.
    pub title: String,
    /// The value axis' label, with its unit (values are drawn as percentages).
    pub value_label: String,
    /// Series names, one colour each (the legend).
    pub series: Vec<String>,
    /// One group per label, top to bottom, with one value per series (`None` = no data).
    pub groups: Vec<(String, Vec<Option<Proportion>>)>,
}

/// One line of a [`LineChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct LineSeries {
    /// Its legend entry.
    pub name: String,
    /// (x, y) points in order.
    pub points: Vec<(f64, f64)>,
}

/// A line chart (see [`line_chart`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// The title.
    pub title: String,
    /// The x axis' label with its unit.
    pub x_label: String,
    /// The y axis' label with its unit.
    pub y_label: String,
    /// The x and y ranges shown.
    pub x_range: (f64, f64),
    /// The y range shown.
    pub y_range: (f64, f64),
    /// The lines.
    pub series: Vec<LineSeries>,
    /// Vertical grey marks at these x, each labelled (e.g. phase changes).
    pub marks: Vec<(f64, String)>,
    /// A horizontal dashed reference line at this y, with its legend entry (e.g. a threshold).
    pub reference: Option<(f64, String)>,
    /// The picture's size, pixels.
    pub size: (u32, u32),
}

fn colour(i: usize) -> RGBColor {
    let [r, g, b] = SERIES[i % SERIES.len()];
    RGBColor(r, g, b)
}

/// Draws with `paint` on a white `size` canvas and returns the picture.
fn picture(
    what: &str,
    size: (u32, u32),
    paint: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> std::result::Result<(), String>,
) -> Result<RgbImage> {
    ensure_font();
    let (w, h) = (size.0.max(1), size.1.max(1));
    let mut buffer = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        paint(&root).map_err(|e| draw_error(what, e))?;
        root.present().map_err(|e| draw_error(what, e))?;
    }
    Ok(RgbImage::from_raw(w, h, buffer).expect("three bytes per pixel"))
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font())
}

/// Grouped horizontal bars, values as percentages 0-100 with their interval as whiskers, each bar
/// labelled with its percentage; a legend names the series.
pub fn bar_chart(chart: &BarChart) -> Result<RgbImage> {
    let n_groups = chart.groups.len().max(1);
    let n_series = chart.series.len().max(1);
    let widest = |texts: &mut dyn Iterator<Item = &String>, size: f64| {
        texts.map(|t| super::text_width(t, size)).max().unwrap_or(0)
    };
    let label_px = widest(&mut chart.groups.iter().map(|(l, _)| l), 14.0).max(40);
    let legend_px = widest(&mut chart.series.iter(), 13.0) + 50;
    let height = 110 + (n_groups * (n_series * 18 + 12)) as u32 + 20 * n_series as u32;
    let width = 560 + label_px + legend_px;
    picture(&chart.title, (width, height), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let top = n_groups as f64;
        let mut c = ChartBuilder::on(root)
            .caption(&chart.title, font(20.0))
            .margin(12)
            .margin_right(12 + legend_px)
            .x_label_area_size(44)
            .y_label_area_size(label_px + 16)
            .build_cartesian_2d(0f64..105f64, 0f64..top)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_desc(&chart.value_label)
            .x_labels(11)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .light_line_style(RGBColor(240, 240, 240))
            .label_style(font(14.0))
            .axis_desc_style(font(15.0))
            .draw()
            .map_err(|e| e.to_string())?;
        // Group names right-aligned left of the axis, centred on their group.
        for (g, (label, _)) in chart.groups.iter().enumerate() {
            let (x, y) = c.backend_coord(&(0.0, top - g as f64 - 0.5));
            let w = super::text_width(label, 14.0) as i32;
            root.draw(&Text::new(label.clone(), (x - w - 8, y - 8), font(14.0)))
                .map_err(|e| e.to_string())?;
        }
        let band = 0.8 / n_series as f64;
        for s in 0..chart.series.len() {
            let col = colour(s);
            let bars = chart
                .groups
                .iter()
                .enumerate()
                .filter_map(|(g, (_, values))| {
                    let v = (*values.get(s)?)?;
                    let y1 = top - g as f64 - 0.1 - band * s as f64;
                    Some((v, y1, y1 - band * 0.9))
                });
            let bars: Vec<(Proportion, f64, f64)> = bars.collect();
            draw_bars(&mut c, &bars, col, band)?;
        }
        // The legend right of the plot, clear of the bars (the plotting area clips, so it is drawn
        // on the whole picture).
        let (right, plot_top) = c.backend_coord(&(105.0, top));
        series_legend(root, &chart.series, (right + 16, plot_top + 4))
    })
}

/// One series' bars (value, top and bottom of each bar, in the chart's coordinates): the bar to
/// its value, the Wilson interval's whisker, and the value as a percentage beside it.
fn draw_bars(
    c: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    bars: &[(Proportion, f64, f64)],
    col: RGBColor,
    band: f64,
) -> std::result::Result<(), String> {
    c.draw_series(bars.iter().map(|(v, y1, y0)| {
        Rectangle::new(
            [(0.0, *y0), (100.0 * v.value.clamp(0.0, 1.0), *y1)],
            col.filled(),
        )
    }))
    .map_err(|e| e.to_string())?;
    c.draw_series(bars.iter().map(|(v, y1, y0)| {
        ErrorBar::new_horizontal(
            (y0 + y1) / 2.0,
            100.0 * v.low.clamp(0.0, 1.0),
            100.0 * v.value.clamp(0.0, 1.0),
            100.0 * v.high.clamp(0.0, 1.0),
            BLACK.stroke_width(1),
            6,
        )
    }))
    .map_err(|e| e.to_string())?;
    c.draw_series(bars.iter().map(|(v, y1, y0)| {
        Text::new(
            format!("{:.0}%", 100.0 * v.value),
            (
                100.0 * v.high.clamp(0.0, 1.0) + 0.8,
                (y0 + y1) / 2.0 + band * 0.3,
            ),
            font(12.0),
        )
    }))
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// A colour swatch and the name of each series, one under the other from `at` (pixels).
fn series_legend(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    series: &[String],
    at: (i32, i32),
) -> std::result::Result<(), String> {
    for (i, name) in series.iter().enumerate() {
        let (x, y) = (at.0, at.1 + 20 * i as i32);
        root.draw(&Rectangle::new(
            [(x, y), (x + 14, y + 12)],
            colour(i).filled(),
        ))
        .map_err(|e| e.to_string())?;
        root.draw(&Text::new(name.clone(), (x + 20, y - 1), font(13.0)))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A line chart: the series in the series colours, grey labelled marks, and the reference line in
/// red, dashed; a legend (middle right) names the series and the reference.
pub fn line_chart(chart: &LineChart) -> Result<RgbImage> {
    picture(&chart.title, chart.size, |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1) = chart.x_range;
        let (y0, y1) = chart.y_range;
        let mut c = ChartBuilder::on(root)
            .caption(&chart.title, font(20.0))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc(&chart.x_label)
            .y_desc(&chart.y_label)
            .label_style(font(13.0))
            .axis_desc_style(font(15.0))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        let grey = RGBColor(150, 150, 150);
        for (x, label) in &chart.marks {
            c.draw_series(std::iter::once(PathElement::new(
                vec![(*x, y0), (*x, y1)],
                grey.stroke_width(1),
            )))
            .map_err(|e| e.to_string())?;
            c.draw_series(std::iter::once(Text::new(
                label.clone(),
                (*x + (x1 - x0) * 0.005, y1 - (y1 - y0) * 0.02),
                font(12.0).color(&grey),
            )))
            .map_err(|e| e.to_string())?;
        }
        if let Some((y, label)) = &chart.reference {
            let red = RGBColor(200, 40, 40);
            c.draw_series(DashedLineSeries::new(
                vec![(x0, *y), (x1, *y)],
                8,
                5,
                red.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], red));
        }
        for (i, s) in chart.series.iter().enumerate() {
            let col = colour(i);
            c.draw_series(plotters::series::LineSeries::new(
                s.points.iter().copied(),
                col.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(&s.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
        }
        // Middle right: clear of the mark labels along the top, and of a trial's rise line both
        // when it ends high (lifted) and when it stays low.
        c.configure_series_labels()
            .position(SeriesLabelPosition::MiddleRight)
            .label_font(font(13.0))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())
    })
}

/// Box plots of values in [0, 1] drawn as percentages (one box per group: quartile box, median,
/// whiskers to the extremes, every value as a dot), y axis 0-100 labelled `y_label`.
pub fn box_plot(title: &str, y_label: &str, groups: &[(String, Vec<f64>)]) -> Result<RgbImage> {
    let width = (200 + 110 * groups.len().max(1) as u32).max(super::text_width(title, 20.0) + 40);
    picture(title, (width, 420), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let n = groups.len().max(1) as f64;
        let mut c = ChartBuilder::on(root)
            .caption(title, font(20.0))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..n - 0.5, 0f64..100f64)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_desc(y_label)
            .y_label_formatter(&|y| format!("{y:.0}"))
            .light_line_style(RGBColor(240, 240, 240))
            .label_style(font(13.0))
            .axis_desc_style(font(15.0))
            .draw()
            .map_err(|e| e.to_string())?;
        for (g, (label, values)) in groups.iter().enumerate() {
            let x = g as f64;
            let (px, py) = c.backend_coord(&(x, 0.0));
            let w = super::text_width(label, 13.0) as i32;
            root.draw(&Text::new(label.clone(), (px - w / 2, py + 8), font(13.0)))
                .map_err(|e| e.to_string())?;
            let mut v: Vec<f64> = values
                .iter()
                .filter(|v| v.is_finite())
                .map(|v| 100.0 * v.clamp(0.0, 1.0))
                .collect();
            if v.is_empty() {
                continue;
            }
            v.sort_by(f64::total_cmp);
            let q = |p: f64| {
                let pos = p * (v.len() - 1) as f64;
                let (i, t) = (pos.floor() as usize, pos - pos.floor());
                v[i] + (v[(i + 1).min(v.len() - 1)] - v[i]) * t
            };
            let (lo, q1, med, q3, hi) = (v[0], q(0.25), q(0.5), q(0.75), v[v.len() - 1]);
            let col = colour(g);
            let e = |e: DrawingAreaErrorKind<_>| e.to_string();
            c.draw_series([
                PathElement::new(vec![(x, lo), (x, q1)], BLACK.stroke_width(1)),
                PathElement::new(vec![(x, q3), (x, hi)], BLACK.stroke_width(1)),
                PathElement::new(vec![(x - 0.12, lo), (x + 0.12, lo)], BLACK.stroke_width(1)),
                PathElement::new(vec![(x - 0.12, hi), (x + 0.12, hi)], BLACK.stroke_width(1)),
            ])
            .map_err(e)?;
            c.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.25, q1), (x + 0.25, q3)],
                col.mix(0.6).filled(),
            )))
            .map_err(e)?;
            c.draw_series(std::iter::once(PathElement::new(
                vec![(x - 0.25, med), (x + 0.25, med)],
                BLACK.stroke_width(3),
            )))
            .map_err(e)?;
            c.draw_series(v.iter().map(|&y| Circle::new((x, y), 3, BLACK.filled())))
                .map_err(e)?;
        }
        Ok(())
    })
}

/// The 2 x 2 table of counts (`rows` against `columns`), each cell shaded by its share of the
/// total and labelled with its count and percentage; the diagonal's sum is written below.
pub fn agreement_table(
    title: &str,
    rows: [&str; 2],
    columns: [&str; 2],
    counts: [[usize; 2]; 2],
) -> Result<RgbImage> {
    let total: usize = counts.iter().flatten().sum();
    let (left, top, cell_w, cell_h) = (150i32, 80i32, 200i32, 90i32);
    let size = (
        (left + 2 * cell_w + 20) as u32,
        (top + 2 * cell_h + 60) as u32,
    );
    picture(title, size, |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.draw(&Text::new(title.to_string(), (10, 10), font(20.0)))
            .map_err(e)?;
        for (j, name) in columns.iter().enumerate() {
            root.draw(&Text::new(
                name.to_string(),
                (left + j as i32 * cell_w + 10, top - 24),
                font(15.0),
            ))
            .map_err(e)?;
        }
        for (i, name) in rows.iter().enumerate() {
            root.draw(&Text::new(
                name.to_string(),
                (10, top + i as i32 * cell_h + cell_h / 2 - 8),
                font(15.0),
            ))
            .map_err(e)?;
            for (j, &count) in counts[i].iter().enumerate() {
                let share = count as f64 / total.max(1) as f64;
                let shade = (255.0 - 150.0 * share).round() as u8;
                let (x0, y0) = (left + j as i32 * cell_w, top + i as i32 * cell_h);
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + cell_w, y0 + cell_h)],
                    RGBColor(shade, shade, 255).filled(),
                ))
                .map_err(e)?;
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + cell_w, y0 + cell_h)],
                    BLACK.stroke_width(1),
                ))
                .map_err(e)?;
                root.draw(&Text::new(
                    format!("{count} ({:.0}%)", 100.0 * share),
                    (x0 + 20, y0 + cell_h / 2 - 10),
                    font(18.0),
                ))
                .map_err(e)?;
            }
        }
        root.draw(&Text::new(
            format!("agree: {} of {total}", counts[0][0] + counts[1][1]),
            (left, top + 2 * cell_h + 16),
            font(15.0),
        ))
        .map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(img: &RgbImage, row: u32, rgb: [u8; 3]) -> usize {
        (0..img.width())
            .filter(|&x| img.get_pixel(x, row).0 == rgb)
            .count()
    }

    fn longest_run_rows(img: &RgbImage, rgb: [u8; 3]) -> Vec<usize> {
        (0..img.height())
            .map(|y| {
                let (mut best, mut run) = (0, 0);
                for x in 0..img.width() {
                    run = if img.get_pixel(x, y).0 == rgb {
                        run + 1
                    } else {
                        0
                    };
                    best = best.max(run);
                }
                best
            })
            .collect()
    }

    #[test]
    fn bars_are_as_long_as_their_values_and_the_picture_is_its_size() {
        let p = |v: f64| {
            Some(Proportion {
                value: v,
                low: v,
                high: v,
            })
        };
        let chart = BarChart {
            title: "Lift success by scene".into(),
            value_label: "lift success (%)".into(),
            series: vec!["analytic".into()],
            groups: vec![("box".into(), vec![p(1.0)]), ("mug".into(), vec![p(0.5)])],
        };
        let img = bar_chart(&chart).unwrap();
        let rows = longest_run_rows(&img, SERIES[0]);
        // The widest rows are the full bar; the half bar's rows are half as long (to a pixel or
        // two of anti-aliasing at its end).
        let full = *rows.iter().max().unwrap();
        assert!(full > 300, "{full}");
        let half = rows
            .iter()
            .filter(|&&n| n > 20 && n < full - 20)
            .max()
            .copied()
            .unwrap();
        assert!(
            (half as f64 - full as f64 / 2.0).abs() <= 2.0,
            "{half} vs {full}"
        );
    }

    #[test]
    fn a_line_chart_draws_its_level_line_at_the_height_the_data_says() {
        let chart = LineChart {
            title: "Object height".into(),
            x_label: "time (s)".into(),
            y_label: "rise (mm)".into(),
            x_range: (0.0, 2.0),
            y_range: (0.0, 100.0),
            series: vec![LineSeries {
                name: "rise".into(),
                points: vec![(0.0, 25.0), (2.0, 25.0)],
            }],
            marks: vec![(1.0, "lift".into())],
            reference: Some((75.0, "success".into())),
            size: (640, 360),
        };
        let img = line_chart(&chart).unwrap();
        assert_eq!(img.dimensions(), (640, 360));
        let totals =
            |rgb| -> Vec<usize> { (0..img.height()).map(|y| count(&img, y, rgb)).collect() };
        let (rows, red) = (totals(SERIES[0]), totals([200, 40, 40]));
        let level = |rows: &[usize]| {
            let (y, _) = rows.iter().enumerate().max_by_key(|(_, n)| **n).unwrap();
            y as f64
        };
        // The plot area's y of 25 and 75: the 75 line is as far above the 25 line as the 25
        // line is above the x axis (y = 0) ... measured from the two lines: 75 - 25 = 2 x 25.
        let (y25, y75) = (level(&rows), level(&red));
        assert!(y75 < y25, "{y75} {y25}");
        let axis_y = y25 + (y25 - y75) / 2.0;
        // The axis is the black row nearest there.
        let black: Vec<usize> = (0..img.height())
            .map(|y| count(&img, y, [0, 0, 0]))
            .collect();
        assert!(
            (-3..=3).any(|d| black[(axis_y as i64 + d) as usize] > 400),
            "no axis near {axis_y}"
        );
    }

    #[test]
    fn box_plots_and_tables_are_drawn_at_their_size() {
        let b = box_plot(
            "Accuracy per fold",
            "accuracy (%)",
            &[("tiny".into(), vec![0.2, 0.4, 0.6])],
        )
        .unwrap();
        assert_eq!(b.height(), 420);
        // The box spans the quartiles 30-50 % and the median line (black, 3 px) sits at 40 %,
        // halfway between the box's top and bottom rows.
        // The fill: the first series colour at 60% over white.
        let fill = SERIES[0].map(|c| 0.6 * f64::from(c) + 0.4 * 255.0);
        let box_rgb = |p: &image::Rgb<u8>| (0..3).all(|i| (f64::from(p[i]) - fill[i]).abs() <= 2.0);
        let rows: Vec<u32> = (0..b.height())
            .filter(|&y| {
                (0..b.width())
                    .filter(|&x| box_rgb(b.get_pixel(x, y)))
                    .count()
                    > 30
            })
            .collect();
        let (top, bottom) = (*rows.first().unwrap(), *rows.last().unwrap());
        let middle = (top + bottom) / 2;
        let black_rows: Vec<u32> = (top..=bottom)
            .filter(|&y| {
                (0..b.width())
                    .filter(|&x| b.get_pixel(x, y).0 == [0, 0, 0])
                    .count()
                    > 30
            })
            .collect();
        assert!(
            black_rows.iter().any(|y| y.abs_diff(middle) <= 2),
            "{top} {bottom} {black_rows:?}"
        );
        let t = agreement_table(
            "Metric vs physics",
            ["hit", "miss"],
            ["lifted", "not lifted"],
            [[3, 1], [0, 4]],
        )
        .unwrap();
        assert_eq!(t.dimensions(), (150 + 2 * 200 + 20, 80 + 2 * 90 + 60));
        // The fullest cell (4 of 8) is the darkest: 255 - 150 x 0.5.
        assert!(count_colour(&t, [180, 180, 255]) > 10_000);
    }

    fn count_colour(img: &RgbImage, rgb: [u8; 3]) -> usize {
        img.pixels().filter(|p| p.0 == rgb).count()
    }
}
