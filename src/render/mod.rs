//! Rendering: RGB-D images of a scene state with wgpu, headless (Vulkan on Mesa's lavapipe without a
//! GPU, GL as the fallback, any real adapter when present), the files `simgrasp render` writes, and
//! an optional depth-sensor noise model.

mod noise;
mod output;
mod renderer;

pub use noise::{DepthNoise, apply_depth_noise};
pub use output::{CameraJson, camera_json, write_cornell_pair, write_render_files};
pub use renderer::{AdapterSummary, ClipRange, Renderer, clip_from_camera};
