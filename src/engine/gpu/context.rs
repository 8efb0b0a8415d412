//! The wgpu device: adapter detection, device creation, and the rule every
//! GPU test follows when no adapter is present.

use crate::error::{Error, Result};

/// Environment variable that makes a missing GPU adapter a test failure.
pub const REQUIRE_GPU_VAR: &str = "CASIMIR_REQUIRE_GPU";

/// An open GPU device and its queue (cheap to clone: wgpu handles are shared).
#[derive(Clone, Debug)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says about itself.
    pub info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Opens the preferred adapter (backends and adapter may be chosen with
    /// wgpu's `WGPU_BACKEND` / `WGPU_ADAPTER_NAME` environment variables).
    pub fn new() -> Result<Self> {
        pollster::block_on(Self::open())
    }

    async fn open() -> Result<Self> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| Error::Runtime(format!("no GPU adapter: {e}")))?;
        let info = adapter.get_info();
        let have = adapter.limits();
        // The kernels bind up to 9 storage buffers and use 8 KiB of shared
        // memory; ask for the adapter's buffer sizes so large systems fit.
        let limits = wgpu::Limits {
            max_storage_buffers_per_shader_stage: have.max_storage_buffers_per_shader_stage,
            max_storage_buffer_binding_size: have.max_storage_buffer_binding_size,
            max_buffer_size: have.max_buffer_size,
            ..wgpu::Limits::default()
        };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("casimir"),
                required_limits: limits,
                ..Default::default()
            })
            .await
            .map_err(|e| Error::Runtime(format!("cannot open GPU device {}: {e}", info.name)))?;
        Ok(GpuContext {
            device,
            queue,
            info,
        })
    }

    /// A one-line description of the adapter.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.device_type, self.info.backend
        )
    }
}

/// The device for a GPU test, or `None` to skip it: without an adapter the
/// test panics if `CASIMIR_REQUIRE_GPU=1` (CI), else prints why it skips.
pub fn test_device() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if std::env::var(REQUIRE_GPU_VAR).is_ok_and(|v| v == "1") {
                panic!("{REQUIRE_GPU_VAR}=1 but no GPU is usable: {e}");
            }
            eprintln!("skipping: no GPU adapter (set {REQUIRE_GPU_VAR}=1 to require one)");
            None
        }
    }
}
