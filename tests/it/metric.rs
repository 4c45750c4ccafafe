//! An independent check of the rectangle metric (issue 48, item 5): the exact Jaccard index
//! (polygon clipping, `grasp::jaccard`) against a rasterised one computed here from the
//! rectangles' centres, angles and sizes alone, and the hit rule at its two boundaries.
//!
//! The rasterisation brackets the truth: on a grid of `h` px cells, the cells whose four corners
//! lie in both rectangles are inside the intersection (both are convex), and every cell that meets
//! the intersection is among those no separating axis parts from either rectangle; the areas of
//! the rectangles are exact (opening x plate). So the Jaccard index lies in
//! [lo / (A + B - lo), hi / (A + B - hi)], lo and hi the two counts times h^2.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use simgrasp::grasp::{ANGLE_TOLERANCE_DEG, Grasp5, JACCARD_THRESHOLD, is_hit, jaccard};

/// A rectangle as this file reads it: centre, closing direction (image y down) and half sizes.
struct Frame {
    centre: (f64, f64),
    /// The closing direction and the plate direction, unit vectors.
    axes: [(f64, f64); 2],
    half: [f64; 2],
}

impl Frame {
    fn of(g: &Grasp5) -> Self {
        let (s, c) = g.angle_rad.sin_cos();
        Self {
            centre: (g.x_px, g.y_px),
            axes: [(c, -s), (-s, -c)],
            half: [g.opening_px / 2.0, g.plate_px / 2.0],
        }
    }

    /// `p` along each axis from the centre.
    fn local(&self, p: (f64, f64)) -> [f64; 2] {
        let (dx, dy) = (p.0 - self.centre.0, p.1 - self.centre.1);
        self.axes.map(|(ax, ay)| dx * ax + dy * ay)
    }

    fn contains(&self, p: (f64, f64)) -> bool {
        let l = self.local(p);
        l[0].abs() <= self.half[0] && l[1].abs() <= self.half[1]
    }

    fn corners(&self) -> [(f64, f64); 4] {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(a, b)| {
            let [(ux, uy), (vx, vy)] = self.axes;
            (
                self.centre.0 + a * self.half[0] * ux + b * self.half[1] * vx,
                self.centre.1 + a * self.half[0] * uy + b * self.half[1] * vy,
            )
        })
    }

    /// Whether an axis parts the cell `[x0, x0 + h] x [y0, y0 + h]` from this rectangle: one of
    /// the rectangle's two axes (all four cell corners beyond a side) or the grid's (all four
    /// rectangle corners beyond the cell).
    fn apart_from_cell(&self, x0: f64, y0: f64, h: f64) -> bool {
        let cell = [(x0, y0), (x0 + h, y0), (x0 + h, y0 + h), (x0, y0 + h)].map(|p| self.local(p));
        let beyond_rect = (0..2).any(|k| {
            cell.iter().all(|l| l[k] > self.half[k]) || cell.iter().all(|l| l[k] < -self.half[k])
        });
        let r = self.corners();
        let beyond_cell = r.iter().all(|p| p.0 > x0 + h)
            || r.iter().all(|p| p.0 < x0)
            || r.iter().all(|p| p.1 > y0 + h)
            || r.iter().all(|p| p.1 < y0);
        beyond_rect || beyond_cell
    }
}

/// The interval the rasterisation on `h` px cells puts the Jaccard index of `a` and `b` in.
fn rasterised_jaccard(a: &Grasp5, b: &Grasp5, h: f64) -> (f64, f64) {
    let (fa, fb) = (Frame::of(a), Frame::of(b));
    let corners: Vec<(f64, f64)> = fa.corners().into_iter().chain(fb.corners()).collect();
    let (x_min, x_max) = corners.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let (y_min, y_max) = corners.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    let (mut inside, mut meets) = (0u64, 0u64);
    let (nx, ny) = (
        ((x_max - x_min) / h).ceil() as i64,
        ((y_max - y_min) / h).ceil() as i64,
    );
    for i in 0..nx {
        for j in 0..ny {
            let (x0, y0) = (x_min + i as f64 * h, y_min + j as f64 * h);
            let cell = [(x0, y0), (x0 + h, y0), (x0 + h, y0 + h), (x0, y0 + h)];
            if cell.iter().all(|&p| fa.contains(p) && fb.contains(p)) {
                inside += 1;
                meets += 1;
            } else if !fa.apart_from_cell(x0, y0, h) && !fb.apart_from_cell(x0, y0, h) {
                meets += 1;
            }
        }
    }
    let area = |g: &Grasp5| g.opening_px * g.plate_px;
    let (lo, hi) = (
        inside as f64 * h * h,
        (meets as f64 * h * h).min(area(a).min(area(b))),
    );
    let sum = area(a) + area(b);
    (lo / (sum - lo), hi / (sum - hi))
}

