//! One RGB-D image from its two files, whatever wrote them (`simgrasp predict --rgb --depth`): a
//! colour image, and depth as a float32 TIFF in metres (Cornell's `pcdNNNNd.tiff`, render's
//! `depth.tiff`), a 16-bit PNG in millimetres (render's `depth.png`; 0 = no reading) or a Cornell
//! point cloud (`pcdNNNN.txt`).

use super::pcd::read_pcd_depth;
use crate::perception::depth_tiff::read_depth_tiff;
use crate::perception::rgbd::{DepthImage, DepthKind, Rgbd};
use crate::util::error::{Error, Result};
use std::path::Path;

/// Reads a depth file of `width` x `height` pixels (the size a point cloud is projected to), its
/// format from its extension.
pub fn read_depth_file(path: &Path, width: u32, height: u32) -> Result<DepthImage> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("tif" | "tiff") => read_depth_tiff(path),
        Some("txt" | "pcd") => read_pcd_depth(path, width, height),
        Some("png") => {
            let img = image::open(path)
                .map_err(|e| Error::Image {
                    path: path.to_path_buf(),
                    message: format!("not a readable PNG: {e}"),
                })?
                .to_luma16();
            let metres = img
                .pixels()
                .map(|p| match p[0] {
                    0 => f32::NAN,
                    mm => f32::from(mm) / 1000.0,
                })
                .collect();
            Ok(DepthImage::from_vec(img.width(), img.height(), metres).expect("sizes agree"))
        }
        _ => Err(Error::dataset(
            path,
            "unknown depth format: expected .tiff (float32 metres), .png (16-bit millimetres) or a Cornell point cloud .txt",
        )),
    }
}

/// The RGB-D image of a colour file and a depth file of the same size (camera-frame depth, no
/// camera model).
pub fn read_rgbd(rgb_path: &Path, depth_path: &Path) -> Result<Rgbd> {
    let rgb = image::open(rgb_path)
        .map_err(|e| Error::Image {
            path: rgb_path.to_path_buf(),
            message: format!("not a readable image: {e}"),
        })?
        .to_rgb8();
    let depth = read_depth_file(depth_path, rgb.width(), rgb.height())?;
    if (depth.width(), depth.height()) != rgb.dimensions() {
        return Err(Error::SizeMismatch {
            rgb_path: rgb_path.to_path_buf(),
            rgb_width: rgb.width(),
            rgb_height: rgb.height(),
            depth_path: depth_path.to_path_buf(),
            depth_width: depth.width(),
            depth_height: depth.height(),
        });
    }
    Ok(Rgbd {
        rgb,
        depth,
        depth_kind: DepthKind::CameraZ,
        camera: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_millimetre_png_reads_as_metres_with_zero_as_no_reading() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("depth.png");
        let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(2, 1, vec![0, 1234])
            .unwrap();
        img.save(&path).unwrap();
        let depth = read_depth_file(&path, 2, 1).unwrap();
        assert!(depth.get(0, 0).is_nan());
        assert_eq!(depth.get(1, 0), 1.234);
        let bad = read_depth_file(&dir.path().join("depth.exr"), 2, 1).unwrap_err();
        assert!(bad.to_string().contains("unknown depth format"), "{bad}");
    }
}
