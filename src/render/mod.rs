//! Off-screen wgpu rendering of meshes: novel pinhole views, panoramas from a moved centre,
//! and omnidirectional stereo (ODS) pairs.
//!
//! A [`Renderer`] is a device with the compiled pipelines: the process-wide one
//! ([`Renderer::shared`], a GPU or else lavapipe), or one on an application's own wgpu device
//! ([`Renderer::new`]). A [`Scene`] uploads a mesh once with a renderer and any number of views
//! are rendered from it. Every view returns a [`Frame`] (sRGB RGBA8, alpha = coverage); the
//! [`background`] module fills what no triangle covered from the source panorama at infinity.
//!
//! Two ODS methods, which agree to ≥ 35 dB PSNR on the test scenes:
//! * [`ods_fast`] (default): one pass per eye, each vertex projected to its exact ODS pixel;
//! * [`ods_columns`]: the paper's construction, one slit camera per output column, with
//!   triangles sorted into angular sectors so each column draws only what can reach it.
//!
//! [`over_under`], [`side_by_side`], [`anaglyph`], [`psnr`]: eye layouts, red–cyan anaglyphs
//! and image comparison. `raycast` (feature `testkit`): exact CPU ray casting of analytic scenes,
//! the ground truth for tests.

pub mod background;
mod compose;
mod gpu;
mod gpu_mesh;
pub mod limits;
pub mod ods_columns;
pub mod ods_fast;
mod pipeline;
#[cfg(any(test, feature = "testkit"))]
pub mod raycast;
mod seam;
mod split;
pub mod stereo;
mod target;
pub mod view;

pub use compose::{AnaglyphMode, ComposeError, anaglyph, over_under, psnr, side_by_side};
pub use gpu::GpuContext;
pub use gpu_mesh::GpuMesh;
pub use limits::{DeviceLimits, RenderLimits};
pub use pipeline::Renderer;
pub use target::Frame;

use crate::mesh::Mesh;
use std::borrow::Cow;

/// What the renderer can fail with.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No usable adapter (no GPU and no software Vulkan); wgpu's reason is the source.
    #[error(
        "no GPU adapter: wgpu found no GPU and no software Vulkan driver. Install a Vulkan driver; \
         without a GPU, Mesa's software renderer works: `apt-get install mesa-vulkan-drivers libvulkan1`"
    )]
    NoAdapter(#[source] wgpu::RequestAdapterError),
    /// The adapter refused to create a device; wgpu's reason is the source.
    #[error("GPU adapter {adapter} refused a device")]
    NoDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's error.
        #[source]
        source: wgpu::RequestDeviceError,
    },
    /// The device reported a failure while rendering or reading back.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The mesh cannot be drawn.
    #[error("mesh cannot be rendered: {0}")]
    BadMesh(String),
    /// A resource would exceed one of the device's limits; checked before creating it.
    #[error(
        "{what}: {needed} exceeds the GPU's {name} limit of {max} ({adapter}); use a smaller \
         input or output (rendering this size needs a GPU with a larger limit)"
    )]
    Limit {
        /// What would be created.
        what: String,
        /// Its size, in the limit's unit (bytes, or pixels for texture sides).
        needed: u64,
        /// The wgpu limit's name.
        name: &'static str,
        /// The limit's value.
        max: u64,
        /// The adapter, for the report.
        adapter: String,
    },
    /// The output is empty or larger than the device's textures.
    #[error("output size {width}x{height} is empty or exceeds the device limit of {max} pixels")]
    Size {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The device's largest texture side.
        max: u32,
    },
}

/// A mesh ready to render: the CPU copy (views sort its triangles), split into parts that fit
/// the device (`render/split.rs`: one part, the mesh itself, when it fits whole; the far layer's
/// parts after the near layer's), and their GPU buffers.
#[derive(Debug)]
pub struct Scene<'a> {
    /// The mesh in the camera frame.
    pub mesh: &'a Mesh,
    /// Its uploaded buffers.
    pub gpu: GpuMesh,
    /// The renderer (and so the device) it was uploaded with.
    pub renderer: &'a Renderer,
    /// The limits the scene was fitted to (the device's, capped by the [`RenderLimits`]).
    pub limits: DeviceLimits,
    /// Positions and part-local indices of each part, in the order of `gpu`'s parts.
    pub(crate) parts: Vec<Cow<'a, Mesh>>,
}

impl<'a> Scene<'a> {
    /// Uploads `mesh` with the shared renderer (created on first use), fitted to the device's
    /// own limits.
    pub fn new(mesh: &'a Mesh) -> Result<Self, RenderError> {
        Self::with_limits(mesh, &RenderLimits::default())
    }

    /// Uploads `mesh` fitted to the device's limits capped by `caps`: buffers and textures
    /// over them are split (`render/split.rs`); a [`RenderError::Limit`] where that cannot help.
    pub fn with_limits(mesh: &'a Mesh, caps: &RenderLimits) -> Result<Self, RenderError> {
        Self::with_renderer(Renderer::shared()?, mesh, caps)
    }

    /// Uploads `mesh` with `renderer` (e.g. one on the caller's device, [`Renderer::new`]),
    /// fitted to its device's limits capped by `caps`.
    pub fn with_renderer(renderer: &'a Renderer, mesh: &'a Mesh, caps: &RenderLimits) -> Result<Self, RenderError> {
        gpu_mesh::check_mesh(mesh)?;
        if let Some(far) = &mesh.far {
            gpu_mesh::check_mesh(far)?;
        }
        let limits = caps.apply(&renderer.ctx.device.limits());
        let fitted = split::fit_layers(mesh, &limits, &renderer.ctx.describe())?;
        let gpu = GpuMesh::upload(renderer, &fitted)?;
        let parts = fitted.parts.into_iter().map(|p| p.mesh).collect();
        Ok(Self { mesh, gpu, renderer, limits, parts })
    }
}

/// Nearest distance drawn (scene units). Depth is stored as `NEAR / distance` in f32, whose
/// relative precision is the same at every distance, so a tiny near plane costs nothing; it
/// only drops geometry within 0.1 mm of the eye for metric scenes.
pub(crate) const NEAR: f32 = 1e-4;
