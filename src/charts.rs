//! Charts as PNG pictures, labelled with the built-in 5 x 7 font: grouped horizontal bars (success
//! by scene, one colour per predictor), the 2 x 2 agreement table of the two scores, and box plots
//! (accuracy per fold, as the paper's Fig. 4).

use crate::eval::Agreement;
use crate::glyphs::{draw_text, text_width};
use crate::overlay::draw_line;
use image::{Rgb, RgbImage};

const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const BLACK: Rgb<u8> = Rgb([0, 0, 0]);
const GREY: Rgb<u8> = Rgb([200, 200, 200]);
/// Series colours, in order.
pub const SERIES: [Rgb<u8>; 4] = [
    Rgb([40, 90, 170]),
    Rgb([230, 130, 30]),
    Rgb([60, 150, 70]),
    Rgb([170, 50, 50]),
];

fn fill(img: &mut RgbImage, x0: i64, y0: i64, x1: i64, y1: i64, colour: Rgb<u8>) {
    for y in y0.max(0)..y1.min(i64::from(img.height())) {
        for x in x0.max(0)..x1.min(i64::from(img.width())) {
            img.put_pixel(x as u32, y as u32, colour);
        }
    }
}

/// Horizontal bars: one group per label, one bar per series (values in [0, 1], `None` = no
/// data), each annotated with its percentage; a legend names the series.
pub fn bar_chart(
    title: &str,
    series: &[String],
    groups: &[(String, Vec<Option<f64>>)],
) -> RgbImage {
    let label_w = groups
        .iter()
        .map(|(l, _)| text_width(l, 2))
        .max()
        .unwrap_or(0)
        .max(60) as i64
        + 20;
    let bar_h = 14i64;
    let group_h = bar_h * series.len().max(1) as i64 + 10;
    let plot_w = 400i64;
    let top = 40 + 20 * series.len() as i64;
    let width = label_w + plot_w + 90;
    let height = top + group_h * groups.len() as i64 + 40;
    let mut img = RgbImage::from_pixel(width as u32, height as u32, WHITE);
    draw_text(&mut img, 10, 10, title, 2, BLACK);
    for (i, name) in series.iter().enumerate() {
        let y = 36 + 20 * i as i64;
        fill(&mut img, 10, y, 24, y + 14, SERIES[i % SERIES.len()]);
        draw_text(&mut img, 32, y, name, 2, BLACK);
    }
    for k in 0..=4 {
        let x = label_w + plot_w * k / 4;
        let f = |p: (i64, i64)| (p.0 as f64, p.1 as f64);
        draw_line(&mut img, f((x, top - 4)), f((x, height - 34)), 0, GREY);
        let tick = format!("{}%", 25 * k);
        draw_text(
            &mut img,
            x - text_width(&tick, 1) as i64 / 2,
            height - 28,
            &tick,
            1,
            BLACK,
        );
    }
    for (g, (label, values)) in groups.iter().enumerate() {
        let y0 = top + g as i64 * group_h;
        draw_text(&mut img, 10, y0 + group_h / 2 - 10, label, 2, BLACK);
        for (i, v) in values.iter().enumerate() {
            let y = y0 + i as i64 * bar_h;
            let Some(v) = v else {
                draw_text(&mut img, label_w + 4, y + 3, "-", 1, BLACK);
                continue;
            };
            let len = (v.clamp(0.0, 1.0) * plot_w as f64).round() as i64;
            fill(
                &mut img,
                label_w,
                y,
                label_w + len,
                y + bar_h - 2,
                SERIES[i % SERIES.len()],
            );
            draw_text(
                &mut img,
                label_w + len + 4,
                y + 3,
                &format!("{:.0}%", 100.0 * v),
                1,
                BLACK,
            );
        }
    }
    img
}

