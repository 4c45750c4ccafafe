//! Candidate grasp rectangles for a rendered image of a known scene, for labelling (`synth`) and for
//! measuring a scene's ceiling (`ceiling`): the scene's table height is known, so this looks at
//! the truth of the scene, not like a predictor.
//!
//! - **Heights**: each pixel's back-projected point's height above the table top (NaN: no reading).
//! - **The object mask**: pixels more than `object_min_height_m` (1 mm, so a 2 mm card shows)
//!   above the table, or, in a noisy image, more than 4 sigma of its readings' noise
//!   ([`crate::perception::depth_noise`]: 5 mm for a Kinect-class camera at 0.6 m), so the table's scatter is
//!   not taken for objects.
//! - **Antipodal pairs across the object mask**: a boundary pixel of the mask, its inward normal
//!   (the direction to the centre of the mask pixels within 3 px), the line followed along it
//!   across the mask to where it leaves (gaps of up to 2 px crossed); kept when the normal there
//!   is within `antipodal_cone_deg` of the opposite direction (the two contacts face each other).
//!   The rectangle spans the pair, centred between them; its plate is the gripper's pad width at
//!   that depth.
//! - **Wall and rim pinches from depth edges**: the same construction from a pixel on a depth
//!   edge (a neighbour within 1 px lower by more than `edge_m`, or off the object), across the
//!   band of pixels within `band_m` of its height: from a mug's outer rim edge across its wall to
//!   the cavity; across a tape roll's wall; across a box's top.
//! - **Random**: centre uniform in the mask's bounding box grown by 20 px, angle uniform, opening
//!   15-120 px, plate 10-40 px.
//!
//! Every draw comes from the generator passed in, so a seed fixes the list.

use crate::grasp::Grasp5;
use crate::perception::rgbd::Rgbd;
use crate::util::rng::SplitMix64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Where a candidate came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateKind {
    /// An antipodal pair across the object mask.
    Antipodal,
    /// A pinch across a wall or rim, from a depth edge.
    Pinch,
    /// Uniformly random.
    Random,
}

impl CandidateKind {
    /// Every kind, in list order.
    pub const ALL: [CandidateKind; 3] = [
        CandidateKind::Antipodal,
        CandidateKind::Pinch,
        CandidateKind::Random,
    ];

    /// The snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            CandidateKind::Antipodal => "antipodal",
            CandidateKind::Pinch => "pinch",
            CandidateKind::Random => "random",
        }
    }
}

/// A candidate rectangle and its kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Candidate {
    /// Where it came from.
    pub kind: CandidateKind,
    /// The rectangle.
    pub rect: Grasp5,
}

/// Settings of the candidate generator; every default is on its field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CandidateConfig {
    /// Share of antipodal candidates (default 0.5).
    pub antipodal_share: f64,
    /// Share of pinches (default 0.25); the rest are random. A kind that finds fewer than its
    /// share leaves the rest to the next (antipodal, then pinch, then random).
    pub pinch_share: f64,
    /// Least height above the table of an object pixel, m (default 0.001).
    pub object_min_height_m: f64,
    /// A depth edge: a drop of more than this to a neighbour, m (default 0.01).
    pub edge_m: f64,
    /// The band of heights a pinch spans, around its edge pixel's height, m (default 0.015).
    pub band_m: f64,
    /// How far the two contact normals may be from facing each other, degrees (default 20).
    pub antipodal_cone_deg: f64,
    /// The gripper's pad width, m: the plate size of antipodal and pinch candidates (default 0.03).
    pub pad_width_m: f64,
}

impl Default for CandidateConfig {
    fn default() -> Self {
        Self {
            antipodal_share: 0.5,
            pinch_share: 0.25,
            object_min_height_m: 0.001,
            edge_m: 0.01,
            band_m: 0.015,
            antipodal_cone_deg: 20.0,
            pad_width_m: 0.03,
        }
    }
}

/// Each pixel's height above the table top, m, row-major (NaN: no reading or no camera).
pub fn heights_above(rgbd: &Rgbd, table_top_m: f64) -> Vec<f64> {
    let w = rgbd.width();
    let Some(camera) = rgbd.camera else {
        return vec![f64::NAN; (w * rgbd.height()) as usize];
    };
    rgbd.depth
        .as_slice()
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            if !d.is_finite() || d <= 0.0 {
                return f64::NAN;
            }
            let (u, v) = ((i as u32 % w) as f64, (i as u32 / w) as f64);
            camera.back_project_world(u, v, f64::from(d)).z - table_top_m
        })
        .collect()
}

