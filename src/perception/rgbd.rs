//! `Rgbd`, the RGB-D image every stage passes on: 8-bit RGB, metric depth (f32 metres, NaN where
//! there is no reading) and, where known, the camera that took it.

use crate::perception::camera::Camera;
use image::RgbImage;

/// What a depth value measures. Depth images from different sources mean different distances, and a
/// consumer that projects to 3-D must know which one it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DepthKind {
    /// Camera-frame Z in metres (rendered scenes, real depth cameras).
    CameraZ,
    /// The Cornell convention: each point's distance from the robot base, millimetres / 1000
    /// (what the widely used derived `pcdNNNNd.tiff` holds, and what simgrasp computes from a PCD).
    RangeFromBase,
}

/// A single-channel f32 depth image, metres, row-major; NaN where nothing was measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    width: u32,
    height: u32,
    metres: Vec<f32>,
}

impl DepthImage {
    /// A depth image from row-major values; `None` when the count is not width x height.
    pub fn from_vec(width: u32, height: u32, metres: Vec<f32>) -> Option<Self> {
        (metres.len() == width as usize * height as usize).then_some(Self {
            width,
            height,
            metres,
        })
    }

    /// An image of `width` x `height` with no readings (all NaN).
    pub fn empty(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            metres: vec![f32::NAN; width as usize * height as usize],
        }
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The depth at column x, row y, metres (NaN: no reading). Panics outside the image.
    pub fn get(&self, x: u32, y: u32) -> f32 {
        self.metres[y as usize * self.width as usize + x as usize]
    }

    /// All values, row-major.
    pub fn as_slice(&self) -> &[f32] {
        &self.metres
    }

    /// All values, row-major, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        &mut self.metres
    }

    /// How many pixels have a finite reading.
    pub fn valid_count(&self) -> usize {
        self.metres.iter().filter(|d| d.is_finite()).count()
    }
}

/// An RGB-D image.
#[derive(Debug, Clone)]
pub struct Rgbd {
    /// Colour, 8 bits per channel.
    pub rgb: RgbImage,
    /// Depth, the same size as `rgb`.
    pub depth: DepthImage,
    /// What the depth values measure.
    pub depth_kind: DepthKind,
    /// The camera, where known (rendered scenes always; Cornell ships no intrinsics).
    pub camera: Option<Camera>,
}

impl Rgbd {
    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.rgb.width()
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.rgb.height()
    }
}
