//! libtorch start-up and device selection.
//!
//! The linker's `--as-needed` drops `libtorch_cuda.so` from the binary (nothing references it
//! directly), so CUDA would never be seen even on a GPU machine. [`init`] therefore `dlopen`s it
//! with `RTLD_GLOBAL` before libtorch is first used, ignoring failure: the same binary runs on CPU
//! with the CPU-only install and on CUDA with the full wheel or a host's own libtorch.
//!
//! [`init`] also tells glibc's allocator, which libtorch's CPU tensors come from, to keep freed
//! memory for reuse ([`keep_freed_memory`]). By default every block of 128 kB to 32 MB, and every
//! one larger, is a fresh `mmap` that the kernel faults in and zeroes page by page and `munmap`s
//! again when the tensor dies; the map networks' 300 x 300 activations are such blocks at every
//! layer of every step. Measured on the 2-core CI machine (`simgrasp train --arch ggcnn`, 80 images,
//! one epoch): 13.6 s wall, 11.6 s of it in the kernel, before; 6.5 s and 0.8 s after.

use crate::util::error::{Error, Result};
use std::sync::OnceLock;

/// Which device a caller asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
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
    /// Whether the allocator now keeps freed memory ([`keep_freed_memory`]; false off glibc).
    pub freed_memory_kept: bool,
}

/// The most free memory glibc keeps at the top of its heap before giving it back: 1 GiB, more
/// than a map-network training step frees at once (its batch-8 activations are ~100 MB each).
const TRIM_THRESHOLD_BYTES: libc::c_int = 1 << 30;

/// Asks glibc to serve every allocation from its heaps (no `mmap` per large block) and to keep up
/// to [`TRIM_THRESHOLD_BYTES`] of freed memory for reuse. The cost: a process's resident memory
/// stays near its peak instead of falling after each step. True when glibc took both settings.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn keep_freed_memory() -> bool {
    // SAFETY: mallopt only changes the allocator's parameters; valid at any time, from any thread.
    // Blocks already mapped stay valid and are unmapped as before when freed. A request larger
    // than a thread arena's heap (64 MB) still gets its own mapping (glibc falls back to mmap).
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0) == 1
            && libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES) == 1
    }
}

/// Off glibc the allocator is left as it is.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn keep_freed_memory() -> bool {
    false
}

static RUNTIME: OnceLock<TorchRuntime> = OnceLock::new();

/// Loads the CUDA part of libtorch if it is there and tunes the allocator
/// ([`keep_freed_memory`]). Idempotent; call before any tensor is made.
pub fn init() -> &'static TorchRuntime {
    RUNTIME.get_or_init(|| {
        let freed_memory_kept = keep_freed_memory();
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
                freed_memory_kept,
            }
        } else {
            TorchRuntime {
                cuda_library_loaded: true,
                cuda_library_error: None,
                freed_memory_kept,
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
/// The tch crate (and with it the libtorch API) this simgrasp is built against (Cargo.toml pins
/// it, and scripts/setup the matching PyPI torch wheel).
pub const TCH_VERSION: &str = "0.24.0";

/// One line on libtorch: its threads, CUDA and cuDNN.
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

    /// Minor page faults of the calling thread so far (the kernel's count).
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn thread_faults() -> i64 {
        // SAFETY: getrusage fills the zeroed struct it is given.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        assert_eq!(
            unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut usage) },
            0
        );
        usage.ru_minflt
    }

    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn freed_memory_is_reused_without_faulting_it_in_again() {
        assert!(init().freed_memory_kept);
        // 48 MB: above glibc's largest automatic mmap threshold (32 MB), so untuned it is mapped
        // and faulted in afresh each time; within a thread arena's 64 MB heap once tuned.
        const BYTES: usize = 48 << 20;
        let pages = (BYTES / 4096) as i64;
        let round = || {
            let before = thread_faults();
            let block = vec![1u8; BYTES];
            std::hint::black_box(&block);
            drop(block);
            thread_faults() - before
        };
        // The count works: a fresh mapping of the same size faults in every page it touches.
        let fresh = {
            let before = thread_faults();
            // SAFETY: an anonymous private mapping, written within its length, then unmapped.
            unsafe {
                let p = libc::mmap(
                    std::ptr::null_mut(),
                    BYTES,
                    libc::PROT_READ | libc::PROT_WRITE,
                    libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                    -1,
                    0,
                );
                assert_ne!(p, libc::MAP_FAILED);
                std::ptr::write_bytes(p.cast::<u8>(), 1, BYTES);
                libc::munmap(p, BYTES);
            }
            thread_faults() - before
        };
        assert!(fresh > pages / 2, "{fresh} faults for {pages} fresh pages");
        round();
        let second = round();
        assert!(
            second < pages / 10,
            "second round: {second} faults for {pages} reused pages"
        );
    }

    #[test]
    fn auto_falls_back_to_cpu_without_cuda() {
        let device = device(DeviceRequest::Auto).unwrap();
        assert_eq!(device == tch::Device::Cpu, !tch::Cuda::is_available());
    }
}
