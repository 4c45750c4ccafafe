//! The files `simgrasp render` writes: `rgb.png`, `depth.tiff` (float32 metres, one sample per
//! pixel, like Cornell's d.tiff; NaN where nothing was hit), `depth.png` (16-bit greyscale
//! millimetres for viewing, 0 = no reading) and `camera.json`; or, with a Cornell id, the pair
//! `pcdNNNNr.png` / `pcdNNNNd.tiff` that cornell-eval reads.

use super::renderer::ClipRange;
use crate::perception::camera::Intrinsics;
use crate::perception::depth_tiff::write_depth_tiff;
use crate::perception::rgbd::Rgbd;
use crate::util::error::Result;
use crate::util::fsutil::{create_dir_all, write_json, write_png};
use serde::Serialize;
use std::path::Path;

/// `camera.json`: intrinsics, clip range and world_from_camera (4x4 row-major; OpenCV axes: x
/// right, y down, z forward; pixel centres at integer coordinates).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraJson {
    /// Focal lengths, principal point and size, pixels (written as `fx`, `fy`, `cx`, `cy`,
    /// `width`, `height`).
    #[serde(flatten)]
    pub intrinsics: Intrinsics,
    /// Near clip, m.
    pub near_m: f64,
    /// Far clip, m.
    pub far_m: f64,
    /// Camera pose in the world, rows.
    pub world_from_camera: [[f64; 4]; 4],
    /// What the depth values are.
    pub depth: &'static str,
}

/// The camera description of a rendered image.
pub fn camera_json(rgbd: &Rgbd, clip: ClipRange) -> Option<CameraJson> {
    let camera = rgbd.camera?;
    let m = camera.world_from_camera.to_homogeneous();
    Some(CameraJson {
        intrinsics: camera.intrinsics,
        near_m: clip.near_m,
        far_m: clip.far_m,
        world_from_camera: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
        depth: "camera-frame Z, metres, NaN = no reading",
    })
}

/// Writes rgb.png, depth.tiff, depth.png and camera.json into `dir`.
pub fn write_render_files(dir: &Path, rgbd: &Rgbd, clip: ClipRange) -> Result<()> {
    create_dir_all(dir)?;
    let rgb_path = dir.join("rgb.png");
    write_png(&rgb_path, &rgbd.rgb)?;
    write_depth_tiff(&dir.join("depth.tiff"), &rgbd.depth)?;
    let mm = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(
        rgbd.width(),
        rgbd.height(),
        |x, y| {
            let d = rgbd.depth.get(x, y);
            image::Luma([if d.is_finite() {
                (d * 1000.0).round().clamp(0.0, 65535.0) as u16
            } else {
                0
            }])
        },
    );
    let depth_png = dir.join("depth.png");
    write_png(&depth_png, &mm)?;
    if let Some(camera) = camera_json(rgbd, clip) {
        write_json(&dir.join("camera.json"), &camera)?;
    }
    Ok(())
}

/// Writes `pcdNNNNr.png` and `pcdNNNNd.tiff` into `dir` (the layout cornell-eval reads). Depth is
/// camera-frame Z, not Cornell's range from the robot base.
pub fn write_cornell_pair(dir: &Path, id: u32, rgbd: &Rgbd) -> Result<()> {
    create_dir_all(dir)?;
    let rgb_path = dir.join(format!("pcd{id:04}r.png"));
    write_png(&rgb_path, &rgbd.rgb)?;
    write_depth_tiff(&dir.join(format!("pcd{id:04}d.tiff")), &rgbd.depth)
}
