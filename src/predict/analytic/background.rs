//! The surface the objects stand on, from the depth image alone: on a grid of cells, a
//! least-trimmed-squares quadric through the depth around each cell, so that objects covering
//! less than the rest of a window do not bias it.

use super::*;

/// The local background depth (see [`super`]'s docs), per cell.
pub(super) struct Background {
    pub(super) cell_px: f64,
    pub(super) cols: usize,
    pub(super) rows: usize,
    pub(super) depth_m: Vec<f64>,
}

/// Least-trimmed-squares quadric d = a + b x + c y + d x^2 + e x y + f y^2 through `points`
/// (x, y, d), evaluated at `at`: each of `iterations` refits keeps the `keep_fraction` of the points
/// the last fit explains best, so objects covering less than the rest of the window do not bias
/// it. A quadric, not a plane: Cornell's range-from-base depth curves by centimetres across a
/// window, which biases a plane by about a centimetre, the height of a flat object.
pub(super) fn trimmed_quadric_at(
    points: &[(f64, f64, f64)],
    at: (f64, f64),
    keep_fraction: f64,
    iterations: usize,
) -> Option<f64> {
    let mut keep = vec![true; points.len()];
    let mut residuals = vec![0.0; points.len()];
    // Offsets scaled to about [-1, 1] keep the normal equations well conditioned.
    let scale = points
        .iter()
        .map(|p| (p.0 - at.0).abs().max((p.1 - at.1).abs()))
        .fold(1.0, f64::max);
    let mut value = None;
    for _ in 0..iterations.max(1) {
        // Normal equations in coordinates relative to `at`, so the value there is the intercept.
        let mut m = nalgebra::Matrix6::<f64>::zeros();
        let mut rhs = nalgebra::Vector6::<f64>::zeros();
        for (&(x, y, d), _) in points.iter().zip(&keep).filter(|(_, k)| **k) {
            let f = quadric_terms(x - at.0, y - at.1, scale);
            m += f * f.transpose();
            rhs += f * d;
        }
        let Some(coef) = m.try_inverse().map(|inv| inv * rhs) else {
            // Too few or collinear points: fall back to the mean depth.
            let n = points.len() as f64;
            return (n > 0.0).then(|| points.iter().map(|p| p.2).sum::<f64>() / n);
        };
        value = Some(coef[0]);
        for (r, &(x, y, d)) in residuals.iter_mut().zip(points) {
            *r = (d - coef.dot(&quadric_terms(x - at.0, y - at.1, scale))).abs();
        }
        let mut sorted = residuals.clone();
        let keep_n = ((keep_fraction * points.len() as f64) as usize).clamp(3, points.len());
        let limit = *sorted
            .select_nth_unstable_by(keep_n - 1, |a, b| a.total_cmp(b))
            .1;
        for (k, r) in keep.iter_mut().zip(&residuals) {
            *k = *r <= limit;
        }
    }
    value
}

pub(super) fn quadric_terms(dx: f64, dy: f64, scale: f64) -> nalgebra::Vector6<f64> {
    let (x, y) = (dx / scale, dy / scale);
    nalgebra::Vector6::new(1.0, x, y, x * x, x * y, y * y)
}

impl Background {
    pub(super) fn estimate(rgbd: &Rgbd, config: &AnalyticConfig) -> Option<Background> {
        let depth = &rgbd.depth;
        let (w, h) = (depth.width() as usize, depth.height() as usize);
        let cell = config.cell_px.max(1) as usize;
        let (cols, rows) = (w.div_ceil(cell), h.div_ceil(cell));
        let step = config.sample_step_px.max(1) as usize;
        let mut samples: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); cols * rows];
        for y in (0..h).step_by(step) {
            for x in (0..w).step_by(step) {
                let d = f64::from(depth.get(x as u32, y as u32));
                if d.is_finite() && d > 0.0 {
                    samples[(y / cell) * cols + x / cell].push((x as f64, y as f64, d));
                }
            }
        }
        let radius = ((config.window_fraction * w as f64 / 2.0) / cell as f64).round() as usize;
        let mut window = Vec::new();
        let mut depth_m = vec![f64::NAN; cols * rows];
        let mut any = false;
        for r in 0..rows {
            for c in 0..cols {
                window.clear();
                for rr in r.saturating_sub(radius)..(r + radius + 1).min(rows) {
                    for cc in c.saturating_sub(radius)..(c + radius + 1).min(cols) {
                        window.extend_from_slice(&samples[rr * cols + cc]);
                    }
                }
                let centre = (
                    (c as f64 + 0.5) * cell as f64 - 0.5,
                    (r as f64 + 0.5) * cell as f64 - 0.5,
                );
                if let Some(d) =
                    trimmed_quadric_at(&window, centre, config.background_keep_fraction, 4)
                {
                    depth_m[r * cols + c] = d;
                    any = true;
                }
            }
        }
        any.then_some(Background {
            cell_px: cell as f64,
            cols,
            rows,
            depth_m,
        })
    }

    /// Bilinear interpolation between cell centres (NaN where a corner cell had no samples).
    pub(super) fn depth_at(&self, u: f64, v: f64) -> f64 {
        let fx = ((u + 0.5) / self.cell_px - 0.5).clamp(0.0, (self.cols - 1) as f64);
        let fy = ((v + 0.5) / self.cell_px - 0.5).clamp(0.0, (self.rows - 1) as f64);
        let (c0, r0) = (fx.floor() as usize, fy.floor() as usize);
        let (c1, r1) = ((c0 + 1).min(self.cols - 1), (r0 + 1).min(self.rows - 1));
        let (tx, ty) = (fx - c0 as f64, fy - r0 as f64);
        let at = |r: usize, c: usize| self.depth_m[r * self.cols + c];
        let top = at(r0, c0) * (1.0 - tx) + at(r0, c1) * tx;
        let bottom = at(r1, c0) * (1.0 - tx) + at(r1, c1) * tx;
        top * (1.0 - ty) + bottom * ty
    }
}
