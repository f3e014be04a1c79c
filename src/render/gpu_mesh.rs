//! A [`Mesh`] uploaded to the GPU once per render job, as the parts [`super::split`] fitted
//! to the device's limits.

use super::pipeline::GpuVertex;
use super::split::Fitted;
use super::{RenderError, Renderer};
use crate::mesh::Mesh;
use wgpu::util::DeviceExt;

/// One part's vertex buffer (also readable as storage for vertex pulling), index buffer and
/// which of the mesh's textures colours it.
#[derive(Debug)]
pub(crate) struct GpuPart {
    /// Interleaved vertex array (`GpuVertex`).
    pub vertices: wgpu::Buffer,
    /// The part's triangle indices.
    pub indices: wgpu::Buffer,
    /// Number of indices (3 per triangle).
    pub index_count: u32,
    /// Index into [`GpuMesh::textures`].
    pub texture: usize,
}

/// The uploaded parts of one mesh and their base-colour textures (the texture tiles, or 1×1
/// white for vertex-coloured meshes).
#[derive(Debug)]
pub struct GpuMesh {
    pub(crate) parts: Vec<GpuPart>,
    pub(crate) textures: Vec<wgpu::TextureView>,
    /// A one-triangle placeholder bound where a pass pulls no triangles.
    pub(crate) no_pulled: wgpu::Buffer,
}

impl GpuMesh {
    /// Uploads the parts and tiles of `fitted`.
    pub(crate) fn upload(renderer: &Renderer, fitted: &Fitted) -> Result<Self, RenderError> {
        let ctx = &renderer.ctx;
        let scopes = ctx.scopes();
        let parts = fitted
            .parts
            .iter()
            .map(|p| GpuPart {
                vertices: ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("mesh vertices"),
                    contents: bytemuck::cast_slice::<GpuVertex, u8>(&p.vertices),
                    usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
                }),
                indices: index_buffer(renderer, &p.mesh.indices, "mesh indices"),
                index_count: p.mesh.indices.len() as u32,
                texture: p.tile,
            })
            .collect();
        let textures = fitted
            .tiles
            .iter()
            .map(|t| {
                let texture = ctx.device.create_texture_with_data(
                    &ctx.queue,
                    &wgpu::TextureDescriptor {
                        label: Some("base colour"),
                        size: wgpu::Extent3d { width: t.width, height: t.height, depth_or_array_layers: 1 },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: wgpu::TextureFormat::Rgba8UnormSrgb,
                        usage: wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    },
                    wgpu::util::TextureDataOrder::LayerMajor,
                    &t.rgba,
                );
                texture.create_view(&Default::default())
            })
            .collect();
        let mesh = GpuMesh { parts, textures, no_pulled: index_buffer(renderer, &[], "no pulled triangles") };
        scopes.finish("uploading the mesh")?;
        Ok(mesh)
    }

    /// Number of parts the mesh was split into to fit the device (1 when it fits whole).
    pub fn part_count(&self) -> usize {
        self.parts.len()
    }

    /// Number of base-colour textures (tiles) uploaded.
    pub fn texture_count(&self) -> usize {
        self.textures.len()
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

/// Rejects meshes the GPU cannot draw: no triangles, indices out of range, attribute arrays of
/// the wrong length, non-finite positions, or a texture without UVs.
pub(crate) fn check_mesh(mesh: &Mesh) -> Result<(), RenderError> {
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
