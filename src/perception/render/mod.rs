//! Rendering: RGB-D images of a scene state with wgpu, headless (Vulkan on Mesa's lavapipe without a
//! GPU, GL as the fallback, any real adapter when present), lit by a shadow-casting key light, a fill
//! light and ambient ([`Lighting`]), and the files `simgrasp render` writes
//! (the sensor models that can follow are in [`crate::perception::sensor`]).

mod lighting;
mod output;
mod renderer;

pub use lighting::{Lighting, SHADOW_MAP_PX};
pub use output::{CameraJson, camera_json, write_cornell_pair, write_render_files};
pub use renderer::{AdapterSummary, ClipRange, Renderer, clip_from_camera};
