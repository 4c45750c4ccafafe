//! The render pipelines (the shadow map and the lit colour, depth and z passes), their vertex
//! layout and the frame's uniforms.

use super::*;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct Vertex {
    pub(super) position: [f32; 3],
    pub(super) normal: [f32; 3],
    pub(super) colour: [f32; 3],
    /// The position in the instance's own frame (where its texture is computed).
    pub(super) local: [f32; 3],
    /// The texture's shader parameters (`Texture::shader_params`).
    pub(super) texture: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct FrameUniforms {
    pub(super) clip_from_camera: [[f32; 4]; 4],
    pub(super) camera_from_world: [[f32; 4]; 4],
    pub(super) shadow_clip_from_world: [[f32; 4]; 4],
    pub(super) key: [f32; 4],
    pub(super) fill: [f32; 4],
    pub(super) eye: [f32; 4],
    pub(super) material: [f32; 4],
}

/// A uniform buffer's layout entry at `binding`.
pub(super) fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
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
pub(super) struct Pipelines {
    pub(super) scene: [wgpu::RenderPipeline; 5],
    pub(super) scene_layout: wgpu::BindGroupLayout,
    pub(super) shadow: wgpu::RenderPipeline,
    pub(super) shadow_layout: wgpu::BindGroupLayout,
}

/// The scene passes' bind group layout: the frame's uniforms, the shadow map and its comparison
/// sampler.
fn scene_bind_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
    })
}

/// What every pipeline of the shader shares: the module, the vertex buffers and the primitives.
struct Common<'a> {
    device: &'a wgpu::Device,
    shader: &'a wgpu::ShaderModule,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    primitive: wgpu::PrimitiveState,
}

impl<'a> Common<'a> {
    /// The vertex stage at `entry_point`, fed the flattened vertices.
    fn vertex(&self, entry_point: &'a str) -> wgpu::VertexState<'a> {
        wgpu::VertexState {
            module: self.shader,
            entry_point: Some(entry_point),
            compilation_options: Default::default(),
            buffers: self.buffers,
        }
    }
}

/// The depth test every pass uses (nearer wins, depth written), with `bias`.
fn depth_test(bias: wgpu::DepthBiasState) -> Option<wgpu::DepthStencilState> {
    Some(wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: Default::default(),
        bias,
    })
}

/// A scene pipeline drawing colour and camera Z with fragment entry point `fragment_entry`.
fn scene_pipeline(
    common: &Common<'_>,
    layout: &wgpu::PipelineLayout,
    label: &str,
    fragment_entry: &str,
) -> wgpu::RenderPipeline {
    common
        .device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(layout),
            vertex: common.vertex("vs_main"),
            primitive: common.primitive,
            depth_stencil: depth_test(Default::default()),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: common.shader,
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
}

/// The shadow map's pipeline: depth only, from the key light, with a slope-scaled bias.
fn shadow_pipeline(common: &Common<'_>, layout: &wgpu::PipelineLayout) -> wgpu::RenderPipeline {
    common
        .device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(layout),
            vertex: common.vertex("vs_shadow"),
            primitive: common.primitive,
            depth_stencil: depth_test(wgpu::DepthBiasState {
                constant: 2,
                slope_scale: 2.0,
                clamp: 0.0,
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        })
}

pub(super) fn make_pipelines(device: &wgpu::Device) -> Pipelines {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("simgrasp scene shader"),
        source: wgpu::ShaderSource::Wgsl(include_str!("../shader.wgsl").into()),
    });
    let scene_layout = scene_bind_layout(device);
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
    let common = Common {
        device,
        shader: &shader,
        buffers: &buffers,
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
    };
    let layout = |label, bind: &wgpu::BindGroupLayout| {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(bind)],
            immediate_size: 0,
        })
    };
    let scene_layout_object = layout("scene", &scene_layout);
    let scene = Pattern::ALL.map(|pattern| {
        let (label, entry) = match pattern {
            Pattern::Plain => ("scene", "fs_main"),
            Pattern::Noise => ("scene, noise", "fs_noise"),
            Pattern::Paper => ("scene, paper", "fs_paper"),
            Pattern::Wood => ("scene, wood", "fs_wood"),
            Pattern::Cloth => ("scene, cloth", "fs_cloth"),
        };
        scene_pipeline(&common, &scene_layout_object, label, entry)
    });
    let shadow = shadow_pipeline(&common, &layout("shadow", &shadow_layout));
    Pipelines {
        scene,
        scene_layout,
        shadow,
        shadow_layout,
    }
}