/// The 2 x 2 table of the rectangle metric (rows) against lifting (columns), each cell shaded by
/// its share of the images and labelled with its count and percentage.
pub fn agreement_chart(title: &str, a: &Agreement) -> RgbImage {
    let (cell_w, cell_h) = (200i64, 90i64);
    let (left, top) = (110i64, 70i64);
    let mut img = RgbImage::from_pixel(
        (left + 2 * cell_w + 20) as u32,
        (top + 2 * cell_h + 50) as u32,
        WHITE,
    );
    draw_text(&mut img, 10, 10, title, 2, BLACK);
    draw_text(&mut img, left + 40, top - 22, "LIFTED", 2, BLACK);
    draw_text(
        &mut img,
        left + cell_w + 20,
        top - 22,
        "NOT LIFTED",
        2,
        BLACK,
    );
    draw_text(&mut img, 10, top + cell_h / 2 - 7, "HIT", 2, BLACK);
    draw_text(
        &mut img,
        10,
        top + cell_h + cell_h / 2 - 7,
        "MISS",
        2,
        BLACK,
    );
    let n = a.total().max(1) as f64;
    let cells = [
        (0, 0, a.hit_lifted, true),
        (0, 1, a.hit_not_lifted, false),
        (1, 0, a.miss_lifted, false),
        (1, 1, a.miss_not_lifted, true),
    ];
    for (r, c, k, agree) in cells {
        let share = k as f64 / n;
        let base = if agree {
            [60.0, 150.0, 70.0]
        } else {
            [200.0, 60.0, 50.0]
        };
        let shade = |b: f64| (255.0 - (255.0 - b) * (0.15 + 0.85 * share)) as u8;
        let colour = Rgb([shade(base[0]), shade(base[1]), shade(base[2])]);
        let (x, y) = (left + c * cell_w, top + r * cell_h);
        fill(
            &mut img,
            x + 2,
            y + 2,
            x + cell_w - 2,
            y + cell_h - 2,
            colour,
        );
        let count = format!("{k}");
        draw_text(
            &mut img,
            x + cell_w / 2 - text_width(&count, 3) as i64 / 2,
            y + 18,
            &count,
            3,
            BLACK,
        );
        let pct = format!("{:.1}%", 100.0 * share);
        draw_text(
            &mut img,
            x + cell_w / 2 - text_width(&pct, 2) as i64 / 2,
            y + 52,
            &pct,
            2,
            BLACK,
        );
    }
    let agree = a
        .agreement()
        .map_or_else(|| "-".into(), |v| format!("{:.1}%", 100.0 * v));
    draw_text(
        &mut img,
        10,
        top + 2 * cell_h + 16,
        &format!("AGREE: {agree} OF {}", a.total()),
        2,
        BLACK,
    );
    img
}

