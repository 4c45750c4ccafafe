//! Grasp maps: what the fully convolutional networks (GG-CNN, GR-ConvNet) output, one value per
//! input pixel for each of four maps, and the pieces around them that need no libtorch: the
//! reference post-processing into rectangles ([`decode`]), the training targets drawn from
//! rectangles ([`targets`]), the input presets of the reference code ([`input`]), the support
//! surface depth can be measured from instead ([`super::support`]) and a picture of the maps
//! ([`figure`]).
//!
//! The four maps, in order: grasp quality (1 where a grasp centred there is good), cos 2θ, sin 2θ
//! (θ the closing direction, simgrasp's convention: counter-clockwise on screen from +x, which is
//! also the reference code's), and the opening divided by [`WIDTH_SCALE_PX`].

pub mod decode;
pub mod figure;
pub mod input;
pub mod targets;

/// The width map's unit: a value of 1 is an opening of 150 pixels **of the network input**. The
/// reference code divides by 150 in training (`np.clip(width, 0, 150) / 150`) and multiplies by
/// 150 in `post_process_output`, at 300 px (GG-CNN) and at 224 px (GR-ConvNet) alike; simgrasp
/// uses the same figure for its own networks and for the field's, so one scale serves both.
pub const WIDTH_SCALE_PX: f64 = 150.0;

/// Four maps of one image, row-major, `width_px` x `height_px` each.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspMaps {
    /// Columns.
    pub width_px: usize,
    /// Rows.
    pub height_px: usize,
    /// Grasp quality.
    pub quality: Vec<f32>,
    /// cos 2θ.
    pub cos2: Vec<f32>,
    /// sin 2θ.
    pub sin2: Vec<f32>,
    /// Opening / [`WIDTH_SCALE_PX`].
    pub width: Vec<f32>,
}

impl GraspMaps {
    /// Zero maps of a size.
    pub fn zeros(width_px: usize, height_px: usize) -> Self {
        let n = width_px * height_px;
        Self {
            width_px,
            height_px,
            quality: vec![0.0; n],
            cos2: vec![0.0; n],
            sin2: vec![0.0; n],
            width: vec![0.0; n],
        }
    }

    /// Maps from one `[4, H, W]` block of floats (quality, cos, sin, width), channel-major.
    /// `None` when the length is not 4 x H x W.
    pub fn from_planes(planes: &[f32], width_px: usize, height_px: usize) -> Option<Self> {
        let n = width_px * height_px;
        if planes.len() != 4 * n || n == 0 {
            return None;
        }
        Some(Self {
            width_px,
            height_px,
            quality: planes[..n].to_vec(),
            cos2: planes[n..2 * n].to_vec(),
            sin2: planes[2 * n..3 * n].to_vec(),
            width: planes[3 * n..].to_vec(),
        })
    }

    /// The four maps as one `[4, H, W]` block, channel-major.
    pub fn to_planes(&self) -> Vec<f32> {
        [&self.quality, &self.cos2, &self.sin2, &self.width]
            .into_iter()
            .flatten()
            .copied()
            .collect()
    }
}
