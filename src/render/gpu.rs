//! The wgpu device a [`super::Renderer`] draws with: its own ([`GpuContext::new`], what the
//! process-wide [`super::Renderer::shared`] uses) or a caller's ([`GpuContext::from_device`]).
//!
//! Off-screen only (no window, no surface). A context of its own prefers a real GPU; without
//! one, Mesa's lavapipe (software Vulkan, adapter name "llvmpipe") is used. With no adapter at
//! all the error says how to install lavapipe, the cause wgpu gave kept as its source.
//!
//! wgpu's default reaction to a validation error, an out-of-memory error or a lost device is a
//! panic. Here every resource creation and submission runs inside [`ErrorScopes`]; on a context
//! of its own the uncaptured-error handler and the device-lost callback also record what
//! happened, and [`GpuContext::wait`] turns a recorded failure into a [`RenderError::Gpu`].

use super::RenderError;
use std::sync::{Arc, Mutex};

/// A device, its queue and what adapter they came from.
#[derive(Debug)]
pub struct GpuContext {
    /// The logical device.
    pub device: wgpu::Device,
    /// Its submission queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, backend and type, for messages.
    pub info: wgpu::AdapterInfo,
    /// The first error wgpu reported outside any error scope, or that the device was lost
    /// (recorded on a context of its own only: a caller's device keeps the caller's handlers).
    failure: Arc<Mutex<Option<String>>>,
}

/// Validation, out-of-memory and internal error scopes pushed around a block of wgpu calls
/// (on this thread, like wgpu's scope stack); [`ErrorScopes::finish`] pops them.
pub(crate) struct ErrorScopes<'a> {
    ctx: &'a GpuContext,
    /// In push order; popped in reverse.
    guards: Vec<wgpu::ErrorScopeGuard>,
}

impl ErrorScopes<'_> {
    /// Pops the scopes; the first captured error (or a recorded device loss) becomes an error
    /// naming `what` was being done.
    pub(crate) fn finish(mut self, what: &str) -> Result<(), RenderError> {
        let mut first = None;
        while let Some(guard) = self.guards.pop() {
            if let Some(e) = pollster::block_on(guard.pop()) {
                first.get_or_insert(e.to_string());
            }
        }
        match first {
            Some(e) => Err(RenderError::Gpu(format!("{what}: {e}"))),
            None => self.ctx.check_failure(what),
        }
    }
}

impl GpuContext {
    /// A device of its own: a high-performance adapter (a software one only as the fallback)
    /// and a device with the adapter's own limits, so large meshes fit in one buffer. Takes
    /// ~100 ms on lavapipe, which is why [`super::Renderer::shared`] makes one per process.
    pub fn new() -> Result<GpuContext, RenderError> {
        pollster::block_on(Self::create())
    }

    /// The caller's `device` and `queue` (clones of the same handles), e.g. an application's
    /// own, with whatever features and limits it was created with: scenes are fitted to its
    /// limits. Its uncaptured-error handler and device-lost callback stay the caller's; the
    /// renderer's own calls run in error scopes, so their failures still come back as errors.
    pub fn from_device(device: &wgpu::Device, queue: &wgpu::Queue) -> GpuContext {
        GpuContext {
            device: device.clone(),
            queue: queue.clone(),
            info: device.adapter_info(),
            failure: Arc::new(Mutex::new(None)),
        }
    }

