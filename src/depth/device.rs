//! Choosing where the network runs: the CPU (burn's flex backend for training, the
//! [`super::cpu`] engine for inference), or wgpu on a GPU (`gpu` feature).

use burn::tensor::Device;

/// Compute device for the depth network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeviceChoice {
    /// The CPU, multi-threaded: burn's flex backend (pure Rust); inference packs the network
    /// into [`super::CpuDispNet`] ([`super::InferenceNet`]).
    #[default]
    Cpu,
    /// burn's wgpu backend on the default (preferably high-power) GPU.
    Gpu,
}

/// The requested device is not available in this build.
#[derive(Debug, thiserror::Error)]
#[error("--device gpu needs a build with GPU support: rebuild with `cargo build --release --features gpu`")]
pub struct NoGpuSupport;

impl DeviceChoice {
    /// The burn device.
    pub fn device(self) -> Result<Device, NoGpuSupport> {
        match self {
            Self::Cpu => Ok(Device::flex()),
            #[cfg(feature = "gpu")]
            Self::Gpu => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
            #[cfg(not(feature = "gpu"))]
            Self::Gpu => Err(NoGpuSupport),
        }
    }
}