/// Box plots of values in [0, 1] (one box per group: median line, quartile box, whiskers to the
/// extremes, every value as a dot), y axis 0-100 %.
pub fn box_plot(title: &str, groups: &[(String, Vec<f64>)]) -> RgbImage {
    let (left, top, plot_h, box_w, gap) = (60i64, 50i64, 300i64, 60i64, 50i64);
    let width = left + groups.len().max(1) as i64 * (box_w + gap) + 20;
    let width = width.max(text_width(title, 2) as i64 + 20);
    let height = top + plot_h + 60;
    let mut img = RgbImage::from_pixel(width as u32, height as u32, WHITE);
    draw_text(&mut img, 10, 10, title, 2, BLACK);
    let y_of = |v: f64| top + plot_h - (v.clamp(0.0, 1.0) * plot_h as f64).round() as i64;
    let f = |x: i64, y: i64| (x as f64, y as f64);
    for k in 0..=4 {
        let y = y_of(f64::from(k) / 4.0);
        draw_line(&mut img, f(left - 4, y), f(width - 10, y), 0, GREY);
        let tick = format!("{}%", 25 * k);
        draw_text(
            &mut img,
            left - 10 - text_width(&tick, 1) as i64,
            y - 3,
            &tick,
            1,
            BLACK,
        );
    }
    for (g, (label, values)) in groups.iter().enumerate() {
        let x0 = left + gap / 2 + g as i64 * (box_w + gap);
        let colour = SERIES[g % SERIES.len()];
        draw_text(
            &mut img,
            x0 + box_w / 2 - text_width(label, 1) as i64 / 2,
            top + plot_h + 12,
            label,
            1,
            BLACK,
        );
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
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
        let xm = x0 + box_w / 2;
        draw_line(&mut img, f(xm, y_of(hi)), f(xm, y_of(q3)), 0, BLACK);
        draw_line(&mut img, f(xm, y_of(q1)), f(xm, y_of(lo)), 0, BLACK);
        for w in [lo, hi] {
            draw_line(
                &mut img,
                f(x0 + 15, y_of(w)),
                f(x0 + box_w - 15, y_of(w)),
                0,
                BLACK,
            );
        }
        fill(&mut img, x0, y_of(q3), x0 + box_w, y_of(q1) + 1, colour);
        draw_line(
            &mut img,
            f(x0, y_of(med)),
            f(x0 + box_w, y_of(med)),
            1,
            BLACK,
        );
        for &x in &v {
            fill(&mut img, xm - 2, y_of(x) - 2, xm + 3, y_of(x) + 3, BLACK);
        }
    }
    img
}

/// `folds.png` of a cornell-eval report: the accuracy of each fold as a box plot, labelled with
/// the predictor.
pub fn fold_chart(report: &crate::eval::Report) -> RgbImage {
    let folds: Vec<f64> = report.folds.iter().filter_map(|f| f.accuracy).collect();
    box_plot(
        "ACCURACY PER FOLD",
        &[(report.predictor.chars().take(16).collect(), folds)],
    )
}

/// `agreement.png` (the 2 x 2 table) and `lift_by_scene.png` (one bar per scene, labelled with
/// `predictor`) of a synth-set evaluation's physics half.
pub fn physics_charts(
    physics: &crate::eval::PhysicsReport,
    predictor: &str,
) -> (RgbImage, RgbImage) {
    let agreement = agreement_chart("METRIC VS PHYSICS", &physics.agreement);
    let groups: Vec<(String, Vec<Option<f64>>)> = physics
        .by_scene
        .iter()
        .map(|(s, n, k)| (s.clone(), vec![Some(*k as f64 / (*n).max(1) as f64)]))
        .collect();
    let by_scene = bar_chart("LIFT SUCCESS BY SCENE", &[predictor.to_string()], &groups);
    (agreement, by_scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_draw_bars_cells_and_boxes_where_the_values_say() {
        let img = bar_chart(
            "LIFT",
            &["A".into()],
            &[
                ("BOX".into(), vec![Some(1.0)]),
                ("MUG".into(), vec![Some(0.0)]),
            ],
        );
        // The full bar reaches the right end of the plot; the empty one draws nothing there.
        let blue = SERIES[0];
        let row = |y: u32| {
            (0..img.width())
                .filter(|&x| img.get_pixel(x, y) == &blue)
                .count()
        };
        let first_bar_y = 40 + 20 + 5;
        assert!(row(first_bar_y) >= 400, "{}", row(first_bar_y));
        let a = Agreement {
            hit_lifted: 3,
            hit_not_lifted: 1,
            miss_lifted: 0,
            miss_not_lifted: 4,
        };
        let chart = agreement_chart("T", &a);
        assert!(chart.width() > 400 && chart.height() > 200);
        let b = box_plot("F", &[("X".into(), vec![0.2, 0.4, 0.6])]);
        // The median (0.4) line is black across the box.
        let y = (50 + 300 - (0.4f64 * 300.0).round() as i64) as u32;
        assert_eq!(b.get_pixel(60 + 25 + 30, y), &BLACK);
    }
}
