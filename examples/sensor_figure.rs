//! `docs/img/sensor_models.png`: one scene as rendered and through the sensor models, colour above
//! depth (grey from near to far, red where the camera reads nothing), each at half size.
//!
//! ```sh
//! cargo run --release --example sensor_figure -- scenes/clutter.ron docs/img/sensor_models.png
//! ```

use image::{Rgb, RgbImage, imageops};
use simgrasp::perception::sensor::SensorModel;

/// Depth as grey (near light, far dark, over the image's own range), red where it is missing.
fn depth_picture(depth: &simgrasp::DepthImage) -> RgbImage {
    let valid: Vec<f32> = depth
        .as_slice()
        .iter()
        .copied()
        .filter(|d| d.is_finite())
        .collect();
    let lo = valid.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = valid.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    RgbImage::from_fn(depth.width(), depth.height(), |x, y| {
        let d = depth.get(x, y);
        if d.is_finite() {
            let g = (255.0 * (1.0 - (d - lo) / (hi - lo).max(1e-6))) as u8;
            Rgb([g, g, g])
        } else {
            Rgb([200, 30, 30])
        }
    })
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (scene_path, out) = match args.as_slice() {
        [_, scene, out] => (scene, out),
        _ => anyhow::bail!("usage: sensor_figure SCENE.ron OUT.png"),
    };
    let scene = simgrasp::scene::load_scene(std::path::Path::new(scene_path))?
        .with_view(simgrasp::scene::View::Tilted)?;
    let ideal = simgrasp::sim::capture::render_settled(&scene)?;
    let sensed = SensorModel::kinect_v1().apply(&ideal, 1)?;
    let (w, h) = (ideal.width() / 2, ideal.height() / 2);
    let half = |im: &RgbImage| imageops::resize(im, w, h, imageops::FilterType::Triangle);
    let mut sheet = RgbImage::from_pixel(2 * w, 2 * h, Rgb([255, 255, 255]));
    for (i, picture) in [
        half(&ideal.rgb),
        half(&sensed.rgb),
        half(&depth_picture(&ideal.depth)),
        half(&depth_picture(&sensed.depth)),
    ]
    .iter()
    .enumerate()
    {
        imageops::overlay(
            &mut sheet,
            picture,
            i64::from((i as u32 % 2) * w),
            i64::from((i as u32 / 2) * h),
        );
    }
    sheet.save(out)?;
    println!("{out}: as rendered (left), through the sensor models (right)");
    Ok(())
}
