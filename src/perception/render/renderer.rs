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

/// Near and far clipping distances along the optical axis, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipRange {
    /// Near plane, m (> 0).
    pub near_m: f64,
    /// Far plane, m (> near).
    pub far_m: f64,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    colour: [f32; 3],
    /// The position in the instance's own frame (where its texture is computed).
    local: [f32; 3],
    /// The texture's shader parameters (`Texture::shader_params`).
    texture: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniforms {
    clip_from_camera: [[f32; 4]; 4],
    camera_from_world: [[f32; 4]; 4],
    shadow_clip_from_world: [[f32; 4]; 4],
    key: [f32; 4],
    fill: [f32; 4],
    eye: [f32; 4],
    material: [f32; 4],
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

/// What the renderer runs on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterSummary {
    /// The adapter's name (e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`).
    pub name: String,
    /// Vulkan, Gl, ...
    pub backend: String,
    /// Cpu, DiscreteGpu, ...
    pub device_type: String,
    /// The driver and its version (e.g. `llvmpipe, Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)`): frame
    /// times on a CPU rasteriser depend on it.
    pub driver: String,
}

impl std::fmt::Display for AdapterSummary {
    /// `NAME (BACKEND, DEVICE TYPE; DRIVER)`, as `info`, `render` and the render bench print it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}, {}; {})",
            self.name, self.backend, self.device_type, self.driver
        )
    }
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

fn padded_row(bytes: u32) -> u32 {
    bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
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

/// The backends `SIMGRASP_RENDER_BACKEND` allows: unset or empty, Vulkan and GL.
fn chosen_backends() -> Result<wgpu::Backends> {
    match std::env::var("SIMGRASP_RENDER_BACKEND").ok().as_deref() {
        None | Some("") => Ok(wgpu::Backends::VULKAN | wgpu::Backends::GL),
        Some("vulkan") => Ok(wgpu::Backends::VULKAN),
        Some("gl") => Ok(wgpu::Backends::GL),
        Some(other) => Err(Error::invalid(
            "SIMGRASP_RENDER_BACKEND",
            format!("`{other}` is not `vulkan` or `gl`"),
        )),
    }
}

/// The best adapter among `backends` and a device on it.
fn open_device(backends: wgpu::Backends) -> Result<(wgpu::AdapterInfo, wgpu::Device, wgpu::Queue)> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| {
            render_error(format!(
                "no graphics adapter found ({e}): install Mesa's Vulkan drivers (`apt-get install mesa-vulkan-drivers`, lavapipe, works without a GPU) or a GPU driver"
            ))
        })?;
    let info = adapter.get_info();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("simgrasp"),
        required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
        ..Default::default()
    }))
    .map_err(|e| render_error(format!("the adapter {} refused a device: {e}", info.name)))?;
    Ok((info, device, queue))
}

/// A uniform buffer's layout entry at `binding`.
fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The pipelines: the scene (lit triangles into the colour and Z targets, depth tested) with its
/// bindings (the frame's uniforms, the shadow map and its comparison sampler), and the shadow
/// pass (depth only, from the key light, with a slope-scaled bias) with its one uniform binding.
struct Pipelines {
    scene: [wgpu::RenderPipeline; 5],
    scene_layout: wgpu::BindGroupLayout,
    shadow: wgpu::RenderPipeline,
    shadow_layout: wgpu::BindGroupLayout,
}