    async fn create() -> Result<GpuContext, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let options = |force_fallback_adapter| wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter,
            compatible_surface: None,
            apply_limit_buckets: false,
        };
        let adapter = match instance.request_adapter(&options(false)).await {
            Ok(a) => a,
            // The first attempt's error is the cause: the fallback's only says there is none either.
            Err(first) => instance.request_adapter(&options(true)).await.map_err(|_| RenderError::NoAdapter(first))?,
        };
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
            .map_err(|source| RenderError::NoDevice { adapter: info.name.clone(), source })?;
        let failure = Arc::new(Mutex::new(None));
        let record = |slot: &Arc<Mutex<Option<String>>>, message: String| {
            if let Ok(mut s) = slot.lock() {
                s.get_or_insert(message);
            }
        };
        let slot = failure.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| record(&slot, e.to_string())));
        let slot = failure.clone();
        device.set_device_lost_callback(move |reason, message| {
            record(&slot, format!("the GPU device was lost ({reason:?}): {message}"));
        });
        Ok(GpuContext { device, queue, info, failure })
    }

    /// Pushes error scopes for the wgpu calls that follow; see [`ErrorScopes`].
    pub(crate) fn scopes(&self) -> ErrorScopes<'_> {
        let guards = [wgpu::ErrorFilter::Validation, wgpu::ErrorFilter::OutOfMemory, wgpu::ErrorFilter::Internal]
            .map(|f| self.device.push_error_scope(f))
            .into();
        ErrorScopes { ctx: self, guards }
    }

    /// An error if wgpu reported a failure outside any scope or lost the device. Sticky: a
    /// lost device stays lost, so every later render fails too.
    fn check_failure(&self, what: &str) -> Result<(), RenderError> {
        match self.failure.lock().map(|f| f.clone()) {
            Ok(None) => Ok(()),
            Ok(Some(e)) => Err(RenderError::Gpu(format!("{what}: {e}"))),
            Err(_) => Err(RenderError::Gpu(format!("{what}: the GPU error record is poisoned"))),
        }
    }

    /// Fails with [`RenderError::Limit`] when `needed` exceeds the device limit `name` = `max`.
    pub(crate) fn check_limit(&self, what: &str, needed: u64, name: &'static str, max: u64) -> Result<(), RenderError> {
        if needed > max {
            return Err(RenderError::Limit { what: what.to_owned(), needed, name, max, adapter: self.describe() });
        }
        Ok(())
    }

    /// Human-readable adapter description, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)`.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?})", self.info.name, self.info.backend, self.info.device_type)
    }

    /// Blocks until all submitted work has finished.
    pub fn wait(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu(format!("waiting for the GPU failed: {e}")))?;
        self.check_failure("rendering")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Renderer;

    #[test]
    fn shared_context_is_created_once() {
        let a = &Renderer::shared().expect("lavapipe or a GPU must be installed for the tests").ctx;
        let b = &Renderer::shared().unwrap().ctx;
        assert!(std::ptr::eq(a, b));
        assert!(!a.describe().is_empty());
    }

    #[test]
    fn a_validation_error_in_a_scope_is_a_typed_error() {
        let ctx = &Renderer::shared().unwrap().ctx;
        let scopes = ctx.scopes();
        // A buffer both mappable for reading and writing is invalid.
        let _bad = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("invalid on purpose"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
            mapped_at_creation: false,
        });
        let e = scopes.finish("making a test buffer").unwrap_err();
        assert!(matches!(&e, RenderError::Gpu(m) if m.starts_with("making a test buffer:")), "{e}");
        // Captured by the scope, so the shared context is still healthy.
        ctx.wait().unwrap();
    }

    #[test]
    fn an_error_outside_any_scope_fails_the_next_wait_instead_of_panicking() {
        // A context of its own: the failure is sticky and would poison the shared one.
        let ctx = GpuContext::new().unwrap();
        let _bad = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("invalid on purpose"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
            mapped_at_creation: false,
        });
        let e = ctx.wait().unwrap_err();
        assert!(e.to_string().contains("GPU error: rendering"), "{e}");
    }

    #[test]
    fn limits_are_named_in_the_error() {
        let ctx = &Renderer::shared().unwrap().ctx;
        assert!(ctx.check_limit("a buffer (bytes)", 10, "max_buffer_size", 10).is_ok());
        let e = ctx.check_limit("a buffer (bytes)", 11, "max_buffer_size", 10).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("a buffer (bytes): 11 exceeds the GPU's max_buffer_size limit of 10"), "{text}");
    }
}
