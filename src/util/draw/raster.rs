//! Pixel drawing on RGB images: thick lines (clipped, bounded in length) and filled rectangles.

use image::{Rgb, RgbImage};

fn stamp(image: &mut RgbImage, x: f64, y: f64, radius: i64, colour: Rgb<u8>) {
    let (cx, cy) = (x.round() as i64, y.round() as i64);
    fill_rect(
        image,
        (cx - radius, cy - radius),
        (cx + radius + 1, cy + radius + 1),
        colour,
    );
}

/// Fills the pixels x in [from.0, to.0), y in [from.1, to.1), clipped to the image.
pub fn fill_rect(image: &mut RgbImage, from: (i64, i64), to: (i64, i64), colour: Rgb<u8>) {
    let (w, h) = (i64::from(image.width()), i64::from(image.height()));
    for y in from.1.max(0)..to.1.min(h) {
        for x in from.0.max(0)..to.0.min(w) {
            image.put_pixel(x as u32, y as u32, colour);
        }
    }
}

/// Draws a line of half-width `radius` pixels (0: one pixel wide) from `a` to `b` (pixel
/// coordinates), clipped to the image; a line with a non-finite end draws nothing.
pub fn line(image: &mut RgbImage, a: (f64, f64), b: (f64, f64), radius: i64, colour: Rgb<u8>) {
    if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
        return;
    }
    let length = (b.0 - a.0).hypot(b.1 - a.1);
    // Bounded: a line far longer than the image is not worth drawing pixel by pixel.
    let steps = ((length * 2.0).ceil() as usize).clamp(1, 20_000);
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        stamp(
            image,
            a.0 + t * (b.0 - a.0),
            a.1 + t * (b.1 - a.1),
            radius,
            colour,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_diagonal_covers_its_pixels_and_nothing_beside_it() {
        let mut img = RgbImage::new(10, 10);
        let white = Rgb([255, 255, 255]);
        line(&mut img, (0.0, 0.0), (9.0, 9.0), 0, white);
        for i in 0..10 {
            assert_eq!(*img.get_pixel(i, i), white);
        }
        // One pixel wide: 10 pixels in all.
        assert_eq!(img.pixels().filter(|p| **p == white).count(), 10);
        line(&mut img, (f64::NAN, 0.0), (5.0, 5.0), 3, Rgb([1, 2, 3]));
        assert!(img.pixels().all(|p| *p != Rgb([1, 2, 3])));
        fill_rect(&mut img, (-5, 8), (100, 100), Rgb([7, 7, 7]));
        assert_eq!(img.pixels().filter(|p| **p == Rgb([7, 7, 7])).count(), 20);
    }
}