fn make_pipelines(device: &wgpu::Device) -> Pipelines {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("simgrasp scene shader"),
        source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
    });
    let scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("frame"),
        entries: &[
            uniform_entry(0),
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Depth,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                count: None,
            },
        ],
    });
    let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("shadow frame"),
        entries: &[uniform_entry(0)],
    });
    let attributes = wgpu::vertex_attr_array![
        0 => Float32x3,
        1 => Float32x3,
        2 => Float32x3,
        3 => Float32x3,
        4 => Float32x4
    ];
    let buffers = [Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &attributes,
    })];
    let primitive = wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        cull_mode: None,
        ..Default::default()
    };
    let layout = |label, bind: &wgpu::BindGroupLayout| {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(bind)],
            immediate_size: 0,
        })
    };
    let scene_layout_object = layout("scene", &scene_layout);
    let scene_pipeline = |label, fragment_entry| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(&scene_layout_object),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &buffers,
            },
            primitive,
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some(fragment_entry),
                compilation_options: Default::default(),
                targets: &[
                    Some(wgpu::ColorTargetState {
                        format: COLOUR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    }),
                    Some(wgpu::ColorTargetState {
                        format: Z_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    }),
                ],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let scene = Pattern::ALL.map(|pattern| {
        let (label, entry) = match pattern {
            Pattern::Plain => ("scene", "fs_main"),
            Pattern::Noise => ("scene, noise", "fs_noise"),
            Pattern::Paper => ("scene, paper", "fs_paper"),
            Pattern::Wood => ("scene, wood", "fs_wood"),
            Pattern::Cloth => ("scene, cloth", "fs_cloth"),
        };
        scene_pipeline(label, entry)
    });
    let shadow = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow"),
        layout: Some(&layout("shadow", &shadow_layout)),
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some("vs_shadow"),
            compilation_options: Default::default(),
            buffers: &buffers,
        },
        primitive,
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: wgpu::DepthBiasState {
                constant: 2,
                slope_scale: 2.0,
                clamp: 0.0,
            },
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    });
    Pipelines {
        scene,
        scene_layout,
        shadow,
        shadow_layout,
    }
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

    fn make_targets(&self, size: (u32, u32)) -> Targets {
        let texture = |format, usage, label| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: size.0,
                    height: size.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let readback = |label| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: u64::from(padded_row(size.0 * 4)) * u64::from(size.1),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        };
        Targets {
            size,
            colour: texture(COLOUR_FORMAT, attachment, "colour"),
            z_camera: texture(Z_FORMAT, attachment, "z_camera"),
            depth: texture(
                DEPTH_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
                "depth",
            ),
            shadow: self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("shadow map"),
                size: wgpu::Extent3d {
                    width: SHADOW_MAP_PX,
                    height: SHADOW_MAP_PX,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            }),
            colour_readback: readback("colour readback"),
            z_readback: readback("z readback"),
        }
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

    /// The frame's uniforms (projection, view, shadow view, lights) in a buffer.
    fn frame_uniforms(
        &self,
        camera: &Camera,
        clip: ClipRange,
        lighting: &Lighting,
        (casters, receivers): (&[Vertex], &[Vertex]),
    ) -> wgpu::Buffer {
        let point = |v: &Vertex| {
            Point3::new(
                f64::from(v.position[0]),
                f64::from(v.position[1]),
                f64::from(v.position[2]),
            )
        };
        let eye = camera.world_from_camera.translation.vector;
        let (key, fill) = (lighting.key_unit(), lighting.fill_unit());
        let shadows = if lighting.shadows { 1.0 } else { -1.0 };
        let uniforms = FrameUniforms {
            clip_from_camera: columns(&clip_from_camera(camera, clip)),
            camera_from_world: columns(&camera.world_from_camera.inverse().to_homogeneous()),
            shadow_clip_from_world: columns(
                &lighting
                    .shadow_clip_from_world(casters.iter().map(point), receivers.iter().map(point)),
            ),
            key: [
                key.x as f32,
                key.y as f32,
                key.z as f32,
                lighting.key_intensity as f32,
            ],
            fill: [
                fill.x as f32,
                fill.y as f32,
                fill.z as f32,
                lighting.fill_intensity as f32,
            ],
            eye: [
                eye.x as f32,
                eye.y as f32,
                eye.z as f32,
                lighting.ambient as f32,
            ],
            material: [
                lighting.specular as f32,
                lighting.shininess() as f32,
                1.0 / SHADOW_MAP_PX as f32,
                shadows,
            ],
        };
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("frame"),
                contents: bytemuck::bytes_of(&uniforms),
                usage: wgpu::BufferUsages::UNIFORM,
            })
    }

    /// Clears the shadow map to the far plane and draws `vertex_count` vertices into it from the
    /// key light (none: the map stays clear and everything is lit).
    fn encode_shadow_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        shadow_view: &wgpu::TextureView,
        bind_group: &wgpu::BindGroup,
        vertex_buffer: &wgpu::Buffer,
        vertex_count: usize,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: shadow_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if vertex_count > 0 {
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.set_vertex_buffer(0, vertex_buffer.slice(..));
            pass.draw(0..vertex_count as u32, 0..1);
        }
    }

    /// The vertex buffer; one zero vertex's worth of bytes when there is nothing to draw (wgpu
    /// refuses empty buffers).
    fn vertex_buffer(&self, vertices: &[Vertex]) -> wgpu::Buffer {
        let vertex_bytes: &[u8] = bytemuck::cast_slice(vertices);
        let placeholder = [0u8; std::mem::size_of::<Vertex>()];
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vertices"),
                contents: if vertex_bytes.is_empty() {
                    &placeholder
                } else {
                    vertex_bytes
                },
                usage: wgpu::BufferUsages::VERTEX,
            })
    }

    /// The pooled targets for `size`, made on first use.
    fn targets_for<'p>(&self, pool: &'p mut Vec<Targets>, size: (u32, u32)) -> &'p Targets {
        let index = match pool.iter().position(|t| t.size == size) {
            Some(i) => i,
            None => {
                pool.push(self.make_targets(size));
                pool.len() - 1
            }
        };
        &pool[index]
    }

    /// Clears the targets (the background colour, zero Z bits, far depth) and draws the
    /// triangles, each run with its pattern's pipeline.
    #[allow(clippy::too_many_arguments)]
    fn encode_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &Targets,
        bind_group: &wgpu::BindGroup,
        vertex_buffer: &wgpu::Buffer,
        ranges: &DrawRanges,
        background: [f32; 3],
    ) {
        let colour_view = targets.colour.create_view(&Default::default());
        let z_view = targets.z_camera.create_view(&Default::default());
        let depth_view = targets.depth.create_view(&Default::default());
        let cleared = |view, colour| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(colour),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[
                cleared(
                    &colour_view,
                    wgpu::Color {
                        r: f64::from(background[0]),
                        g: f64::from(background[1]),
                        b: f64::from(background[2]),
                        a: 1.0,
                    },
                ),
                cleared(&z_view, wgpu::Color::TRANSPARENT),
            ],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, bind_group, &[]);
        pass.set_vertex_buffer(0, vertex_buffer.slice(..));
        for (pattern, run) in ranges.runs.iter().filter(|(_, r)| !r.is_empty()) {
            pass.set_pipeline(&self.pipelines[pattern_index(*pattern)]);
            pass.draw(run.clone(), 0..1);
        }
    }

    /// Maps a readback buffer and hands its padded rows (`bytes_per_row` each) to `decode`.
    fn read<T>(
        &self,
        buffer: &wgpu::Buffer,
        bytes_per_row: u32,
        decode: impl FnOnce(&[u8]) -> T,
    ) -> Result<T> {
        let (sender, receiver) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = sender.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| render_error(format!("waiting for the frame: {e}")))?;
        receiver
            .recv()
            .map_err(|_| render_error("the readback never completed"))?
            .map_err(|e| render_error(format!("mapping the readback: {e}")))?;
        let out = {
            let view = buffer
                .get_mapped_range(..)
                .map_err(|e| render_error(format!("reading the readback: {e}")))?;
            debug_assert_eq!(view.len() % bytes_per_row as usize, 0);
            decode(&view)
        };
        buffer.unmap();
        Ok(out)
    }
}

