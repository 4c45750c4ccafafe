//! Which wgpu backends to try and the device opened on the first adapter that works, with what
//! the adapter is.

use super::*;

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

/// The backends `SIMGRASP_RENDER_BACKEND` allows: unset or empty, Vulkan and GL.
pub(super) fn chosen_backends() -> Result<wgpu::Backends> {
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
pub(super) fn open_device(
    backends: wgpu::Backends,
) -> Result<(wgpu::AdapterInfo, wgpu::Device, wgpu::Queue)> {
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
