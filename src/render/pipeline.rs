//! The render pipelines and the [`Renderer`] that owns them with their device: the
//! process-wide one ([`Renderer::shared`]) or one on a caller's device ([`Renderer::new`]).
//!
//! All pipelines share one bind group layout (uniform [`Params`], the vertex array as a storage
//! buffer for vertex pulling, a pulled-triangle index list, the base-colour texture and its
//! sampler), draw into an `Rgba8UnormSrgb` colour target with a `Depth32Float` reversed depth
//! buffer (`near / distance`, test `Greater`), and cull nothing: the mesh is seen from inside.

use super::{GpuContext, RenderError};
use bytemuck::{Pod, Zeroable};
use std::sync::{Mutex, OnceLock};

/// Colour target format: linear shader output is stored sRGB-encoded, as PNGs want it.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Per-pass constants, laid out as `Params` in `shaders/common.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Params {
    /// World → view frame, column-major 4×4.
    pub view: [[f32; 4]; 4],
    /// Pinhole `fx, fy, cx, cy` (pixels).
    pub intrinsics: [f32; 4],
    /// Output width, height (pixels), near distance (scene units), `h_max` of a cylindrical output.
    pub size: [f32; 4],
    /// Eye sign (−1 left, +1 right), `ipd/2` (scene units), pole merge from / to (radians).
    pub ods: [f32; 4],
    /// `[1 if cylindrical output else 0, 0, 0, 0]`.
    pub flags: [u32; 4],
}

/// One vertex as the GPU sees it (`Vertex` / `VertexIn` in `shaders/common.wgsl`): position in
/// the camera frame, linear RGB colour, texture coordinate.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuVertex {
    /// Position (scene units).
    pub position: [f32; 3],
    /// Linear RGB.
    pub color: [f32; 3],
    /// Texture coordinate (u right, v down).
    pub uv: [f32; 2],
}

/// Which vertex shader a pass uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PipelineKind {
    /// Perspective pinhole (`vs_pinhole`).
    Pinhole,
    /// Exact per-vertex panorama / ODS projection (`vs_ods`).
    Ods,
    /// The same for seam triangles by vertex pulling, three instances (`vs_ods_seam`).
    OdsSeam,
    /// ODS slit cameras, one instance per output column (`vs_column` + `fs_column`).
    Columns,
}

/// A device plus the compiled pipelines: the process's shared one, or one per caller's device.
#[derive(Debug)]
pub struct Renderer {
    /// Device and queue.
    pub ctx: GpuContext,
    pub(crate) layout: wgpu::BindGroupLayout,
    pub(crate) sampler: wgpu::Sampler,
    pinhole: wgpu::RenderPipeline,
    ods: wgpu::RenderPipeline,
    ods_seam: wgpu::RenderPipeline,
    columns: wgpu::RenderPipeline,
}

static RENDERER: OnceLock<Renderer> = OnceLock::new();
/// Held while the shared renderer is set up, so two threads do not both make one.
static SETUP: Mutex<()> = Mutex::new(());

impl Renderer {
    /// The process-wide renderer on a device of its own ([`GpuContext::new`]), set up on the
    /// first successful call (device and shaders take ~100 ms on lavapipe) and reused by every
    /// later one. A failed setup is returned as it is (its cause kept) and tried again on the
    /// next call.
    pub fn shared() -> Result<&'static Renderer, RenderError> {
        if let Some(r) = RENDERER.get() {
            return Ok(r);
        }
        let _setup = SETUP.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(r) = RENDERER.get() {
            return Ok(r);
        }
        let renderer = Self::with_context(GpuContext::new()?)?;
        Ok(RENDERER.get_or_init(|| renderer))
    }

    /// A renderer on the caller's `device` and `queue` (see [`GpuContext::from_device`]), for an
    /// application that has its own wgpu device: its scenes ([`super::Scene::with_renderer`])
    /// are fitted to that device's limits. Compiles the pipelines; their errors are returned.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Renderer, RenderError> {
        Self::with_context(GpuContext::from_device(device, queue))
    }

    /// Compiles the pipelines on `ctx`'s device.
    fn with_context(ctx: GpuContext) -> Result<Renderer, RenderError> {
        let device = &ctx.device;
        let scopes = ctx.scopes();
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty,
            count: None,
        };
        let storage = wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cylstereo scene"),
            entries: &[
                entry(
                    0,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
                entry(1, storage),
                entry(2, storage),
                entry(
                    3,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                ),
                entry(4, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cylstereo"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let common = include_str!("../../shaders/common.wgsl");
        let module = |name: &str, body: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(format!("{common}\n{body}").into()),
            })
        };
        let pinhole_module = module("pinhole.wgsl", include_str!("../../shaders/pinhole.wgsl"));
        let ods_module = module("ods.wgsl", include_str!("../../shaders/ods.wgsl"));
        let columns_module = module("ods_columns.wgsl", include_str!("../../shaders/ods_columns.wgsl"));

        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<GpuVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        };
        let build = |label: &str, module: &wgpu::ShaderModule, vs: &str, fs: &str, pulled: bool| {
            let buffers = [Some(vertex_layout.clone())];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: if pulled { &[] } else { &buffers },
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let pinhole = build("pinhole", &pinhole_module, "vs_pinhole", "fs_main", false);
        let ods = build("ods", &ods_module, "vs_ods", "fs_main", false);
        let ods_seam = build("ods seam", &ods_module, "vs_ods_seam", "fs_main", true);
        let columns = build("ods columns", &columns_module, "vs_column", "fs_column", false);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("base colour"),
            // Panorama textures wrap in longitude (the mesh's seam column has u > 1).
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        scopes.finish("compiling the render pipelines")?;
        Ok(Renderer { ctx, layout, sampler, pinhole, ods, ods_seam, columns })
    }

    /// The pipeline for `kind`.
    pub(crate) fn pipeline(&self, kind: PipelineKind) -> &wgpu::RenderPipeline {
        match kind {
            PipelineKind::Pinhole => &self.pinhole,
            PipelineKind::Ods => &self.ods,
            PipelineKind::OdsSeam => &self.ods_seam,
            PipelineKind::Columns => &self.columns,
        }
    }
}

impl Params {
    /// Constants for a `width×height` output seen from `pose` (camera-to-world): the view
    /// matrix is `pose⁻¹`; intrinsics, eye and flags start zeroed (mono, equirectangular).
    pub fn new(pose: &crate::camera::Pose, width: u32, height: u32) -> Self {
        let inv = pose.inverse();
        let view = glam::DMat4::from_rotation_translation(inv.rotation, inv.translation);
        Self {
            view: view.as_mat4().to_cols_array_2d(),
            intrinsics: [0.0; 4],
            size: [width as f32, height as f32, super::NEAR, 0.0],
            ods: [0.0; 4],
            flags: [0; 4],
        }
    }

    /// Sets the eye: sign (−1 left, +1 right), viewing-circle radius `ipd/2` and the pole merge
    /// elevations, from `ods`.
    pub fn with_eye(mut self, ods: &crate::camera::OdsCamera, eye: crate::camera::Eye) -> Self {
        self.ods = [
            eye.sign() as f32,
            (0.5 * ods.ipd) as f32,
            ods.merge_from_deg.to_radians() as f32,
            ods.merge_to_deg.to_radians() as f32,
        ];
        self
    }
}