fn config() -> Config {
    Config {
        cases: 48,
        rng_seed: RngSeed::Fixed(0x1a_cca2d),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// Any two rectangles near each other (sizes 10-120 px, any angles): the exact Jaccard index
    /// lies in the rasterised bracket, and the bracket is narrow enough to mean something.
    #[test]
    fn the_exact_jaccard_lies_in_the_rasterised_bracket(
        ax in 0.0f64..40.0, ay in 0.0f64..40.0, aa in -3.2f64..3.2, aw in 10.0f64..120.0, ap in 10.0f64..60.0,
        bx in 0.0f64..40.0, by in 0.0f64..40.0, ba in -3.2f64..3.2, bw in 10.0f64..120.0, bp in 10.0f64..60.0,
    ) {
        let a = Grasp5::new(100.0 + ax, 100.0 + ay, aa, aw, ap);
        let b = Grasp5::new(100.0 + bx, 100.0 + by, ba, bw, bp);
        let exact = jaccard(&a, &b);
        let (lo, hi) = rasterised_jaccard(&a, &b, 0.25);
        prop_assert!(lo - 1e-12 <= exact && exact <= hi + 1e-12, "{exact} not in [{lo}, {hi}] for {a:?} {b:?}");
        // The bracket's width is the boundary's cells over the union: a few percent here.
        prop_assert!(hi - lo < 0.1, "[{lo}, {hi}]");
    }
}

/// Two 40 x 20 px rectangles, one moved 24 px along its opening: they share 16 x 20 of
/// 64 x 20, a Jaccard of exactly 0.25, which does not exceed the threshold; moved 23.9 px they
/// share 16.1 of 63.9 and hit. The same rectangle turned just past 30 degrees does not hit; just
/// short of it, it does (its Jaccard with the original stays far above 0.25).
#[test]
fn the_hit_rule_at_its_boundaries() {
    assert_eq!((JACCARD_THRESHOLD, ANGLE_TOLERANCE_DEG), (0.25, 30.0));
    let truth = Grasp5::new(100.0, 80.0, 0.0, 40.0, 20.0);
    let moved = |d: f64| Grasp5::new(100.0 + d, 80.0, 0.0, 40.0, 20.0);
    assert_eq!(jaccard(&moved(24.0), &truth), 0.25);
    assert!(!is_hit(&moved(24.0), &[truth]));
    let just = jaccard(&moved(23.9), &truth);
    assert!((just - 16.1 / 63.9).abs() < 1e-12, "{just}");
    assert!(is_hit(&moved(23.9), &[truth]));
    let turned = |deg: f64| Grasp5::new(100.0, 80.0, deg.to_radians(), 40.0, 20.0);
    assert!(jaccard(&turned(30.0), &truth) > 0.5);
    // 30 degrees in radians is the double just below pi/6 (0.52359877559829881566 against
    // 0.52359877559829887308): truly under 30 degrees, so it hits; a micro-degree either side of
    // the boundary decides.
    assert!(is_hit(&turned(30.0), &[truth]));
    assert!(!is_hit(&turned(30.000001), &[truth]));
    assert!(is_hit(&turned(29.999999), &[truth]));
    // A half turn is the same grasp, either way round.
    assert!(is_hit(&turned(209.999999), &[truth]));
    assert!(!is_hit(&turned(210.000001), &[truth]));
    assert!(!is_hit(&turned(-30.000001), &[truth]));
}