/// Copies the colour and Z targets into their readback buffers.
fn encode_readback(encoder: &mut wgpu::CommandEncoder, targets: &Targets, bytes_per_row: u32) {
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
fn decode(size: (u32, u32), rgb_bytes: Vec<u8>, metres: Vec<f32>, camera: &Camera) -> Rgbd {
    let rgb = image::RgbImage::from_raw(size.0, size.1, rgb_bytes).expect("one RGB per pixel");
    Rgbd {
        rgb,
        depth: DepthImage::from_vec(size.0, size.1, metres).expect("one value per pixel"),
        depth_kind: DepthKind::CameraZ,
        camera: Some(*camera),
    }
}

/// Where each kind of triangle lies in the flattened vertices.
struct DrawRanges {
    /// What casts shadows (the shadow pass draws these).
    casters: std::ops::Range<u32>,
    /// Every triangle in runs of one pattern: the casters' runs, then the receivers'.
    runs: Vec<(Pattern, std::ops::Range<u32>)>,
}

/// `pattern`'s place in [`Pattern::ALL`] (and so in the renderer's pipelines).
fn pattern_index(pattern: Pattern) -> usize {
    Pattern::ALL
        .iter()
        .position(|p| *p == pattern)
        .expect("every pattern is in Pattern::ALL")
}

/// World-space vertices, three per triangle, with the face normal and the colour: the casters
/// first (so the shadow pass draws one run), each side in one run per pattern; and the runs.
/// Casters come first in the scene pass too: they are in front of the room's floor and walls,
/// which the depth test then skips.
fn flatten(snapshot: &Snapshot) -> (Vec<Vertex>, DrawRanges) {
    let mut out = Vec::with_capacity(snapshot.triangle_count() * 3);
    let mut runs = Vec::new();
    let mut casters_end = 0;
    for casts in [true, false] {
        for pattern in Pattern::ALL {
            let start = out.len() as u32;
            for instance in snapshot
                .instances
                .iter()
                .filter(|i| i.casts_shadow == casts && i.texture.pattern == pattern)
            {
                push_triangles(&mut out, instance);
            }
            runs.push((pattern, start..out.len() as u32));
        }
        if casts {
            casters_end = out.len() as u32;
        }
    }
    let ranges = DrawRanges {
        casters: 0..casters_end,
        runs,
    };
    (out, ranges)
}

/// One instance's triangles as world-space vertices.
fn push_triangles(out: &mut Vec<Vertex>, instance: &crate::perception::snapshot::Instance) {
    let t = &instance.world_from_geometry;
    let texture = instance.texture.shader_params();
    let world: Vec<Point3<f64>> = instance
        .geometry
        .vertices
        .iter()
        .map(|v| t * Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2])))
        .collect();
    for tri in &instance.geometry.triangles {
        let [a, b, c] = tri.map(|i| world[i as usize]);
        let local = tri.map(|i| instance.geometry.vertices[i as usize]);
        let normal = (b - a)
            .cross(&(c - a))
            .try_normalize(1e-18)
            .unwrap_or_else(Vector3::z);
        let n = [normal.x as f32, normal.y as f32, normal.z as f32];
        for (p, local) in [a, b, c].into_iter().zip(local) {
            out.push(Vertex {
                position: [p.x as f32, p.y as f32, p.z as f32],
                normal: n,
                colour: instance.colour,
                local,
                texture,
            });
        }
    }
}
