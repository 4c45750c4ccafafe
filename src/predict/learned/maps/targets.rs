//! Training targets of the map networks, drawn as the reference code draws them (dougsm/ggcnn and
//! skumra/robotic-grasping, `utils/dataset_processing/grasp.py` `GraspRectangles.draw` with
//! `compact_polygon_coords`): for each positive rectangle, in the network input's frame, the pixels
//! whose centres fall inside its **centre third** (the middle third of the opening, the whole plate
//! size) get quality 1, cos 2θ and sin 2θ of its angle, and its opening clipped to
//! [0, [`WIDTH_SCALE_PX`]] divided by it; every other pixel is 0 in all four maps. A centre on
//! the third's edge is inside. Where rectangles
//! overlap, the later one wins (the reference's order: the label file's).

use super::decode::WidthReading;
use super::{GraspMaps, WIDTH_SCALE_PX};
use crate::grasp::Grasp5;
use crate::predict::learned::config::WidthLoss;

impl WidthLoss {
    /// How the width map of a network trained this way is read. The predictor and training's
    /// validation both read simgrasp's own map networks this way.
    pub fn reading(self) -> WidthReading {
        match self {
            WidthLoss::Everywhere => WidthReading::Conditional,
            WidthLoss::Grasps => WidthReading::Reference,
        }
    }
}

/// Whether the pixel centre (u, v) lies inside the centre third of `g`.
fn in_centre_third(g: &Grasp5, u: f64, v: f64) -> bool {
    let (sin, cos) = g.angle_rad.sin_cos();
    // Closing direction on screen (y down) and the plate direction across it.
    let (dx, dy) = (u - g.x_px, v - g.y_px);
    let along = dx * cos - dy * sin;
    let across = dx * sin + dy * cos;
    // Centres on the edge count as inside, whatever the rounding of the rotation.
    const EDGE_PX: f64 = 1e-9;
    along.abs() <= g.opening_px / 6.0 + EDGE_PX && across.abs() <= g.plate_px / 2.0 + EDGE_PX
}

/// The indices of the pixels (row-major, `width_px` wide) whose centres lie inside the centre
/// third of `g`; none for an invalid rectangle.
fn centre_third_pixels(g: &Grasp5, width_px: usize, height_px: usize) -> Vec<usize> {
    if !g.is_valid() {
        return Vec::new();
    }
    // The pixels the centre third can reach: a box around the centre.
    let reach = (g.opening_px / 6.0).hypot(g.plate_px / 2.0).ceil();
    let x0 = (g.x_px - reach).floor().max(0.0) as usize;
    let y0 = (g.y_px - reach).floor().max(0.0) as usize;
    let x1 = ((g.x_px + reach).ceil() + 1.0).clamp(0.0, width_px as f64) as usize;
    let y1 = ((g.y_px + reach).ceil() + 1.0).clamp(0.0, height_px as f64) as usize;
    let mut out = Vec::new();
    for v in y0..y1 {
        for u in x0..x1 {
            if in_centre_third(g, u as f64, v as f64) {
                out.push(v * width_px + u);
            }
        }
    }
    out
}

/// The four target maps of `positives` (input-frame rectangles) on a `width_px` x `height_px` input.
pub fn target_maps(positives: &[Grasp5], width_px: usize, height_px: usize) -> GraspMaps {
    let mut maps = GraspMaps::zeros(width_px, height_px);
    for g in positives {
        let (c, s) = (
            (2.0 * g.angle_rad).cos() as f32,
            (2.0 * g.angle_rad).sin() as f32,
        );
        let w = (g.opening_px.clamp(0.0, WIDTH_SCALE_PX) / WIDTH_SCALE_PX) as f32;
        for i in centre_third_pixels(g, width_px, height_px) {
            maps.quality[i] = 1.0;
            maps.cos2[i] = c;
            maps.sin2[i] = s;
            maps.width[i] = w;
        }
    }
    maps
}

/// Where a candidate was tried ([`crate::predict::learned::config::QualityLoss::Tried`]): 1 at
/// every pixel inside the centre third of one of `tried` (the positives and the negatives,
/// input-frame rectangles), 0 elsewhere, on a `width_px` x `height_px` input.
pub fn tried_mask(tried: &[Grasp5], width_px: usize, height_px: usize) -> Vec<f32> {
    let mut mask = vec![0.0; width_px * height_px];
    for g in tried {
        for i in centre_third_pixels(g, width_px, height_px) {
            mask[i] = 1.0;
        }
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_horizontal_rectangle_marks_its_middle_third() {
        // Opening 60 along x: the third is 20 wide (|dx| <= 10); plate 10 (|dy| <= 5).
        let g = Grasp5::new(50.0, 40.0, 0.0, 60.0, 10.0);
        let maps = target_maps(&[g], 100, 80);
        let marked = maps.quality.iter().filter(|q| **q == 1.0).count();
        assert_eq!(marked, 21 * 11);
        let i = 40 * 100 + 50;
        assert_eq!(maps.cos2[i], 1.0);
        assert_eq!(maps.width[i], (60.0 / WIDTH_SCALE_PX) as f32);
        assert_eq!(maps.quality[40 * 100 + 61], 0.0);
        assert_eq!(maps.quality[46 * 100 + 50], 0.0);
        // Turned a quarter: the third runs along y now (|dy| <= 10, |dx| <= 5).
        let turned = target_maps(
            &[Grasp5::new(
                50.0,
                40.0,
                std::f64::consts::FRAC_PI_2,
                60.0,
                10.0,
            )],
            100,
            80,
        );
        assert_eq!(
            turned.quality.iter().filter(|q| **q == 1.0).count(),
            11 * 21
        );
        assert_eq!(turned.quality[50 * 100 + 50], 1.0);
        assert_eq!(turned.quality[40 * 100 + 56], 0.0);
        assert!((turned.cos2[40 * 100 + 50] + 1.0).abs() < 1e-6);
    }

    #[test]
    fn the_tried_mask_covers_every_centre_third_once() {
        // Two thirds on a 100 x 80 input: 21 x 11 at (50, 40) and, turned a quarter, 11 x 21 at
        // (20, 20); they do not meet, so 2 x 231 pixels, each 1 however many cover it.
        let a = Grasp5::new(50.0, 40.0, 0.0, 60.0, 10.0);
        let b = Grasp5::new(20.0, 20.0, std::f64::consts::FRAC_PI_2, 60.0, 10.0);
        let mask = tried_mask(&[a, b, a], 100, 80);
        assert_eq!(mask.iter().filter(|m| **m == 1.0).count(), 2 * 21 * 11);
        // Inside a's third (|dx| <= 10), just outside it (dx = 11), inside b's (|dy| <= 10).
        assert_eq!(mask[40 * 100 + 60], 1.0);
        assert_eq!(mask[40 * 100 + 61], 0.0);
        assert_eq!(mask[30 * 100 + 20], 1.0);
        // The mask is where the quality targets of the same rectangles are marked.
        let maps = target_maps(&[a, b], 100, 80);
        assert_eq!(mask, maps.quality);
    }

    #[test]
    fn openings_past_the_scale_are_clipped_and_edges_are_safe() {
        let g = Grasp5::new(2.0, 3.0, 0.3, 400.0, 30.0);
        let maps = target_maps(&[g], 20, 10);
        let i = 3 * 20 + 2;
        assert_eq!(maps.width[i], 1.0);
        assert_eq!(maps.quality[i], 1.0);
    }
}
