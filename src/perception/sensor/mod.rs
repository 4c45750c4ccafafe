//! Sensor models: what a real RGB-D camera does to a perfect rendering, one model per stream, each
//! documented with its sources ([`depth`]: a structured-light depth camera of the Kinect v1
//! class; [`rgb`]: a colour camera's blur, exposure, white balance and noise). Off by default in
//! `render` and `trial`, on by default in `synth`.

pub mod depth;
pub mod rgb;

pub use depth::DepthSensor;
pub use rgb::RgbSensor;

use crate::perception::rgbd::Rgbd;
use crate::util::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Which streams are modelled and how; `None` leaves a stream as rendered.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorModel {
    /// The colour camera.
    pub rgb: Option<RgbSensor>,
    /// The depth camera.
    pub depth: Option<DepthSensor>,
}

impl SensorModel {
    /// Both streams with their defaults (a Kinect v1 class camera).
    pub fn kinect_v1() -> Self {
        Self {
            rgb: Some(RgbSensor::default()),
            depth: Some(DepthSensor::default()),
        }
    }

    /// The default model of each stream asked for (`rgb`, `depth`), the others as rendered.
    pub fn of_streams(rgb: bool, depth: bool) -> Self {
        Self {
            rgb: rgb.then(RgbSensor::default),
            depth: depth.then(DepthSensor::default),
        }
    }

    /// Whether anything is modelled.
    pub fn is_active(&self) -> bool {
        self.rgb.is_some() || self.depth.is_some()
    }

    /// `rgbd` as the modelled camera reads it; `seed` seeds both streams (each its own
    /// derivation). The depth model needs the image's camera (rendered images have it).
    pub fn apply(&self, rgbd: &Rgbd, seed: u64) -> Result<Rgbd> {
        let mut out = rgbd.clone();
        if let Some(rgb) = &self.rgb {
            out.rgb = rgb.apply(&rgbd.rgb, crate::util::rng::derive_seed(seed, &[1]));
        }
        if let Some(depth) = &self.depth {
            let camera = rgbd.camera.as_ref().ok_or_else(|| {
                Error::invalid(
                    "depth sensor",
                    "the image has no camera intrinsics, which the depth model needs",
                )
            })?;
            out.depth = depth.apply(
                &rgbd.depth,
                &camera.intrinsics,
                crate::util::rng::derive_seed(seed, &[2]),
            );
        }
        Ok(out)
    }
}
