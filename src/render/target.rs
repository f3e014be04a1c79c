//! Off-screen targets: one render pass into an sRGB colour texture with a reversed depth
//! buffer, then a copy to a mappable buffer (rows padded to 256 bytes) and read back.

use super::pipeline::{COLOR_FORMAT, DEPTH_FORMAT, Params};
use super::{RenderError, Scene};
use image::RgbImage;
use wgpu::util::DeviceExt;

/// A rendered image read back from the GPU: sRGB RGBA8, alpha 255 where a triangle covered the
/// pixel and 0 where nothing did.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGBA8 (sRGB-encoded colour).
    pub rgba: Vec<u8>,
}

impl Frame {
    /// Whether a triangle covered pixel `(x, y)`.
    pub fn covered(&self, x: u32, y: u32) -> bool {
        self.rgba[((y * self.width + x) * 4 + 3) as usize] > 0
    }

    /// The colour channels as an 8-bit sRGB image (uncovered pixels black).
    pub fn to_rgb(&self) -> RgbImage {
        let rgb = self.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        RgbImage::from_raw(self.width, self.height, rgb).expect("RGBA8 frame has w·h pixels")
    }
}

/// Renders one pass of `width×height` with `params`, once per part of `scene`'s mesh with that
/// part's buffers and texture bound; `pulled[k]` is part `k`'s triangle list for vertex-pulling
/// draws (the placeholder where missing). `encode(pass, k)` records part `k`'s draws (the
/// pipeline, vertex and index buffers are its to set).
pub(crate) fn render_frame(
    scene: &Scene,
    (width, height): (u32, u32),
    params: &Params,
    pulled: &[&wgpu::Buffer],
    mut encode: impl FnMut(&mut wgpu::RenderPass<'_>, usize),
) -> Result<Frame, RenderError> {
    let renderer = scene.renderer;
    let mesh = &scene.gpu;
    let ctx = &renderer.ctx;
    let device = &ctx.device;
    let max = scene.limits.texture_side;
    if width == 0 || height == 0 || width > max || height > max {
        return Err(RenderError::Size { width, height, max });
    }
    let unpadded = width * 4;
    let padded = unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let readback_bytes = u64::from(padded) * u64::from(height);
    ctx.check_limit(
        &format!("the {width}x{height} readback buffer (bytes)"),
        readback_bytes,
        "max_buffer_size",
        scene.limits.buffer_bytes,
    )?;
    let scopes = ctx.scopes();
    let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
    let texture = |label, format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color =
        texture("colour target", COLOR_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let depth = texture("depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("params"),
        contents: bytemuck::bytes_of(params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let bind_groups: Vec<wgpu::BindGroup> = mesh
        .parts
        .iter()
        .enumerate()
        .map(|(k, part)| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("scene"),
                layout: &renderer.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: part.vertices.as_entire_binding() },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: pulled.get(k).copied().unwrap_or(&mesh.no_pulled).as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(&mesh.textures[part.texture]),
                    },
                    wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::Sampler(&renderer.sampler) },
                ],
            })
        })
        .collect();
    let color_view = color.create_view(&Default::default());
    let depth_view = depth.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("cylstereo render"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                // Reversed depth: 0 is infinitely far.
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        for (k, group) in bind_groups.iter().enumerate() {
            pass.set_bind_group(0, group, &[]);
            encode(&mut pass, k);
        }
    }
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: readback_bytes,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &color,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        size,
    );
    ctx.queue.submit([encoder.finish()]);
    scopes.finish("rendering a view")?;
    let (tx, rx) = std::sync::mpsc::channel();
    readback.map_async(wgpu::MapMode::Read, .., move |r| {
        // The receiver outlives the wait below; a send can only fail if it is gone.
        let _ = tx.send(r);
    });
    ctx.wait()?;
    rx.recv()
        .map_err(|_| RenderError::Gpu("readback callback never ran".into()))?
        .map_err(|e| RenderError::Gpu(format!("mapping the readback buffer failed: {e}")))?;
    let view = readback
        .get_mapped_range(..)
        .map_err(|e| RenderError::Gpu(format!("reading the mapped buffer failed: {e}")))?;
    let mut rgba = Vec::with_capacity((unpadded * height) as usize);
    for row in view.chunks_exact(padded as usize) {
        rgba.extend_from_slice(&row[..unpadded as usize]);
    }
    Ok(Frame { width, height, rgba })
}
