//! Moving images in and numbers out of tensors, for training and inference alike.

use crate::error::Result;
use tch::{Device, Kind, Tensor};

/// Stacks 4 x S x S planes into a [B, 4, S, S] tensor on `device`.
pub fn stack_planes(planes: &[Vec<f32>], input_px: u32, device: Device) -> Tensor {
    let s = i64::from(input_px);
    let flat: Vec<f32> = planes.iter().flatten().copied().collect();
    Tensor::from_slice(&flat)
        .view([planes.len() as i64, 4, s, s])
        .to_device(device)
}

/// Rows of a [B, K] output.
pub fn rows(output: &Tensor) -> Result<Vec<Vec<f32>>> {
    Ok(Vec::<Vec<f32>>::try_from(
        &output.to_kind(Kind::Float).to_device(Device::Cpu),
    )?)
}