/// How many sigmas of the image's depth noise an object pixel must stand above the table.
pub const MASK_NOISE_SIGMAS: f64 = 4.0;

/// Which pixels are object: more than `min_height_m` above the table.
pub fn object_mask(heights: &[f64], min_height_m: f64) -> Vec<bool> {
    heights.iter().map(|&h| h > min_height_m).collect()
}

/// A row-major image grid.
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    /// Width, px.
    pub width: i64,
    /// Height, px.
    pub height: i64,
}

impl Grid {
    /// The index of (x, y), if inside.
    pub fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && x < self.width && y < self.height)
            .then(|| (y * self.width + x) as usize)
    }
}

/// The direction from (x, y) towards the centre of the pixels `inside` accepts within 3 px: the
/// inward normal of a region's boundary. `None` when the neighbourhood is balanced or empty.
pub fn inward_normal(
    grid: Grid,
    inside: &dyn Fn(usize) -> bool,
    x: i64,
    y: i64,
) -> Option<(f64, f64)> {
    let (mut sx, mut sy) = (0.0, 0.0);
    for dy in -3i64..=3 {
        for dx in -3i64..=3 {
            if dx * dx + dy * dy > 9 {
                continue;
            }
            if grid.index(x + dx, y + dy).is_some_and(inside) {
                sx += dx as f64;
                sy += dy as f64;
            }
        }
    }
    let n = sx.hypot(sy);
    (n > 1e-9).then(|| (sx / n, sy / n))
}

/// From boundary pixel (x, y) along its inward normal across the region `inside` accepts: the
/// rectangle spanning the two contacts when their normals face each other within `cone_rad`.
/// `plate_px` sizes the plate.
pub fn antipodal_from(
    grid: Grid,
    inside: &dyn Fn(usize) -> bool,
    x: i64,
    y: i64,
    cone_rad: f64,
    plate_px: f64,
) -> Option<Grasp5> {
    let (nx, ny) = inward_normal(grid, inside, x, y)?;
    let at = |t: f64| {
        let (px, py) = (x as f64 + t * nx, y as f64 + t * ny);
        grid.index(px.round() as i64, py.round() as i64)
            .is_some_and(inside)
    };
    let (mut t, mut last_in, mut gap) = (0.0, 0.0, 0);
    let limit = (grid.width + grid.height) as f64;
    while gap <= 2 && t < limit {
        t += 1.0;
        if at(t) {
            last_in = t;
            gap = 0;
        } else {
            gap += 1;
        }
    }
    if last_in < 1.0 {
        return None;
    }
    let (qx, qy) = (
        (x as f64 + last_in * nx).round() as i64,
        (y as f64 + last_in * ny).round() as i64,
    );
    let (mx, my) = inward_normal(grid, inside, qx, qy)?;
    // The far contact's inward normal must point back along -n.
    if -(mx * nx + my * ny) < cone_rad.cos() {
        return None;
    }
    Some(Grasp5::new(
        x as f64 + last_in / 2.0 * nx,
        y as f64 + last_in / 2.0 * ny,
        (-ny).atan2(nx),
        last_in + 1.0,
        plate_px,
    ))
}

/// The gripper's pad width in pixels at the depth of pixel `i`.
fn plate_px(rgbd: &Rgbd, i: usize, pad_width_m: f64) -> f64 {
    let fx = rgbd.camera.map_or(525.0, |c| c.intrinsics.fx);
    let d = f64::from(rgbd.depth.as_slice()[i]);
    (pad_width_m * fx / d.max(0.05)).clamp(3.0, 200.0)
}

/// Up to `count` antipodal candidates from `starts` across a region: pixel `j` is in the region
/// of start `p` when `region(p, j)`.
fn sample_pairs(
    rgbd: &Rgbd,
    starts: &[usize],
    region: &dyn Fn(usize, usize) -> bool,
    count: usize,
    config: &CandidateConfig,
    rng: &mut SplitMix64,
) -> Vec<Grasp5> {
    let grid = Grid {
        width: i64::from(rgbd.width()),
        height: i64::from(rgbd.height()),
    };
    let mut out = Vec::new();
    if starts.is_empty() {
        return out;
    }
    let cone = config.antipodal_cone_deg.to_radians();
    for _ in 0..count * 20 {
        if out.len() >= count {
            break;
        }
        let p = starts[rng.below(starts.len() as u64) as usize];
        let inside = |j: usize| region(p, j);
        let (x, y) = ((p as i64) % grid.width, (p as i64) / grid.width);
        if let Some(r) = antipodal_from(
            grid,
            &inside,
            x,
            y,
            cone,
            plate_px(rgbd, p, config.pad_width_m),
        ) {
            out.push(r);
        }
    }
    out
}

