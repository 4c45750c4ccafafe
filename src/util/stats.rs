//! The statistics of success rates shared by every report: the Wilson score interval, the normal
//! tail, and the one-sided two-proportion test the unpaired regression gates use.

/// The significance level of the regression tests.
pub const REGRESSION_LEVEL: f64 = 0.01;

/// The 95% Wilson score interval of `k` successes in `n` trials ([0, 1] for n = 0).
///
/// Five of five: the interval's low end is n / (n + z^2) = 5 / (5 + 1.96^2) = 0.5655.
///
/// ```
/// let [low, high] = simgrasp::util::stats::wilson_95(5, 5);
/// assert!((low - 5.0 / (5.0 + 1.959_964f64.powi(2))).abs() < 1e-6 && high == 1.0);
/// ```
pub fn wilson_95(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// k of n as a proportion with its 95% Wilson interval (0 of 0: value 0, interval [0, 1]).
pub fn proportion(k: usize, n: usize) -> crate::util::draw::Proportion {
    let [low, high] = wilson_95(k, n);
    crate::util::draw::Proportion {
        value: if n == 0 { 0.0 } else { k as f64 / n as f64 },
        low,
        high,
    }
}

/// The standard normal upper tail, 1 - Phi(z) (Abramowitz and Stegun 26.2.17, error < 7.5e-8).
pub fn normal_upper_tail(z: f64) -> f64 {
    if z < 0.0 {
        return 1.0 - normal_upper_tail(-z);
    }
    let t = 1.0 / (1.0 + 0.231_641_9 * z);
    let poly = t
        * (0.319_381_530
            + t * (-0.356_563_782
                + t * (1.781_477_937 + t * (-1.821_255_978 + t * 1.330_274_429))));
    (-z * z / 2.0).exp() / (2.0 * std::f64::consts::PI).sqrt() * poly
}

/// One-sided p-value that the rate `k1/n1` is below `k0/n0` (two-proportion z-test, pooled).
pub fn p_value_below(k1: usize, n1: usize, k0: usize, n0: usize) -> f64 {
    if n1 == 0 || n0 == 0 {
        return 1.0;
    }
    let (p1, p0) = (k1 as f64 / n1 as f64, k0 as f64 / n0 as f64);
    let pooled = (k1 + k0) as f64 / (n1 + n0) as f64;
    let se = (pooled * (1.0 - pooled) * (1.0 / n1 as f64 + 1.0 / n0 as f64)).sqrt();
    if se == 0.0 {
        return if p1 < p0 { 0.0 } else { 1.0 };
    }
    normal_upper_tail((p0 - p1) / se)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values() {
        // 8 of 10: Wilson 95% interval [0.490, 0.943] (Newcombe 1998).
        let [lo, hi] = wilson_95(8, 10);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        assert_eq!(wilson_95(0, 0), [0.0, 1.0]);
        let [lo, hi] = wilson_95(0, 5);
        assert!(lo == 0.0 && (hi - 0.4345).abs() < 1e-3, "{hi}");
    }

    #[test]
    fn normal_tail_and_regression_test() {
        assert!((normal_upper_tail(1.959964) - 0.025).abs() < 1e-6);
        assert!((normal_upper_tail(0.0) - 0.5).abs() < 1e-7);
        // 2 of 10 now vs 9 of 10 before: clearly worse.
        assert!(p_value_below(2, 10, 9, 10) < 0.01);
        // 8 of 10 vs 9 of 10: noise. By hand: pooled p = 17/20, SE = sqrt(p (1 - p) (1/10 +
        // 1/10)) = 0.15969, z = 0.1 / SE = 0.62622, upper tail 0.26558.
        assert!((p_value_below(8, 10, 9, 10) - 0.265_584).abs() < 1e-5);
        // 2 of 10 vs 9 of 10: pooled p = 11/20, z = 0.7 / 0.22249 = 3.14627, tail 0.000827.
        assert!((p_value_below(2, 10, 9, 10) - 0.000_826_85).abs() < 1e-7);
        assert!((p_value_below(5, 10, 5, 10) - 0.5).abs() < 1e-7);
    }
}
