//! Text in DejaVu Sans (embedded in the binary; its licence is `assets/fonts/DejaVuSans-LICENSE.txt`),
//! registered with plotters once per process under [`FONT_FAMILY`] and as plotters' default
//! `sans-serif`, so charts and image labels use the same face.

use super::draw_error;
use crate::util::error::Result;
use image::{Rgb, RgbImage};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::sync::Once;

/// The family name charts ask plotters for.
pub const FONT_FAMILY: &str = "DejaVu Sans";

static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font (once; later calls return at once).
pub(super) fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for name in [FONT_FAMILY, "sans-serif"] {
            // The bytes are the committed DejaVuSans.ttf, checked by the tests: parsing cannot fail.
            register_font(name, FontStyle::Normal, FONT_BYTES)
                .unwrap_or_else(|_| panic!("the embedded font is not a TrueType font"));
        }
    });
}

/// The width of `text` at `size_px`, pixels.
pub fn text_width(text: &str, size_px: f64) -> u32 {
    ensure_font();
    let font = FontDesc::new(FontFamily::Name(FONT_FAMILY), size_px, FontStyle::Normal);
    font.box_size(text).map_or(0, |(w, _)| w)
}

/// Draws `text` with its top-left corner at (x, y), `size_px` high, clipped to the image.
pub fn text(
    image: &mut RgbImage,
    (x, y): (i32, i32),
    text: &str,
    size_px: f64,
    colour: Rgb<u8>,
) -> Result<()> {
    ensure_font();
    let size = image.dimensions();
    let area = BitMapBackend::<plotters::backend::RGBPixel>::with_buffer(image.as_mut(), size)
        .into_drawing_area();
    let colour = RGBColor(colour[0], colour[1], colour[2]);
    let style = TextStyle::from((FONT_FAMILY, size_px).into_font()).color(&colour);
    area.draw_text(text, &style, (x, y))
        .map_err(|e| draw_error("text", e))?;
    area.present().map_err(|e| draw_error("text", e))
}

/// A strip `height` pixels high across the image's top, darkened, with `label` written on it in
/// white (the replay frames' captions).
pub fn label_strip(image: &mut RgbImage, label: &str, height: u32) -> Result<()> {
    for y in 0..height.min(image.height()) {
        for x in 0..image.width() {
            let p = image.get_pixel_mut(x, y);
            *p = Rgb(p.0.map(|c| c / 4));
        }
    }
    let size = f64::from(height) * 0.7;
    text(
        image,
        (4, ((f64::from(height) - size) / 2.0).round() as i32),
        label,
        size,
        Rgb([255, 255, 255]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_inside_its_box_in_its_colour() {
        let mut img = RgbImage::new(200, 40);
        let red = Rgb([255, 0, 0]);
        text(&mut img, (10, 5), "Lift 42 mm", 20.0, red).unwrap();
        let width = text_width("Lift 42 mm", 20.0);
        assert!(width > 60 && width < 150, "{width}");
        let inked: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p[0] > 128 && p[1] == 0)
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(inked.len() > 50, "{}", inked.len());
        // Everything inked lies within the measured box (anti-aliasing may spill one pixel).
        let (x0, x1) = (
            inked.iter().map(|p| p.0).min().unwrap(),
            inked.iter().map(|p| p.0).max().unwrap(),
        );
        let (y0, y1) = (
            inked.iter().map(|p| p.1).min().unwrap(),
            inked.iter().map(|p| p.1).max().unwrap(),
        );
        // Left edge at x (to the glyph's side bearing), right edge at x + the measured width; the
        // ink of capitals and digits within a quarter of the size of y at the top and inside the
        // size below it.
        assert!(
            (10..=12).contains(&x0) && x1 <= 10 + width + 1 && x1 + 6 >= 10 + width,
            "{x0} {x1}"
        );
        assert!(y0 + 5 >= 5 && y1 <= 5 + 20 && y1 - y0 >= 10, "{y0} {y1}");
    }

    #[test]
    fn the_embedded_font_is_a_truetype_font_plotters_can_measure() {
        // A TrueType outline font (sfnt version 1.0) that plotters could register and measure.
        assert_eq!(&FONT_BYTES[..4], &[0, 1, 0, 0]);
        assert!(text_width("x", 10.0) > 0);
    }
}
