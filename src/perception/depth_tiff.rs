//! Depth images as TIFF: one float32 sample per pixel, metres (the layout of Cornell's derived
//! `pcdNNNNd.tiff`). Reading also accepts float64, and 16-bit integers as millimetres.

use crate::perception::rgbd::DepthImage;
use crate::util::error::{Error, Result};
use std::io::BufReader;
use std::path::Path;
use tiff::decoder::{Decoder, DecodingResult};
use tiff::encoder::{TiffEncoder, colortype};

fn tiff_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Image {
        path: path.to_path_buf(),
        message: format!("not a readable depth TIFF: {e}"),
    }
}

/// The width and height a depth TIFF declares, read from its header only.
pub fn depth_tiff_dimensions(path: &Path) -> Result<(u32, u32)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut decoder = Decoder::new(BufReader::new(file)).map_err(|e| tiff_error(path, e))?;
    decoder.dimensions().map_err(|e| tiff_error(path, e))
}

/// Reads a single-channel depth TIFF into metres.
pub fn read_depth_tiff(path: &Path) -> Result<DepthImage> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut decoder = Decoder::new(BufReader::new(file)).map_err(|e| tiff_error(path, e))?;
    let (width, height) = decoder.dimensions().map_err(|e| tiff_error(path, e))?;
    let colour = decoder.colortype().map_err(|e| tiff_error(path, e))?;
    if !matches!(colour, tiff::ColorType::Gray(_)) {
        return Err(Error::Image {
            path: path.to_path_buf(),
            message: format!(
                "a depth TIFF must have one sample per pixel (float32 metres), this one is {colour:?}"
            ),
        });
    }
    let metres: Vec<f32> = match decoder.read_image().map_err(|e| tiff_error(path, e))? {
        DecodingResult::F32(v) => v,
        DecodingResult::F64(v) => v.into_iter().map(|d| d as f32).collect(),
        DecodingResult::U16(v) => v
            .into_iter()
            .map(|mm| {
                if mm == 0 {
                    f32::NAN
                } else {
                    f32::from(mm) / 1000.0
                }
            })
            .collect(),
        _ => {
            return Err(Error::Image {
                path: path.to_path_buf(),
                message: format!(
                    "unsupported depth sample type {colour:?}: expected float32 metres (or float64, or uint16 millimetres)"
                ),
            });
        }
    };
    DepthImage::from_vec(width, height, metres).ok_or_else(|| Error::Image {
        path: path.to_path_buf(),
        message: format!("pixel data does not fill the declared {width}x{height}"),
    })
}

/// Writes a depth image as a single-channel float32 TIFF, metres.
pub fn write_depth_tiff(path: &Path, depth: &DepthImage) -> Result<()> {
    // Encoded in memory, then written atomically: a full disk is a write error naming the file
    // (exit 1), never a half-written TIFF or a complaint that the output is unreadable.
    let mut bytes = std::io::Cursor::new(Vec::new());
    let encode = |e| Error::serialise(format!("the depth TIFF {}", path.display()), e);
    let mut encoder = TiffEncoder::new(&mut bytes).map_err(encode)?;
    encoder
        .write_image::<colortype::Gray32Float>(depth.width(), depth.height(), depth.as_slice())
        .map_err(encode)?;
    crate::util::fsutil::write_atomic(path, bytes.get_ref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_round_trip_keeps_every_bit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.tiff");
        let values: Vec<f32> = (0..12).map(|i| 0.5 + i as f32 * 0.013).collect();
        let mut depth = DepthImage::from_vec(4, 3, values).unwrap();
        depth.as_mut_slice()[5] = f32::NAN;
        write_depth_tiff(&path, &depth).unwrap();
        assert_eq!(depth_tiff_dimensions(&path).unwrap(), (4, 3));
        let back = read_depth_tiff(&path).unwrap();
        let bits = |d: &DepthImage| d.as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&depth));
    }

    #[test]
    fn garbage_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.tiff");
        std::fs::write(&path, b"not a tiff").unwrap();
        let err = read_depth_tiff(&path).unwrap_err().to_string();
        assert!(
            err.contains("d.tiff") && err.contains("depth TIFF"),
            "{err}"
        );
    }
}
