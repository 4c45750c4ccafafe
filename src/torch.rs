//! libtorch start-up and device selection.
//!
//! The linker's `--as-needed` drops `libtorch_cuda.so` from the binary (nothing references it
//! directly), so CUDA would never be seen even on a GPU machine. [`init`] therefore `dlopen`s it
//! with `RTLD_GLOBAL` before libtorch is first used, ignoring failure: the same binary runs on CPU
//! with the CPU-only install and on CUDA with the full wheel or a host's own libtorch.

use crate::error::{Error, Result};
use std::sync::OnceLock;

/// Which device a caller asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeviceRequest {
    /// CUDA when available, else CPU.
    #[default]
    Auto,
    /// The CPU.
    Cpu,
    /// The first CUDA device; an error when there is none.
    Cuda,
}

/// What `init` found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TorchRuntime {
    /// Whether `libtorch_cuda.so` was loaded.
    pub cuda_library_loaded: bool,
    /// Why it was not, when it was not (the loader's message).
    pub cuda_library_error: Option<String>,
}

static RUNTIME: OnceLock<TorchRuntime> = OnceLock::new();

/// Loads the CUDA part of libtorch if it is there. Idempotent; call before any tensor is made.
pub fn init() -> &'static TorchRuntime {
    RUNTIME.get_or_init(|| {
        let name = c"libtorch_cuda.so";
        // SAFETY: dlopen with a valid NUL-terminated name; the handle is kept for the process's life.
        let handle = unsafe { libc::dlopen(name.as_ptr(), libc::RTLD_NOW | libc::RTLD_GLOBAL) };
        if handle.is_null() {
            // SAFETY: dlerror returns a thread-local C string or null.
            let message = unsafe {
                let e = libc::dlerror();
                (!e.is_null()).then(|| std::ffi::CStr::from_ptr(e).to_string_lossy().into_owned())
            };
            TorchRuntime {
                cuda_library_loaded: false,
                cuda_library_error: message,
            }
        } else {
            TorchRuntime {
                cuda_library_loaded: true,
                cuda_library_error: None,
            }
        }
    })
}

/// The tch device for a request.
pub fn device(request: DeviceRequest) -> Result<tch::Device> {
    init();
    let cuda = tch::Cuda::is_available();
    match request {
        DeviceRequest::Cpu => Ok(tch::Device::Cpu),
        DeviceRequest::Auto if cuda => Ok(tch::Device::Cuda(0)),
        DeviceRequest::Auto => Ok(tch::Device::Cpu),
        DeviceRequest::Cuda if cuda => Ok(tch::Device::Cuda(0)),
        DeviceRequest::Cuda => {
            let why = init()
                .cuda_library_error
                .clone()
                .unwrap_or_else(|| "libtorch_cuda.so loaded but no CUDA device is visible".into());
            Err(Error::invalid(
                "device",
                format!(
                    "cuda was asked for but is not available ({why}); install the CUDA wheel with SIMGRASP_TORCH=cuda scripts/setup.sh, or use --device cpu"
                ),
            ))
        }
    }
}

/// A one-paragraph description of the libtorch build and devices, for `simgrasp info`.
pub fn describe() -> String {
    let runtime = init();
    let cuda = tch::Cuda::is_available();
    let mut text = format!(
        "libtorch: threads {}, CUDA library {}, CUDA available: {cuda}",
        tch::get_num_threads(),
        if runtime.cuda_library_loaded {
            "loaded".to_string()
        } else {
            format!(
                "not loaded ({})",
                runtime.cuda_library_error.as_deref().unwrap_or("unknown")
            )
        },
    );
    if cuda {
        text += &format!(
            ", devices: {}, cuDNN: {}",
            tch::Cuda::device_count(),
            tch::Cuda::cudnn_is_available()
        );
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_tensor_arithmetic_runs() {
        let device = device(DeviceRequest::Cpu).unwrap();
        let t = tch::Tensor::from_slice(&[1.0f32, 2.0, 3.0]).to_device(device);
        let sum = (&t * 2.0).sum(tch::Kind::Float).double_value(&[]);
        assert_eq!(sum, 12.0);
        assert!(!describe().is_empty());
    }

    #[test]
    fn auto_falls_back_to_cpu_without_cuda() {
        let device = device(DeviceRequest::Auto).unwrap();
        assert_eq!(device == tch::Device::Cpu, !tch::Cuda::is_available());
    }
}
