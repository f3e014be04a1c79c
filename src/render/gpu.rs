//! The wgpu device: one per process, created on first use and shared by every render.
//!
//! Off-screen only (no window, no surface). A real GPU is preferred; without one, Mesa's
//! lavapipe (software Vulkan, adapter name "llvmpipe") is used. With no adapter at all the
//! error says how to install lavapipe.

use super::RenderError;
use std::sync::OnceLock;

/// A device, its queue and what adapter they came from.
#[derive(Debug)]
pub struct GpuContext {
    /// The logical device.
    pub device: wgpu::Device,
    /// Its submission queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, backend and type, for messages.
    pub info: wgpu::AdapterInfo,
}

/// The process-wide context (or the reason there is none, as text: errors are not `Clone`).
static SHARED: OnceLock<Result<GpuContext, String>> = OnceLock::new();

impl GpuContext {
    /// The shared context, created on the first call (adapter request + device creation take
    /// ~100 ms on lavapipe, so every render in the process reuses it).
    pub fn shared() -> Result<&'static GpuContext, RenderError> {
        SHARED
            .get_or_init(|| pollster::block_on(Self::create()).map_err(|e| e.to_string()))
            .as_ref()
            .map_err(|msg| RenderError::NoAdapter(msg.clone()))
    }

    /// Requests a high-performance adapter (a software one only as the fallback) and a device
    /// with the adapter's own limits, so large meshes fit in one buffer.
    async fn create() -> Result<GpuContext, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let mut adapter = None;
        for force_fallback_adapter in [false, true] {
            let options = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter,
                compatible_surface: None,
                apply_limit_buckets: false,
            };
            if let Ok(a) = instance.request_adapter(&options).await {
                adapter = Some(a);
                break;
            }
        }
        let adapter = adapter.ok_or_else(|| {
            RenderError::NoAdapter("wgpu found no GPU and no software Vulkan driver".into())
        })?;
        let info = adapter.get_info();
        let descriptor = wgpu::DeviceDescriptor {
            label: Some("cylstereo"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) = adapter
            .request_device(&descriptor)
            .await
            .map_err(|e| RenderError::NoAdapter(format!("adapter {} refused a device: {e}", info.name)))?;
        Ok(GpuContext { device, queue, info })
    }

    /// Human-readable adapter description, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)`.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?})", self.info.name, self.info.backend, self.info.device_type)
    }

    /// Blocks until all submitted work has finished.
    pub fn wait(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu(format!("waiting for the GPU failed: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_context_is_created_once() {
        let a = GpuContext::shared().expect("lavapipe or a GPU must be installed for the tests");
        let b = GpuContext::shared().unwrap();
        assert!(std::ptr::eq(a, b));
        assert!(!a.describe().is_empty());
    }
}
