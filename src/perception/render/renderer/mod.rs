//! The wgpu renderer: one device per process, shared by every thread; draws a [`Snapshot`] from a
//! [`Camera`] into an RGBA8 colour target and an R32Uint target holding the bits of each pixel's
//! camera-frame Z, and reads both back.
//!
//! Projection from the intrinsics, OpenCV axes, pixel centres at integers: a camera-frame point
//! (x, y, z) lands at u = fx x / z + cx, v = fy y / z + cy, so a pixel's depth back-projects to the
//! point the geometry has there. Depth is camera-frame Z in metres, NaN where nothing was hit.
//!
//! Adapters: Vulkan first (Mesa's lavapipe on CPU machines, any GPU), then GL. No adapter at all is
//! an error that says what to install.

use super::lighting::{Lighting, SHADOW_MAP_PX};
use crate::perception::camera::Camera;
use crate::perception::rgbd::{DepthImage, DepthKind, Rgbd};
use crate::perception::snapshot::Snapshot;
use crate::perception::texture::Pattern;
use crate::util::error::{Error, Result};
use bytemuck::{Pod, Zeroable};
use nalgebra::{Matrix4, Point3, Vector3};
use std::sync::{Mutex, OnceLock};
use wgpu::util::DeviceExt;

mod device;
mod passes;
mod pipelines;
mod readback;
mod vertices;
pub use device::AdapterSummary;
use device::{chosen_backends, open_device};
use pipelines::{FrameUniforms, Vertex, make_pipelines};
use readback::{decode, encode_readback, padded_row};
use vertices::{DrawRanges, flatten, pattern_index};

/// Near and far clipping distances along the optical axis, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipRange {
    /// Near plane, m (> 0).
    pub near_m: f64,
    /// Far plane, m (> near).
    pub far_m: f64,
}

/// Targets for one image size, kept for reuse.
struct Targets {
    size: (u32, u32),
    colour: wgpu::Texture,
    z_camera: wgpu::Texture,
    depth: wgpu::Texture,
    /// The key light's shadow map ([`SHADOW_MAP_PX`]²).
    shadow: wgpu::Texture,
    colour_readback: wgpu::Buffer,
    z_readback: wgpu::Buffer,
}

/// The renderer (see the module docs).
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The scene pipelines, one per texture pattern in the order of [`Pattern::ALL`] (each
    /// fragment shader computes only its own pattern).
    pipelines: [wgpu::RenderPipeline; 5],
    bind_group_layout: wgpu::BindGroupLayout,
    shadow_pipeline: wgpu::RenderPipeline,
    shadow_bind_group_layout: wgpu::BindGroupLayout,
    shadow_sampler: wgpu::Sampler,
    adapter: AdapterSummary,
    targets: Mutex<Vec<Targets>>,
}

const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const Z_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

fn render_error(message: impl Into<String>) -> Error {
    Error::Render {
        message: message.into(),
    }
}

/// The clip-space matrix of a pinhole camera (see the module docs): NDC x = 2 (u + 0.5) / W - 1,
/// NDC y = 1 - 2 (v + 0.5) / H, depth = f (z - n) / (z (f - n)) in [0, 1].
pub fn clip_from_camera(camera: &Camera, clip: ClipRange) -> Matrix4<f64> {
    let k = &camera.intrinsics;
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    let (n, f) = (clip.near_m, clip.far_m);
    Matrix4::new(
        2.0 * k.fx / w,
        0.0,
        (2.0 * k.cx + 1.0) / w - 1.0,
        0.0,
        0.0,
        -2.0 * k.fy / h,
        1.0 - (2.0 * k.cy + 1.0) / h,
        0.0,
        0.0,
        0.0,
        f / (f - n),
        -f * n / (f - n),
        0.0,
        0.0,
        1.0,
        0.0,
    )
}

fn columns(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
    let mut out = [[0f32; 4]; 4];
    for (c, column) in out.iter_mut().enumerate() {
        for (r, value) in column.iter_mut().enumerate() {
            *value = m[(r, c)] as f32;
        }
    }
    out
}

