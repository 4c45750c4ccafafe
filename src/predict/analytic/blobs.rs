//! Connected regions of the object mask (4-connected, at least a minimum size) and the
//! geometry the baseline reads off each: border contact, centroid, major axis, extent along a
//! line.

/// A blob of object pixels.
pub(super) struct Blob {
    pub(super) pixels: Vec<(u32, u32)>,
}

/// 4-connected components of `mask` (row-major, `width` wide), at least `min_px` pixels.
pub(super) fn blobs(mask: &[bool], width: usize, min_px: usize) -> Vec<Blob> {
    let mut label = vec![false; mask.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len() {
        if !mask[start] || label[start] {
            continue;
        }
        label[start] = true;
        stack.push(start);
        let mut pixels = Vec::new();
        while let Some(i) = stack.pop() {
            let (x, y) = (i % width, i / width);
            pixels.push((x as u32, y as u32));
            let mut visit = |j: usize| {
                if mask[j] && !label[j] {
                    label[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < width {
                visit(i + 1);
            }
            if i >= width {
                visit(i - width);
            }
            if i + width < mask.len() {
                visit(i + width);
            }
        }
        if pixels.len() >= min_px {
            out.push(Blob { pixels });
        }
    }
    out
}

impl Blob {
    pub(super) fn touches_border(&self, width: usize, height: usize) -> bool {
        self.pixels
            .iter()
            .any(|&(x, y)| x == 0 || y == 0 || x as usize + 1 == width || y as usize + 1 == height)
    }

    pub(super) fn centroid(&self) -> (f64, f64) {
        let n = self.pixels.len() as f64;
        let (sx, sy) = self.pixels.iter().fold((0.0, 0.0), |(sx, sy), &(x, y)| {
            (sx + f64::from(x), sy + f64::from(y))
        });
        (sx / n, sy / n)
    }

    /// Angle of the major axis in image coordinates (atan2 of dy, dx, y down).
    pub(super) fn major_axis_rad(&self) -> f64 {
        let (cx, cy) = self.centroid();
        let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
        for &(x, y) in &self.pixels {
            let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
            sxx += dx * dx;
            syy += dy * dy;
            sxy += dx * dy;
        }
        0.5 * (2.0 * sxy).atan2(sxx - syy)
    }

    /// Extent of the blob along unit `dir` among pixels within `half_band` of the line through
    /// `at` along `dir`; and its extent along `dir` overall when `half_band` is infinite.
    pub(super) fn extent(
        &self,
        at: (f64, f64),
        dir: (f64, f64),
        half_band: f64,
    ) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(x, y) in &self.pixels {
            let (dx, dy) = (f64::from(x) - at.0, f64::from(y) - at.1);
            let along = dx * dir.0 + dy * dir.1;
            let across = -dx * dir.1 + dy * dir.0;
            if across.abs() <= half_band {
                lo = lo.min(along);
                hi = hi.max(along);
            }
        }
        (lo <= hi).then_some((lo, hi))
    }
}
