//! A [`Mesh`] uploaded to the GPU once per render job.

use super::pipeline::GpuVertex;
use super::{RenderError, Renderer};
use crate::mesh::Mesh;
use wgpu::util::DeviceExt;

/// Vertex buffer (also readable as storage for vertex pulling), index buffer and base-colour
/// texture of one mesh.
#[derive(Debug)]
pub struct GpuMesh {
    /// Interleaved vertex array (position, colour; `GpuVertex`).
    pub vertices: wgpu::Buffer,
    /// The mesh's triangle indices.
    pub indices: wgpu::Buffer,
    /// Number of indices (3 per triangle).
    pub index_count: u32,
    /// The sRGB base-colour texture, or 1×1 white for vertex-coloured meshes.
    pub texture: wgpu::TextureView,
    /// A one-triangle placeholder bound where a pass pulls no triangles.
    pub no_pulled: wgpu::Buffer,
}

impl GpuMesh {
    /// Checks `mesh` and uploads it. Vertex colours default to white and UVs to `(0, 0)` when
    /// absent, so one shader handles vertex-coloured and textured meshes (colour × texture).
    pub fn upload(renderer: &Renderer, mesh: &Mesh) -> Result<Self, RenderError> {
        check_mesh(mesh)?;
        let ctx = renderer.ctx;
        check_limits(ctx, mesh)?;
        let scopes = ctx.scopes();
        let vertices: Vec<GpuVertex> = mesh
            .positions
            .iter()
            .enumerate()
            .map(|(i, &position)| GpuVertex {
                position,
                color: mesh.colors.as_ref().map_or([1.0; 3], |c| c[i]),
                uv: mesh.uvs.as_ref().map_or([0.0; 2], |t| t[i]),
            })
            .collect();
        let vertices = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
        });
        let indices = index_buffer(renderer, &mesh.indices, "mesh indices");
        let (w, h, rgba) = match (&mesh.texture, &mesh.uvs) {
            (Some(t), Some(_)) => {
                let rgba = image::DynamicImage::ImageRgb8(t.clone()).to_rgba8();
                (t.width(), t.height(), rgba.into_raw())
            }
            _ => (1, 1, vec![255; 4]),
        };
        let texture = ctx.device.create_texture_with_data(
            &ctx.queue,
            &wgpu::TextureDescriptor {
                label: Some("base colour"),
                size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8UnormSrgb,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &rgba,
        );
        let mesh = GpuMesh {
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
            texture: texture.create_view(&Default::default()),
            no_pulled: index_buffer(renderer, &[], "no pulled triangles"),
        };
        scopes.finish("uploading the mesh")?;
        Ok(mesh)
    }
}

/// An index buffer usable both for indexed draws and as a storage array for vertex pulling.
/// Empty lists get one degenerate triangle (zero-sized bindings are not allowed); callers draw
/// by their own count.
pub(crate) fn index_buffer(renderer: &Renderer, indices: &[u32], label: &str) -> wgpu::Buffer {
    let placeholder = [0u32; 3];
    let contents = if indices.is_empty() { &placeholder[..] } else { indices };
    renderer.ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(contents),
        usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE,
    })
}

/// Checks, before anything is created, that `mesh` fits the device: its vertex and index arrays
/// are bound whole as storage buffers (vertex pulling), so each must fit one binding and one
/// buffer; the per-view triangle lists are subsets of the indices, so they fit too.
fn check_limits(ctx: &super::gpu::GpuContext, mesh: &Mesh) -> Result<(), RenderError> {
    let limits = ctx.device.limits();
    let vertex_bytes = (mesh.positions.len() * std::mem::size_of::<GpuVertex>()) as u64;
    let index_bytes = (mesh.indices.len() * std::mem::size_of::<u32>()) as u64;
    for (what, bytes) in [
        (format!("the vertex buffer of the {}-vertex mesh (bytes)", mesh.positions.len()), vertex_bytes),
        (format!("the index buffer of the {}-triangle mesh (bytes)", mesh.indices.len() / 3), index_bytes),
    ] {
        let binding = limits.max_storage_buffer_binding_size;
        ctx.check_limit(&what, bytes, "max_storage_buffer_binding_size", binding)?;
        ctx.check_limit(&what, bytes, "max_buffer_size", limits.max_buffer_size)?;
    }
    if let (Some(t), Some(_)) = (&mesh.texture, &mesh.uvs) {
        let side = u64::from(t.width().max(t.height()));
        let what = format!("the mesh's {}x{} texture (pixels per side)", t.width(), t.height());
        ctx.check_limit(&what, side, "max_texture_dimension_2d", u64::from(limits.max_texture_dimension_2d))?;
    }
    Ok(())
}

/// Rejects meshes the GPU cannot draw: no triangles, indices out of range, attribute arrays of
/// the wrong length, non-finite positions, or a texture without UVs.
fn check_mesh(mesh: &Mesh) -> Result<(), RenderError> {
    let n = mesh.positions.len();
    let bad = |why: String| Err(RenderError::BadMesh(why));
    if mesh.indices.is_empty() || !mesh.indices.len().is_multiple_of(3) {
        return bad(format!("{} indices is not a positive multiple of 3", mesh.indices.len()));
    }
    if let Some(&i) = mesh.indices.iter().find(|&&i| i as usize >= n) {
        return bad(format!("index {i} out of range for {n} vertices"));
    }
    if mesh.colors.as_ref().is_some_and(|c| c.len() != n) {
        return bad("colour count differs from vertex count".into());
    }
    if mesh.uvs.as_ref().is_some_and(|t| t.len() != n) {
        return bad("texture-coordinate count differs from vertex count".into());
    }
    if mesh.texture.is_some() && mesh.uvs.is_none() {
        return bad("a texture without texture coordinates".into());
    }
    if mesh.positions.iter().flatten().any(|v| !v.is_finite()) {
        return bad("non-finite vertex position".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_broken_meshes() {
        let tri = Mesh { positions: vec![[0.0; 3]; 3], indices: vec![0, 1, 2], ..Default::default() };
        assert!(check_mesh(&tri).is_ok());
        let out_of_range = Mesh { indices: vec![0, 1, 3], ..tri.clone() };
        assert!(matches!(check_mesh(&out_of_range), Err(RenderError::BadMesh(_))));
        let no_triangles = Mesh { indices: vec![], ..tri.clone() };
        assert!(check_mesh(&no_triangles).is_err());
        let nan = Mesh { positions: vec![[f32::NAN; 3]; 3], ..tri.clone() };
        assert!(check_mesh(&nan).is_err());
        let colours = Mesh { colors: Some(vec![[1.0; 3]; 2]), ..tri };
        assert!(check_mesh(&colours).is_err());
    }
}
