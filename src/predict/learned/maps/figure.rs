//! A picture of a map network's four maps on one image (`simgrasp predict --maps FILE`), as the
//! reference code plots them (`utils/visualisation/plot.py` `plot_results`): side by side, the
//! network's input crop of the colour image with the decoded rectangles drawn on it, the raw
//! quality map (viridis, 0 to 1), the angle (hue over -90 to +90 degrees, as bright as the
//! quality, so where no grasp is the angle fades to black) and the opening (viridis, 0 to
//! [`WIDTH_SCALE_PX`] px). Each panel is the maps' size, in the maps' pixels, under a caption.

use super::{GraspMaps, WIDTH_SCALE_PX};
use crate::grasp::Grasp5;
use crate::util::draw::{angle_image, heat_image, label_strip};
use crate::util::error::{Error, Result};
use image::{GenericImage, Rgb, RgbImage};

/// Height of each panel's caption strip, pixels.
pub const CAPTION_PX: u32 = 20;

/// The four panels side by side: the colour image `rgb` resampled into the maps' pixels
/// (`to_image` maps a map pixel's centre to the image's; nearest pixel, black outside) with
/// `grasps` (in the maps' pixels, best first) drawn on it, then quality, angle and width.
pub fn maps_figure(
    rgb: &RgbImage,
    to_image: impl Fn(f64, f64) -> (f64, f64),
    maps: &GraspMaps,
    grasps: &[Grasp5],
) -> Result<RgbImage> {
    let (w, h) = (maps.width_px as u32, maps.height_px as u32);
    let input = RgbImage::from_fn(w, h, |u, v| {
        let (x, y) = to_image(f64::from(u), f64::from(v));
        let (x, y) = (x.round(), y.round());
        if x >= 0.0 && y >= 0.0 && x < f64::from(rgb.width()) && y < f64::from(rgb.height()) {
            *rgb.get_pixel(x as u32, y as u32)
        } else {
            Rgb([0, 0, 0])
        }
    });
    let angle: Vec<f32> = maps
        .sin2
        .iter()
        .zip(&maps.cos2)
        .map(|(s, c)| 0.5 * s.atan2(*c))
        .collect();
    let width_px: Vec<f32> = maps
        .width
        .iter()
        .map(|v| v * WIDTH_SCALE_PX as f32)
        .collect();
    let panels = [
        (
            crate::grasp::overlay::overlay(&input, &[], &[], grasps, grasps.len()),
            match grasps.len() {
                0 => "input, no grasp found".to_string(),
                1 => "input, the best grasp".to_string(),
                n => format!("input, the {n} best grasps"),
            },
        ),
        (
            heat_image(&maps.quality, w, h, 0.0, 1.0),
            "quality, 0 to 1".to_string(),
        ),
        (
            angle_image(&angle, &maps.quality, w, h),
            "angle, -90 to 90 deg (hue)".to_string(),
        ),
        (
            heat_image(&width_px, w, h, 0.0, WIDTH_SCALE_PX as f32),
            format!("opening, 0 to {WIDTH_SCALE_PX} px"),
        ),
    ];
    let mut figure = RgbImage::new(w * panels.len() as u32, h + CAPTION_PX);
    for (k, (panel, caption)) in panels.iter().enumerate() {
        let placing = |e: image::ImageError| Error::Render {
            message: format!("placing the {caption} panel: {e}"),
        };
        let mut captioned = RgbImage::new(w, h + CAPTION_PX);
        captioned.copy_from(panel, 0, CAPTION_PX).map_err(placing)?;
        label_strip(&mut captioned, caption, CAPTION_PX)?;
        figure
            .copy_from(&captioned, k as u32 * w, 0)
            .map_err(placing)?;
    }
    Ok(figure)
}
