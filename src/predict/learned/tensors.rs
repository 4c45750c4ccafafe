//! Moving images in and numbers out of tensors, for training and inference alike.

use super::maps::GraspMaps;
use crate::util::error::Result;
use tch::{Device, Kind, Tensor};

/// Stacks C x S x S planes (C from their length: 4 for RGB-D, 1 for depth) into a
/// [B, C, S, S] tensor on `device`.
pub fn stack_planes(planes: &[Vec<f32>], input_px: u32, device: Device) -> Tensor {
    let s = i64::from(input_px);
    let channels = planes.first().map_or(4, |p| p.len() as i64 / (s * s));
    let flat: Vec<f32> = planes.iter().flatten().copied().collect();
    Tensor::from_slice(&flat)
        .view([planes.len() as i64, channels, s, s])
        .to_device(device)
}

/// The grasp maps of a [B, 4, H, W] output, one per image.
pub fn map_rows(output: &Tensor) -> Result<Vec<GraspMaps>> {
    let size = output.size();
    let [b, 4, h, w] = size[..] else {
        return Err(crate::util::error::Error::invalid(
            "model",
            format!("grasp maps must be [B, 4, H, W], found {size:?}"),
        ));
    };
    let values = Vec::<f32>::try_from(
        output
            .to_kind(Kind::Float)
            .to_device(Device::Cpu)
            .reshape([-1]),
    )?;
    let n = (4 * h * w) as usize;
    Ok((0..b as usize)
        .filter_map(|i| GraspMaps::from_planes(&values[i * n..(i + 1) * n], w as usize, h as usize))
        .collect())
}

/// Rows of a [B, K] output.
pub fn rows(output: &Tensor) -> Result<Vec<Vec<f32>>> {
    Ok(Vec::<Vec<f32>>::try_from(
        &output.to_kind(Kind::Float).to_device(Device::Cpu),
    )?)
}
