//! Overlay pictures: ground truth and predictions drawn on the colour image, so a person can see at
//! a glance what a predictor did.
//!
//! Colour key: positive ground truth green, negative ground truth red (thin), the top prediction
//! yellow, further top-K predictions orange. The two plate edges of each rectangle (p1p2 and p3p0,
//! where the gripper's plates sit) are drawn thicker than its closing edges (p0p1, p2p3).

use crate::grasp::Grasp5;
use crate::util::draw::line as draw_line;
use image::{Rgb, RgbImage, imageops};

/// Positive ground truth.
pub const POSITIVE: Rgb<u8> = Rgb([40, 220, 60]);
/// Negative ground truth.
pub const NEGATIVE: Rgb<u8> = Rgb([230, 40, 40]);
/// The top prediction.
pub const TOP_PREDICTION: Rgb<u8> = Rgb([255, 230, 0]);
/// Further predictions within the top K.
pub const OTHER_PREDICTION: Rgb<u8> = Rgb([255, 140, 0]);

/// Draws one rectangle: plates thick, closing edges thin.
pub fn draw_rectangle(image: &mut RgbImage, rect: &Grasp5, colour: Rgb<u8>, plate_radius: i64) {
    let v = rect.vertices();
    let p = |i: usize| (v[i].x, v[i].y);
    draw_line(image, p(0), p(1), 0, colour);
    draw_line(image, p(2), p(3), 0, colour);
    draw_line(image, p(1), p(2), plate_radius, colour);
    draw_line(image, p(3), p(0), plate_radius, colour);
}

/// The colour image with ground truth and the first `top_k` predictions drawn on it.
pub fn overlay(
    rgb: &RgbImage,
    positives: &[Grasp5],
    negatives: &[Grasp5],
    predictions: &[Grasp5],
    top_k: usize,
) -> RgbImage {
    let mut image = rgb.clone();
    for r in negatives {
        draw_rectangle(&mut image, r, NEGATIVE, 0);
    }
    for r in positives {
        draw_rectangle(&mut image, r, POSITIVE, 1);
    }
    for (i, r) in predictions.iter().take(top_k).enumerate().rev() {
        let colour = if i == 0 {
            TOP_PREDICTION
        } else {
            OTHER_PREDICTION
        };
        draw_rectangle(&mut image, r, colour, 1);
    }
    image
}

/// Tiles images (each scaled to `tile_width` wide) into a sheet `columns` wide.
pub fn contact_sheet(images: &[RgbImage], columns: usize, tile_width: u32) -> Option<RgbImage> {
    let first = images.first()?;
    let tile_height = (f64::from(first.height()) * f64::from(tile_width) / f64::from(first.width()))
        .round()
        .max(1.0) as u32;
    let columns = columns.clamp(1, images.len());
    let rows = images.len().div_ceil(columns);
    let gap = 4;
    let mut sheet = RgbImage::from_pixel(
        columns as u32 * (tile_width + gap) + gap,
        rows as u32 * (tile_height + gap) + gap,
        Rgb([30, 30, 30]),
    );
    for (i, image) in images.iter().enumerate() {
        let tile = imageops::resize(
            image,
            tile_width,
            tile_height,
            imageops::FilterType::Triangle,
        );
        let (col, row) = ((i % columns) as u32, (i / columns) as u32);
        imageops::replace(
            &mut sheet,
            &tile,
            i64::from(gap + col * (tile_width + gap)),
            i64::from(gap + row * (tile_height + gap)),
        );
    }
    Some(sheet)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_plates_where_the_vertices_say() {
        let rgb = RgbImage::new(100, 100);
        let truth = Grasp5::new(50.0, 50.0, 0.0, 40.0, 20.0);
        let out = overlay(&rgb, &[truth], &[], &[], 1);
        // Plates are the vertical edges at x = 30 and x = 70 (closing along x).
        assert_eq!(*out.get_pixel(30, 50), POSITIVE);
        assert_eq!(*out.get_pixel(70, 45), POSITIVE);
        // The inside is untouched.
        assert_eq!(*out.get_pixel(50, 50), Rgb([0, 0, 0]));
        let pred = overlay(&rgb, &[], &[], &[truth], 1);
        assert_eq!(*pred.get_pixel(50, 40), TOP_PREDICTION);
    }

    #[test]
    fn sheet_has_the_tiles() {
        let a = RgbImage::from_pixel(64, 48, Rgb([255, 0, 0]));
        let sheet = contact_sheet(&[a.clone(), a.clone(), a], 2, 32).unwrap();
        assert_eq!(sheet.dimensions(), (2 * 36 + 4, 2 * 28 + 4));
        assert_eq!(*sheet.get_pixel(10, 10), Rgb([255, 0, 0]));
        assert!(contact_sheet(&[], 2, 32).is_none());
    }
}
