//! Helpers shared by the integration tests: small Cornell-layout datasets written into temporary
//! folders, and the bundled real samples.

#![allow(dead_code)]

use simgrasp::Grasp5;
use simgrasp::cornell::format_rectangles;
use std::path::{Path, PathBuf};

/// The real Cornell samples copied into tests/data (pcd0100, pcd0132, pcd0154, pcd0165).
pub fn bundled_samples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cornell")
}

/// Writes a plain grey `width` x `height` PNG.
pub fn write_png(path: &Path, width: u32, height: u32) {
    image::RgbImage::from_pixel(width, height, image::Rgb([120, 120, 120]))
        .save(path)
        .unwrap();
}

/// Writes one image of a synthetic dataset: a grey r.png, cpos with `positives`, an empty cneg,
/// and a flat d.tiff at 1 m.
pub fn write_sample(dir: &Path, id: u32, width: u32, height: u32, positives: &[Grasp5]) {
    write_png(&dir.join(format!("pcd{id:04}r.png")), width, height);
    std::fs::write(
        dir.join(format!("pcd{id:04}cpos.txt")),
        format_rectangles(positives),
    )
    .unwrap();
    std::fs::write(dir.join(format!("pcd{id:04}cneg.txt")), "").unwrap();
    let depth = simgrasp::DepthImage::from_vec(width, height, vec![1.0; (width * height) as usize])
        .unwrap();
    simgrasp::depth_tiff::write_depth_tiff(&dir.join(format!("pcd{id:04}d.tiff")), &depth).unwrap();
}
