//! One frame's GPU work: its targets (pooled by size), uniforms, vertex buffer, the shadow and
//! main passes, and the read back.

use super::*;

impl Renderer {
    pub(super) fn make_targets(&self, size: (u32, u32)) -> Targets {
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

    /// The frame's uniforms (projection, view, shadow view, lights) in a buffer.
    pub(super) fn frame_uniforms(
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
    pub(super) fn encode_shadow_pass(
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
    pub(super) fn vertex_buffer(&self, vertices: &[Vertex]) -> wgpu::Buffer {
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
    pub(super) fn targets_for<'p>(
        &self,
        pool: &'p mut Vec<Targets>,
        size: (u32, u32),
    ) -> &'p Targets {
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
    pub(super) fn encode_pass(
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
    pub(super) fn read<T>(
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