impl Renderer {
    /// The process's renderer, made on first use.
    pub fn shared() -> Result<&'static Renderer> {
        static SHARED: OnceLock<std::result::Result<Renderer, String>> = OnceLock::new();
        SHARED
            .get_or_init(|| {
                Renderer::new().map_err(|e| match e {
                    Error::Render { message } => message,
                    other => other.to_string(),
                })
            })
            .as_ref()
            .map_err(|message| render_error(message.clone()))
    }

    /// A new renderer on the best adapter there is (Vulkan, then GL). The environment variable
    /// `SIMGRASP_RENDER_BACKEND` = `vulkan` or `gl` restricts the choice.
    pub fn new() -> Result<Self> {
        let (info, device, queue) = open_device(chosen_backends()?)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pipelines = make_pipelines(&device);
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(render_error(format!(
                "the adapter {} ({:?}) cannot run simgrasp's pipeline: {e}",
                info.name, info.backend
            )));
        }
        Ok(Self {
            device,
            queue,
            pipelines: pipelines.scene,
            bind_group_layout: pipelines.scene_layout,
            shadow_pipeline: pipelines.shadow,
            shadow_bind_group_layout: pipelines.shadow_layout,
            shadow_sampler,
            adapter: AdapterSummary {
                name: info.name.clone(),
                backend: format!("{:?}", info.backend),
                device_type: format!("{:?}", info.device_type),
                driver: [info.driver.as_str(), info.driver_info.as_str()]
                    .into_iter()
                    .filter(|s| !s.is_empty())
                    .collect::<Vec<_>>()
                    .join(", "),
            },
            targets: Mutex::new(Vec::new()),
        })
    }

    /// What the renderer runs on.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.adapter
    }

    /// Renders `snapshot` from `camera` (black where nothing was hit) in the default lighting.
    pub fn render(&self, snapshot: &Snapshot, camera: &Camera, clip: ClipRange) -> Result<Rgbd> {
        self.render_on(snapshot, camera, clip, [0.0; 3])
    }

    /// [`Renderer::render`] with `background` (RGB in [0, 1]) where nothing was hit; depth is
    /// NaN there either way.
    pub fn render_on(
        &self,
        snapshot: &Snapshot,
        camera: &Camera,
        clip: ClipRange,
        background: [f32; 3],
    ) -> Result<Rgbd> {
        self.render_lit(snapshot, camera, clip, background, &Lighting::default())
    }

    /// [`Renderer::render_on`] in `lighting`.
    pub fn render_lit(
        &self,
        snapshot: &Snapshot,
        camera: &Camera,
        clip: ClipRange,
        background: [f32; 3],
        lighting: &Lighting,
    ) -> Result<Rgbd> {
        let size = (camera.intrinsics.width, camera.intrinsics.height);
        self.check_request(size, clip)?;
        let (vertices, ranges) = flatten(snapshot);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let uniforms = self.frame_uniforms(
            camera,
            clip,
            lighting,
            vertices.split_at(ranges.casters.end as usize),
        );
        let vertex_buffer = self.vertex_buffer(&vertices);
        let mut pool = self.targets.lock().expect("the target pool lock");
        let targets = self.targets_for(&mut pool, size);
        let shadow_view = targets.shadow.create_view(&Default::default());
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &self.bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&self.shadow_sampler),
                },
            ],
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let shadow_bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow frame"),
            layout: &self.shadow_bind_group_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }],
        });
        if lighting.shadows {
            self.encode_shadow_pass(
                &mut encoder,
                &shadow_view,
                &shadow_bind_group,
                &vertex_buffer,
                ranges.casters.end as usize,
            );
        }
        self.encode_pass(
            &mut encoder,
            targets,
            &bind_group,
            &vertex_buffer,
            &ranges,
            background,
        );
        let bytes_per_row = padded_row(size.0 * 4);
        encode_readback(&mut encoder, targets, bytes_per_row);
        self.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(render_error(format!("drawing the frame: {e}")));
        }
        let row_bytes = size.0 as usize * 4;
        let pixels = (size.0 * size.1) as usize;
        // Decoded straight from the mapped rows: no copy of the padded readback in between.
        let rgb = self.read(&targets.colour_readback, bytes_per_row, |rows| {
            let mut bytes = Vec::with_capacity(pixels * 3);
            for row in rows.chunks_exact(bytes_per_row as usize) {
                for rgba in row[..row_bytes].chunks_exact(4) {
                    bytes.extend_from_slice(&rgba[..3]);
                }
            }
            bytes
        })?;
        let metres = self.read(&targets.z_readback, bytes_per_row, |rows| {
            let mut metres = Vec::with_capacity(pixels);
            for row in rows.chunks_exact(bytes_per_row as usize) {
                metres.extend(row[..row_bytes].chunks_exact(4).map(|b| {
                    let d = f32::from_bits(u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
                    if d > 0.0 { d } else { f32::NAN }
                }));
            }
            metres
        })?;
        drop(pool);
        Ok(decode(size, rgb, metres, camera))
    }

    /// Refuses an empty image, a clip range that is not 0 < near < far, and an image larger than
    /// the adapter's largest texture.
    fn check_request(&self, size: (u32, u32), clip: ClipRange) -> Result<()> {
        if size.0 == 0 || size.1 == 0 || !(clip.near_m > 0.0 && clip.far_m > clip.near_m) {
            return Err(Error::invalid(
                "camera",
                "width and height must be > 0 and 0 < near < far",
            ));
        }
        let limit = self.device.limits().max_texture_dimension_2d;
        if size.0 > limit || size.1 > limit {
            return Err(Error::invalid(
                "camera",
                format!(
                    "{}x{} exceeds the adapter's largest texture, {limit}",
                    size.0, size.1
                ),
            ));
        }
        Ok(())
    }
}
