//! The Cornell rectangle metric: the exact Jaccard index of two rotated rectangles (convex polygon
//! clipping, not rasterisation), the angle difference modulo a half turn, and the hit rule.
//!
//! A prediction hits when, for SOME positive ground-truth rectangle, the angle difference is below
//! 30 degrees AND the Jaccard index exceeds 0.25 (Jiang, Moseson and Saxena 2011; Lenz et al. 2015).

use super::rect::{Grasp5, PointPx, wrap_half_turn};

/// The angle tolerance of the rectangle metric, degrees (strictly less than).
pub const ANGLE_TOLERANCE_DEG: f64 = 30.0;
/// The Jaccard threshold of the rectangle metric (strictly greater than).
pub const JACCARD_THRESHOLD: f64 = 0.25;

/// The absolute difference of two grasp angles modulo pi, radians, in [0, pi/2].
pub fn angle_difference_rad(a_rad: f64, b_rad: f64) -> f64 {
    wrap_half_turn(a_rad - b_rad).abs()
}

/// Shoelace area of a polygon, positive when counter-clockwise in a y-up frame.
fn signed_area(points: &[PointPx]) -> f64 {
    let n = points.len();
    let mut twice = 0.0;
    for i in 0..n {
        let (p, q) = (points[i], points[(i + 1) % n]);
        twice += p.x * q.y - q.x * p.y;
    }
    twice / 2.0
}

/// The rectangle's vertices ordered with positive signed area.
fn positively_oriented(rect: &Grasp5) -> [PointPx; 4] {
    let mut v = rect.vertices();
    if signed_area(&v) < 0.0 {
        v.reverse();
    }
    v
}

/// Area of the intersection of two convex quadrilaterals, both positively oriented, by
/// Sutherland-Hodgman clipping of `subject` against each edge of `clip`.
fn intersection_area(subject: &[PointPx; 4], clip: &[PointPx; 4]) -> f64 {
    // A convex quad clipped by a convex quad has at most 8 vertices; each pass adds at most one.
    const CAP: usize = 12;
    let mut current = [PointPx::new(0.0, 0.0); CAP];
    let mut next = [PointPx::new(0.0, 0.0); CAP];
    current[..4].copy_from_slice(subject);
    let mut len = 4;
    for e in 0..4 {
        let (a, b) = (clip[e], clip[(e + 1) % 4]);
        let (ex, ey) = (b.x - a.x, b.y - a.y);
        // Positive: inside (to the left of a->b for a positively oriented polygon).
        let side = |p: PointPx| ex * (p.y - a.y) - ey * (p.x - a.x);
        let mut out = 0;
        for i in 0..len {
            let p = current[i];
            let q = current[(i + 1) % len];
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                next[out] = p;
                out += 1;
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let t = sp / (sp - sq);
                next[out] = PointPx::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y));
                out += 1;
            }
        }
        len = out;
        if len < 3 {
            return 0.0;
        }
        std::mem::swap(&mut current, &mut next);
    }
    signed_area(&current[..len]).max(0.0)
}

/// The exact Jaccard index (intersection over union) of two rotated rectangles, in [0, 1].
/// Degenerate rectangles (zero or non-finite area) have Jaccard 0 with anything.
///
/// Two 40 x 20 px rectangles, one moved 20 px along its opening: they share 20 x 20 of
/// 40 x 20 + 40 x 20 - 20 x 20 = 1200 px^2, a Jaccard of 1/3.
///
/// ```
/// use simgrasp::grasp::{Grasp5, jaccard};
/// let a = Grasp5::new(100.0, 80.0, 0.0, 40.0, 20.0);
/// let b = Grasp5::new(120.0, 80.0, 0.0, 40.0, 20.0);
/// assert!((jaccard(&a, &b) - 400.0 / 1200.0).abs() < 1e-12);
/// ```
pub fn jaccard(a: &Grasp5, b: &Grasp5) -> f64 {
    let (area_a, area_b) = (a.area_px2(), b.area_px2());
    if !(area_a > 0.0 && area_b > 0.0 && area_a.is_finite() && area_b.is_finite()) {
        return 0.0;
    }
    // Circumscribed circles apart: no overlap, no clipping needed.
    let reach = (a.opening_px.hypot(a.plate_px) + b.opening_px.hypot(b.plate_px)) / 2.0;
    if (a.x_px - b.x_px).hypot(a.y_px - b.y_px) >= reach {
        return 0.0;
    }
    let inter = intersection_area(&positively_oriented(a), &positively_oriented(b));
    let union = area_a + area_b - inter;
    if union <= 0.0 {
        0.0
    } else {
        (inter / union).clamp(0.0, 1.0)
    }
}

