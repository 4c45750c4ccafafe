//! `docs/img/support_depth.png`: what a map network's depth looks like measured from the crop's mean
//! (the reference code's) and from the fitted support (`--depth-reference support`), for real
//! Cornell images and rendered ones. One row per depth image, its 300 px centre crop: left, d -
//! mean; right, d - support; both drawn from -0.05 m (black, nearer) to +0.05 m (white).
//!
//! ```sh
//! cargo run --release --example support_figure -- docs/img/support_depth.png \
//!     ../shared/cornell-sample/01/pcd0100d.tiff ../shared/cornell-sample/01/pcd0154d.tiff \
//!     out/s2r/synth400/01/pcd0100d.tiff out/s2r/synth400/02/pcd0220d.tiff
//! ```

use image::{GrayImage, Luma};
use simgrasp::predict::learned::DepthReference;
use simgrasp::predict::learned::Modality;
use simgrasp::predict::learned::maps::input::{centre_crop, reference_planes};
use std::path::Path;

const SIDE: u32 = 300;
const GAP: u32 = 8;
const RANGE_M: f32 = 0.05;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, out, inputs @ ..] = args.as_slice() else {
        anyhow::bail!("usage: support_figure OUT.png DEPTH.tiff...");
    };
    anyhow::ensure!(
        !inputs.is_empty(),
        "usage: support_figure OUT.png DEPTH.tiff..."
    );
    let rows = inputs.len() as u32;
    let mut sheet =
        GrayImage::from_pixel(2 * SIDE + GAP, rows * SIDE + (rows - 1) * GAP, Luma([255]));
    for (row, path) in inputs.iter().enumerate() {
        let depth = simgrasp::perception::depth_tiff::read_depth_tiff(Path::new(path))?;
        let rgb = image::RgbImage::new(depth.width(), depth.height());
        let frame = centre_crop(depth.width(), depth.height(), SIDE);
        for (column, reference) in [DepthReference::Mean, DepthReference::Support]
            .iter()
            .enumerate()
        {
            let planes = reference_planes(&rgb, &depth, &frame, Modality::Depth, *reference);
            let (x0, y0) = (column as u32 * (SIDE + GAP), row as u32 * (SIDE + GAP));
            for (i, d) in planes.iter().enumerate() {
                let level = ((d / RANGE_M).clamp(-1.0, 1.0) * 127.5 + 127.5).round() as u8;
                sheet.put_pixel(x0 + i as u32 % SIDE, y0 + i as u32 / SIDE, Luma([level]));
            }
        }
    }
    sheet.save(out)?;
    println!("wrote {out}");
    Ok(())
}
