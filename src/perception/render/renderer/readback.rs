//! Reading the rendered targets back to the CPU: row padding, the copy commands, and the RGB-D
//! image made from the bytes.

use super::*;

pub(super) fn padded_row(bytes: u32) -> u32 {
    bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

/// Copies the colour and Z targets into their readback buffers.
pub(super) fn encode_readback(
    encoder: &mut wgpu::CommandEncoder,
    targets: &Targets,
    bytes_per_row: u32,
) {
    let (width, height) = targets.size;
    for (texture, buffer) in [
        (&targets.colour, &targets.colour_readback),
        (&targets.z_camera, &targets.z_readback),
    ] {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(bytes_per_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
    }
}

/// The RGB-D image from the read-back colour (RGB bytes) and camera-frame Z (metres, NaN where
/// nothing was hit).
pub(super) fn decode(
    size: (u32, u32),
    rgb_bytes: Vec<u8>,
    metres: Vec<f32>,
    camera: &Camera,
) -> Rgbd {
    let rgb = image::RgbImage::from_raw(size.0, size.1, rgb_bytes).expect("one RGB per pixel");
    Rgbd {
        rgb,
        depth: DepthImage::from_vec(size.0, size.1, metres).expect("one value per pixel"),
        depth_kind: DepthKind::CameraZ,
        camera: Some(*camera),
    }
}