/// `count` candidates for a rendered image of a scene whose table top is at `table_top_m`, in the
/// shares of `config` (see the module docs), antipodal first, then pinches, then random. None when
/// nothing stands on the table.
pub fn candidates(
    rgbd: &Rgbd,
    table_top_m: f64,
    count: usize,
    config: &CandidateConfig,
    rng: &mut SplitMix64,
) -> Vec<Candidate> {
    let heights = heights_above(rgbd, table_top_m);
    let noise_m = crate::perception::depth_noise::image_noise_m(&rgbd.depth);
    let mask = object_mask(
        &heights,
        config.object_min_height_m.max(MASK_NOISE_SIGMAS * noise_m),
    );
    let grid = Grid {
        width: i64::from(rgbd.width()),
        height: i64::from(rgbd.height()),
    };
    let pixels: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    if pixels.is_empty() || count == 0 {
        return Vec::new();
    }
    let w = grid.width;
    let neighbours = |i: usize| {
        let (x, y) = (i as i64 % w, i as i64 / w);
        [(1, 0), (-1, 0), (0, 1), (0, -1)]
            .into_iter()
            .map(move |(dx, dy)| grid.index(x + dx, y + dy))
    };
    let boundary: Vec<usize> = pixels
        .iter()
        .copied()
        .filter(|&i| neighbours(i).any(|n| n.is_none_or(|n| !mask[n])))
        .collect();
    let edges: Vec<usize> = pixels
        .iter()
        .copied()
        .filter(|&i| {
            neighbours(i).any(|n| {
                // Off the image, off the object, no reading, or more than `edge_m` lower.
                n.is_none_or(|n| {
                    !mask[n]
                        || heights[n]
                            .partial_cmp(&(heights[i] - config.edge_m))
                            .is_none_or(|o| o == std::cmp::Ordering::Less)
                })
            })
        })
        .collect();
    let want_antipodal = ((count as f64) * config.antipodal_share).ceil() as usize;
    let want_pinch = ((count as f64) * config.pinch_share).round() as usize;
    let whole = |_: usize, j: usize| mask[j];
    let antipodal = sample_pairs(
        rgbd,
        &boundary,
        &whole,
        want_antipodal.min(count),
        config,
        rng,
    );
    let band = |p: usize, j: usize| mask[j] && (heights[j] - heights[p]).abs() <= config.band_m;
    let pinch_count = (want_pinch + want_antipodal - antipodal.len()).min(count - antipodal.len());
    let pinches = sample_pairs(rgbd, &edges, &band, pinch_count, config, rng);
    let mut out: Vec<Candidate> = antipodal
        .into_iter()
        .map(|rect| Candidate {
            kind: CandidateKind::Antipodal,
            rect,
        })
        .chain(pinches.into_iter().map(|rect| Candidate {
            kind: CandidateKind::Pinch,
            rect,
        }))
        .collect();
    let random = random_rectangles(&pixels, grid, count.saturating_sub(out.len()), rng);
    out.extend(random.into_iter().map(|rect| Candidate {
        kind: CandidateKind::Random,
        rect,
    }));
    out
}