/// How one prediction compares with one ground-truth rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    /// Index of the ground-truth rectangle in the list it was compared with.
    pub truth_index: usize,
    /// Jaccard index, in [0, 1].
    pub jaccard: f64,
    /// Angle difference modulo pi, degrees, in [0, 90].
    pub angle_diff_deg: f64,
}

impl Match {
    /// True when this pair satisfies the rectangle metric.
    pub fn is_hit(&self) -> bool {
        self.angle_diff_deg < ANGLE_TOLERANCE_DEG && self.jaccard > JACCARD_THRESHOLD
    }
}

/// Compares `prediction` with every positive ground-truth rectangle and returns the best match:
/// among the rectangles it hits, the one of highest Jaccard; if it hits none, the one of highest
/// Jaccard (ties: the smaller angle difference, then the first). `None` when `positives` is empty.
pub fn best_match(prediction: &Grasp5, positives: &[Grasp5]) -> Option<Match> {
    let mut best: Option<Match> = None;
    for (truth_index, truth) in positives.iter().enumerate() {
        let candidate = Match {
            truth_index,
            jaccard: jaccard(prediction, truth),
            angle_diff_deg: angle_difference_rad(prediction.angle_rad, truth.angle_rad)
                .to_degrees(),
        };
        let better = match &best {
            None => true,
            Some(current) => {
                let key = |m: &Match| (m.is_hit(), m.jaccard, -m.angle_diff_deg);
                key(&candidate) > key(current)
            }
        };
        if better {
            best = Some(candidate);
        }
    }
    best
}

