//! The surface a crop's objects stand on, fitted to its depth, so that a network can read
//! depth as height above that surface instead of as distance from a particular sensor.
//!
//! Why: the reference input, depth minus the crop's mean, carries whatever the depth's definition
//! and the camera's pose put under the objects. Cornell's widely used `d.tiff` is each point's
//! distance from the robot's base, not from the camera: across the 300 px centre crop of the 50
//! shared samples the table alone spans about 0.6 m (a slope of 2.1 mm per pixel and a curvature
//! of about 5 cm), ten times the height of the objects on it, while a rendered, camera-Z table is
//! flat or a plane. A network trained on one sees nothing it knows in the other. Subtracting the
//! support leaves what both share: the objects' height over the table, in metres.
//!
//! The fit: a quadratic surface d(u, v) = c0 + c1 u + c2 v + c3 u² + c4 u v + c5 v² in the crop's
//! coordinates scaled to [-1, 1], by least squares over valid readings on a grid of about 64 x 64,
//! then reweighted [`ITERATIONS`] times with Tukey's biweight (w = (1 - (r / 4.685 s)²)², 0 beyond),
//! s the residuals' scale, 1.4826 x their median absolute value, at least [`MIN_SCALE_M`]: an
//! M-estimate that the readings of the table, which are most of a crop, decide, and that gives
//! objects (nearer) and what lies beyond the table's edge (farther) no weight once they stand more
//! than 4.685 s off it. Fewer than [`MIN_READINGS`] readings, or a singular system: no surface, and
//! the caller falls back to its per-crop rule.

use nalgebra::{SMatrix, SVector};

/// Reweighted refits after the first, plain fit.
pub const ITERATIONS: usize = 12;

/// The smallest residual scale s, m: exact renders have none, and 4.685 s = 4.7 mm still keeps a
/// table's readings and drops a box's.
pub const MIN_SCALE_M: f64 = 0.001;

/// Tukey's biweight tuning constant (95% efficiency for normal residuals).
const TUKEY_C: f64 = 4.685;

/// The fewest readings a surface is fitted to.
pub const MIN_READINGS: usize = 48;

/// A quadratic surface over a square crop: depth in metres at input pixel (x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportSurface {
    coefficients: [f64; 6],
    half_px: f64,
}

impl SupportSurface {
    /// The surface's depth at input pixel (x, y), m.
    pub fn depth_m(&self, x: f64, y: f64) -> f64 {
        evaluate(
            &self.coefficients,
            x / self.half_px - 1.0,
            y / self.half_px - 1.0,
        )
    }
}

fn basis(u: f64, v: f64) -> SVector<f64, 6> {
    SVector::<f64, 6>::from([1.0, u, v, u * u, u * v, v * v])
}

fn solve(points: &[(f64, f64, f64)], weights: Option<&[f64]>) -> Option<[f64; 6]> {
    let mut normal = SMatrix::<f64, 6, 6>::zeros();
    let mut rhs = SVector::<f64, 6>::zeros();
    let mut count = 0usize;
    for (i, &(u, v, d)) in points.iter().enumerate() {
        let w = weights.map_or(1.0, |w| w[i]);
        if w > 0.0 {
            let b = basis(u, v);
            normal += b * b.transpose() * w;
            rhs += b * (d * w);
            count += 1;
        }
    }
    if count < MIN_READINGS {
        return None;
    }
    let x = normal.cholesky()?.solve(&rhs);
    x.iter().all(|c| c.is_finite()).then(|| x.into())
}

fn evaluate(c: &[f64; 6], u: f64, v: f64) -> f64 {
    c[0] + c[1] * u + c[2] * v + c[3] * u * u + c[4] * u * v + c[5] * v * v
}

/// The support under the valid readings of a `side` x `side` crop of depth (row-major, metres;
/// NaN or not positive = no reading), or `None` (see the module docs).
pub fn fit_support(depth_m: &[f32], side: usize) -> Option<SupportSurface> {
    if side < 2 || depth_m.len() != side * side {
        return None;
    }
    let half_px = (side as f64 - 1.0) / 2.0;
    let step = (side / 64).max(1);
    let mut all = Vec::new();
    for y in (0..side).step_by(step) {
        for x in (0..side).step_by(step) {
            let d = depth_m[y * side + x];
            if d.is_finite() && d > 0.0 {
                all.push((
                    x as f64 / half_px - 1.0,
                    y as f64 / half_px - 1.0,
                    f64::from(d),
                ));
            }
        }
    }
    let mut coefficients = solve(&all, None)?;
    let mut weights = vec![1.0; all.len()];
    for _ in 0..ITERATIONS {
        let residuals: Vec<f64> = all
            .iter()
            .map(|&(u, v, d)| d - evaluate(&coefficients, u, v))
            .collect();
        let mut magnitudes: Vec<f64> = residuals.iter().map(|r| r.abs()).collect();
        magnitudes.sort_by(f64::total_cmp);
        let scale = (1.4826 * magnitudes[magnitudes.len() / 2]).max(MIN_SCALE_M);
        for (w, r) in weights.iter_mut().zip(&residuals) {
            let z = r / (TUKEY_C * scale);
            *w = if z.abs() < 1.0 {
                (1.0 - z * z).powi(2)
            } else {
                0.0
            };
        }
        coefficients = solve(&all, Some(&weights))?;
    }
    Some(SupportSurface {
        coefficients,
        half_px,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curved, tilted table (the shape of Cornell's distance-from-base depth) with a block
    /// 40 mm nearer over a sixth of the crop, a strip beyond the table's edge 0.3 m farther, and
    /// holes.
    fn crop(side: usize, table: impl Fn(f64, f64) -> f64) -> Vec<f32> {
        let mut depth = vec![0f32; side * side];
        for y in 0..side {
            for x in 0..side {
                let mut d = table(x as f64, y as f64);
                if (20..60).contains(&x) && (30..70).contains(&y) {
                    d -= 0.04;
                }
                if y >= side - 6 {
                    d += 0.3;
                }
                depth[y * side + x] = if (x * 7 + y * 3) % 23 == 0 {
                    f32::NAN
                } else {
                    d as f32
                };
            }
        }
        depth
    }

    #[test]
    fn the_table_is_found_under_a_block_beside_an_edge() {
        let side = 100;
        let h = 49.5;
        let table = |x: f64, y: f64| {
            let (u, v) = (x / h - 1.0, y / h - 1.0);
            1.17 + 0.02 * u - 0.2 * v + 0.03 * u * u - 0.01 * u * v + 0.05 * v * v
        };
        let depth = crop(side, table);
        let surface = fit_support(&depth, side).expect("a table");
        for &(x, y) in &[(0.0, 0.0), (40.0, 50.0), (99.0, 10.0), (70.0, 99.0)] {
            // f32 storage of ~1.2 m rounds to 0.1 µm.
            assert!(
                (surface.depth_m(x, y) - table(x, y)).abs() < 1e-6,
                "({x}, {y}): {} against {}",
                surface.depth_m(x, y),
                table(x, y)
            );
        }
    }

    #[test]
    fn too_few_readings_give_no_surface() {
        let side = 10;
        let mut depth = vec![f32::NAN; side * side];
        for d in depth.iter_mut().take(MIN_READINGS - 1) {
            *d = 0.8;
        }
        assert_eq!(fit_support(&depth, side), None);
        assert_eq!(fit_support(&[0.8; 12], side), None);
    }
}
