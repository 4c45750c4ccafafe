//! Candidate grasp rectangles for a rendered image, from its depth:
//!
//! - **The object mask**: pixels whose back-projected point lies more than 5 mm above the table
//!   top (the scene is known: this is labelling, not prediction).
//! - **Antipodal candidates** (the first 70%): a mask pixel and a closing direction, both uniform;
//!   from the pixel the line is followed both ways to the mask's edges (gaps of up to 2 px are
//!   crossed); the rectangle spans edge to edge, centred between them, its plate 2.5 cm as seen at
//!   that depth.
//! - **Random candidates** (the rest): centre uniform in the mask's bounding box grown by 20 px,
//!   angle uniform, opening 15-120 px, plate 10-40 px.

use crate::grasp::Grasp5;
use crate::rgbd::Rgbd;
use crate::rng::SplitMix64;
use std::f64::consts::PI;

/// Which pixels show an object standing on the table (row-major, `true` = object).
pub fn object_mask(rgbd: &Rgbd, table_top_m: f64) -> Vec<bool> {
    let Some(camera) = rgbd.camera else {
        return vec![false; (rgbd.width() * rgbd.height()) as usize];
    };
    let w = rgbd.width();
    rgbd.depth
        .as_slice()
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            if !d.is_finite() || d <= 0.0 {
                return false;
            }
            let (u, v) = ((i as u32 % w) as f64, (i as u32 / w) as f64);
            camera.back_project_world(u, v, f64::from(d)).z > table_top_m + 0.005
        })
        .collect()
}

/// `count` candidates for the image (see the module docs); none when the mask is empty.
pub fn candidates(rgbd: &Rgbd, mask: &[bool], count: usize, rng: &mut SplitMix64) -> Vec<Grasp5> {
    let (w, h) = (rgbd.width() as i64, rgbd.height() as i64);
    let pixels: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    if pixels.is_empty() {
        return Vec::new();
    }
    let inside = |x: f64, y: f64| {
        let (xi, yi) = (x.round() as i64, y.round() as i64);
        xi >= 0 && yi >= 0 && xi < w && yi < h && mask[(yi * w + xi) as usize]
    };
    let fx = rgbd.camera.map_or(525.0, |c| c.intrinsics.fx);
    let antipodal = (count * 7).div_ceil(10);
    let mut out = Vec::with_capacity(count);
    for _ in 0..antipodal {
        let p = pixels[rng.below(pixels.len() as u64) as usize];
        let (px, py) = ((p as i64 % w) as f64, (p as i64 / w) as f64);
        let angle = (rng.unit_f64() * 2.0 - 1.0) * PI / 2.0;
        let (dx, dy) = (angle.cos(), -angle.sin());
        let reach = |sign: f64| {
            let (mut t, mut last_in, mut gap) = (0.0, 0.0, 0);
            while gap <= 2 && t < (w + h) as f64 {
                t += 1.0;
                if inside(px + sign * t * dx, py + sign * t * dy) {
                    last_in = t;
                    gap = 0;
                } else {
                    gap += 1;
                }
            }
            last_in
        };
        let (a, b) = (reach(1.0), reach(-1.0));
        let centre = (px + (a - b) / 2.0 * dx, py + (a - b) / 2.0 * dy);
        let depth = f64::from(rgbd.depth.get(p as u32 % w as u32, p as u32 / w as u32));
        let plate = (0.025 * fx / depth.max(0.1)).clamp(5.0, 80.0);
        out.push(Grasp5::new(
            centre.0,
            centre.1,
            angle,
            (a + b).max(2.0),
            plate,
        ));
    }
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for &p in &pixels {
        let (x, y) = (p as i64 % w, p as i64 / w);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    let (x0, y0) = ((x0 - 20).max(0) as f64, (y0 - 20).max(0) as f64);
    let (x1, y1) = ((x1 + 20).min(w - 1) as f64, (y1 + 20).min(h - 1) as f64);
    while out.len() < count {
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.unit_f64();
        out.push(Grasp5::new(
            u(x0, x1),
            u(y0, y1),
            u(-PI / 2.0, PI / 2.0),
            u(15.0, 120.0),
            u(10.0, 40.0),
        ));
    }
    out
}