/// The rectangle metric: true when `prediction` hits some rectangle of `positives`.
pub fn is_hit(prediction: &Grasp5, positives: &[Grasp5]) -> bool {
    best_match(prediction, positives).is_some_and(|m| m.is_hit())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() < tol
    }

    #[test]
    fn identical_rectangles_have_jaccard_one() {
        let g = Grasp5::new(320.0, 240.0, 0.7, 60.0, 25.0);
        assert!(close(jaccard(&g, &g), 1.0, 1e-12));
    }

    #[test]
    fn half_shifted_rectangle_has_jaccard_one_third() {
        // Shift by half the opening along the closing direction: overlap 1/2, union 3/2.
        let a = Grasp5::new(100.0, 100.0, 0.0, 40.0, 20.0);
        let b = Grasp5::new(120.0, 100.0, 0.0, 40.0, 20.0);
        assert!(close(jaccard(&a, &b), 1.0 / 3.0, 1e-12));
        // The same, rotated 30 degrees with the shift along the rotated axis.
        let angle: f64 = PI / 6.0;
        let (dx, dy) = (20.0 * angle.cos(), -20.0 * angle.sin());
        let c = Grasp5::new(100.0, 100.0, angle, 40.0, 20.0);
        let d = Grasp5::new(100.0 + dx, 100.0 + dy, angle, 40.0, 20.0);
        assert!(close(jaccard(&c, &d), 1.0 / 3.0, 1e-9));
    }

    #[test]
    fn disjoint_and_touching_rectangles_have_jaccard_zero() {
        let a = Grasp5::new(100.0, 100.0, 0.3, 40.0, 20.0);
        let b = Grasp5::new(300.0, 100.0, 0.3, 40.0, 20.0);
        assert_eq!(jaccard(&a, &b), 0.0);
        let c = Grasp5::new(0.0, 0.0, 0.0, 10.0, 10.0);
        let d = Grasp5::new(10.0, 0.0, 0.0, 10.0, 10.0);
        assert!(close(jaccard(&c, &d), 0.0, 1e-12));
    }

    #[test]
    fn quarter_turn_of_a_rectangle() {
        // 40x20 and its 90-degree turn about the same centre: intersection 20x20 = 400,
        // union 800 + 800 - 400 = 1200.
        let a = Grasp5::new(50.0, 50.0, 0.0, 40.0, 20.0);
        let b = Grasp5::new(50.0, 50.0, PI / 2.0, 40.0, 20.0);
        assert!(close(jaccard(&a, &b), 1.0 / 3.0, 1e-12));
        assert!(close(
            angle_difference_rad(a.angle_rad, b.angle_rad),
            PI / 2.0,
            1e-12
        ));
        // A square turned 90 degrees is itself.
        let s = Grasp5::new(50.0, 50.0, 0.2, 30.0, 30.0);
        let t = Grasp5::new(50.0, 50.0, 0.2 + PI / 2.0, 30.0, 30.0);
        assert!(close(jaccard(&s, &t), 1.0, 1e-9));
    }

    #[test]
    fn a_square_turned_45_degrees_over_itself() {
        // Octagon of a unit square and its 45-degree turn: area 2(sqrt2 - 1); IoU = that / (2 - it).
        let a = Grasp5::new(0.0, 0.0, 0.0, 1.0, 1.0);
        let b = Grasp5::new(0.0, 0.0, PI / 4.0, 1.0, 1.0);
        let octagon = 2.0 * (2f64.sqrt() - 1.0);
        assert!(close(jaccard(&a, &b), octagon / (2.0 - octagon), 1e-12));
    }

    #[test]
    fn angle_difference_wraps_across_the_quarter_turn() {
        let a = 89f64.to_radians();
        let b = (-89f64).to_radians();
        assert!(close(angle_difference_rad(a, b).to_degrees(), 2.0, 1e-9));
        assert!(close(angle_difference_rad(0.0, PI).to_degrees(), 0.0, 1e-9));
        assert!(close(angle_difference_rad(0.1, -0.2), 0.3, 1e-12));
        // Rectangles either side of the wrap are the same grasp, nearly.
        let p = Grasp5::new(100.0, 100.0, a, 50.0, 20.0);
        let t = Grasp5::new(100.0, 100.0, b, 50.0, 20.0);
        assert!(is_hit(&p, &[t]));
    }

    #[test]
    fn hit_rule_needs_both_conditions() {
        let truth = Grasp5::new(100.0, 100.0, 0.0, 40.0, 20.0);
        // Same place, 29 degrees: hit; 31 degrees: miss even though the overlap is large.
        let turned_29 = Grasp5::new(100.0, 100.0, 29f64.to_radians(), 40.0, 20.0);
        let turned_31 = Grasp5::new(100.0, 100.0, 31f64.to_radians(), 40.0, 20.0);
        assert!(is_hit(&turned_29, &[truth]));
        assert!(!is_hit(&turned_31, &[truth]));
        // Right angle, far away: miss.
        let far = Grasp5::new(200.0, 100.0, 0.0, 40.0, 20.0);
        assert!(!is_hit(&far, &[truth]));
        // Miss one truth, hit another: hit.
        assert!(is_hit(&far, &[truth, far]));
        assert!(!is_hit(&truth, &[]));
    }

    #[test]
    fn best_match_prefers_a_hit_over_a_larger_overlap() {
        let prediction = Grasp5::new(100.0, 100.0, 0.0, 40.0, 20.0);
        let big_overlap_wrong_angle = Grasp5::new(100.0, 100.0, 0.8, 40.0, 20.0);
        let smaller_overlap_right_angle = Grasp5::new(110.0, 100.0, 0.0, 40.0, 20.0);
        let m = best_match(
            &prediction,
            &[big_overlap_wrong_angle, smaller_overlap_right_angle],
        )
        .unwrap();
        assert_eq!(m.truth_index, 1);
        assert!(m.is_hit());
    }

    fn arb_rect() -> impl Strategy<Value = Grasp5> {
        (
            0.0..200.0f64,
            0.0..200.0f64,
            -4.0..4.0f64,
            1.0..120.0f64,
            1.0..80.0f64,
        )
            .prop_map(|(x, y, a, w, h)| Grasp5::new(x, y, a, w, h))
    }

    proptest! {
        #[test]
        fn jaccard_is_symmetric_and_bounded(a in arb_rect(), b in arb_rect()) {
            let ab = jaccard(&a, &b);
            let ba = jaccard(&b, &a);
            prop_assert!((0.0..=1.0).contains(&ab));
            prop_assert!((ab - ba).abs() < 1e-9, "{} vs {}", ab, ba);
        }

        #[test]
        fn jaccard_with_itself_is_one(a in arb_rect()) {
            prop_assert!((jaccard(&a, &a) - 1.0).abs() < 1e-9);
        }

        #[test]
        fn jaccard_is_invariant_under_a_common_shift(a in arb_rect(), b in arb_rect(), dx in -50.0..50.0f64, dy in -50.0..50.0f64) {
            let shift = |g: Grasp5| Grasp5::new(g.x_px + dx, g.y_px + dy, g.angle_rad, g.opening_px, g.plate_px);
            prop_assert!((jaccard(&a, &b) - jaccard(&shift(a), &shift(b))).abs() < 1e-9);
        }

        #[test]
        fn contained_rectangle_has_area_ratio(a in arb_rect(), s in 0.1..1.0f64) {
            let inner = Grasp5::new(a.x_px, a.y_px, a.angle_rad, a.opening_px * s, a.plate_px * s);
            prop_assert!((jaccard(&a, &inner) - s * s).abs() < 1e-9);
        }
    }
}
