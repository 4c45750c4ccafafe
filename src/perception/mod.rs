//! What a camera sees: pinhole cameras, the RGB-D image every later stage takes ([`rgbd`]), the
//! headless wgpu renderer and the plain scene picture it draws ([`snapshot`]), surface textures,
//! the sensor models that make a rendering look like a real camera's, depth files and how noisy
//! a depth image is.

pub mod camera;
pub mod depth_noise;
pub mod depth_tiff;
pub mod render;
pub mod rgbd;
pub mod sensor;
pub mod snapshot;
pub mod texture;