/// `n` random rectangles over the box around the object's `pixels`, 20 px larger each way
/// (within the image): any angle, openings 15-120 px, plates 10-40 px.
fn random_rectangles(pixels: &[usize], grid: Grid, n: usize, rng: &mut SplitMix64) -> Vec<Grasp5> {
    let w = grid.width;
    let (mut x0, mut y0, mut x1, mut y1) = (w, grid.height, 0, 0);
    for &p in pixels {
        let (x, y) = (p as i64 % w, p as i64 / w);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    let (x0, y0) = ((x0 - 20).max(0) as f64, (y0 - 20).max(0) as f64);
    let (x1, y1) = (
        (x1 + 20).min(w - 1) as f64,
        (y1 + 20).min(grid.height - 1) as f64,
    );
    (0..n)
        .map(|_| {
            let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.unit_f64();
            Grasp5::new(
                u(x0, x1),
                u(y0, y1),
                u(-PI / 2.0, PI / 2.0),
                u(15.0, 120.0),
                u(10.0, 40.0),
            )
        })
        .collect()
}

/// The list a search that stops at the first lift tries (`ceiling`, `bench --ceiling`, `scene
/// ceiling-refs`): `count` candidates drawn from `seed`, their kinds [`interleaved`].
pub fn search_order(
    rgbd: &Rgbd,
    table_top_m: f64,
    count: usize,
    config: &CandidateConfig,
    seed: u64,
) -> Vec<Candidate> {
    let mut rng = SplitMix64::new(seed ^ crate::util::rng::tags::CEILING_CANDIDATES);
    interleaved(candidates(rgbd, table_top_m, count, config, &mut rng))
}

/// The candidates reordered so that the kinds alternate in proportion to their counts (for
/// searches that stop at the first success, so no kind waits behind another).
pub fn interleaved(candidates: Vec<Candidate>) -> Vec<Candidate> {
    let mut lists: Vec<std::collections::VecDeque<Candidate>> = CandidateKind::ALL
        .iter()
        .map(|k| {
            candidates
                .iter()
                .filter(|c| c.kind == *k)
                .copied()
                .collect()
        })
        .collect();
    let totals: Vec<usize> = lists.iter().map(|l| l.len()).collect();
    let mut taken = vec![0usize; lists.len()];
    let mut out = Vec::with_capacity(candidates.len());
    while out.len() < candidates.len() {
        // The kind furthest behind its share.
        let k = (0..lists.len())
            .filter(|&k| !lists[k].is_empty())
            .min_by(|&a, &b| {
                let fa = taken[a] as f64 / totals[a] as f64;
                let fb = taken[b] as f64 / totals[b] as f64;
                fa.total_cmp(&fb)
            })
            .expect("some list is not empty");
        out.push(lists[k].pop_front().expect("not empty"));
        taken[k] += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disk(grid: Grid, cx: f64, cy: f64, r: f64) -> Vec<bool> {
        (0..grid.width * grid.height)
            .map(|i| {
                let (x, y) = ((i % grid.width) as f64, (i / grid.width) as f64);
                (x - cx).hypot(y - cy) <= r
            })
            .collect()
    }

    #[test]
    fn antipodal_pairs_of_a_disk_are_diameters_and_of_a_ring_cross_the_wall() {
        let grid = Grid {
            width: 80,
            height: 80,
        };
        let mask = disk(grid, 40.0, 40.0, 20.0);
        let inside = |j: usize| mask[j];
        // From the leftmost boundary pixel the pair runs through the centre to the right.
        let r = antipodal_from(grid, &inside, 20, 40, 20f64.to_radians(), 10.0).unwrap();
        assert!(
            (r.x_px - 40.0).abs() <= 0.5 && (r.y_px - 40.0).abs() <= 0.5,
            "{r:?}"
        );
        assert!((r.opening_px - 41.0).abs() <= 1.0, "{r:?}");
        assert!(r.angle_rad.abs() < 1e-9, "{r:?}");
        // A ring 20..26 px: from the outer edge the pair crosses the 7 px wall only.
        let outer = disk(grid, 40.0, 40.0, 26.0);
        let ring: Vec<bool> = outer.iter().zip(&mask).map(|(o, i)| *o && !*i).collect();
        let inside = |j: usize| ring[j];
        let r = antipodal_from(grid, &inside, 40, 14, 20f64.to_radians(), 10.0).unwrap();
        assert!((r.opening_px - 6.0).abs() <= 1.5, "{r:?}");
        assert!(
            (r.y_px - 17.0).abs() <= 1.0 && (r.x_px - 40.0).abs() <= 0.5,
            "{r:?}"
        );
        // Vertical closing: 90 degrees, wrapped to -90.
        assert!((r.angle_rad.abs() - PI / 2.0).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn interleaving_keeps_every_candidate_in_proportion() {
        let c = |kind, x| Candidate {
            kind,
            rect: Grasp5::new(x, 0.0, 0.0, 1.0, 1.0),
        };
        let list = vec![
            c(CandidateKind::Antipodal, 0.0),
            c(CandidateKind::Antipodal, 1.0),
            c(CandidateKind::Pinch, 2.0),
            c(CandidateKind::Random, 3.0),
        ];
        let kinds: Vec<CandidateKind> = interleaved(list).iter().map(|c| c.kind).collect();
        assert_eq!(
            kinds,
            [
                CandidateKind::Antipodal,
                CandidateKind::Pinch,
                CandidateKind::Random,
                CandidateKind::Antipodal
            ]
        );
    }
}
