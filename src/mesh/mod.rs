//! Per-pixel meshes of a panorama with depth.
//!
//! Vertex `(x, y)` sits at `d(x, y)·(sin θ, h, cos θ)` in the camera frame (X right, Y down,
//! Z forward). Neighbouring pixels are joined by two triangles; the last column joins the first
//! (the seam is closed). Triangles that span a depth discontinuity are cut (see [`CutOptions`]).
//! A textured mesh may instead take large triangles where its surface is flat ([`Simplify`]).

pub mod adaptive;
mod build;
mod cut;
mod grid;
pub mod layer;
mod load;
mod scale;

pub use adaptive::Simplify;
pub use build::{ColorMode, MeshError, MeshOptions, build_mesh, build_mesh_textured};
pub use cut::CutOptions;
pub use grid::{DEFAULT_MAX_TRIANGLES, grid_size};
pub use layer::LayerOptions;
pub use load::{LoadError, load_mesh};
pub use scale::{Scale, ScaleOptions, ScaleSource, estimate_scale, scale_from_ground};

/// A triangle mesh in the camera frame.
///
/// Triangles are wound counter-clockwise as seen from the origin (the viewer inside the
/// panorama): for `(a, b, c)`, `(b − a) × (c − a)` points towards the origin.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Positions in the camera frame (X right, Y down, Z forward), scene units.
    pub positions: Vec<[f32; 3]>,
    /// Linear-RGB vertex colours in `[0, 1]`, one per position, if the mesh is vertex-coloured.
    pub colors: Option<Vec<[f32; 3]>>,
    /// Texture coordinates (u right, v down, as glTF), one per position, if textured.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// The sRGB texture that `uvs` index, sampled with horizontal repeat.
    pub texture: Option<image::RgbImage>,
    /// Triangle vertex indices, three per triangle.
    pub indices: Vec<u32>,
    /// The far layer: surfaces hidden from the centre behind depth edges, continued from the
    /// far side ([`layer`]); vertex-coloured, drawn with the same depth test, never with a far
    /// layer of its own. Exported as a second glTF primitive.
    pub far: Option<Box<Mesh>>,
}

impl Mesh {
    /// Number of triangles, the far layer's included.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3 + self.far_triangle_count()
    }

    /// Number of triangles of the far layer (0 without one).
    pub fn far_triangle_count(&self) -> usize {
        self.far.as_ref().map_or(0, |f| f.triangle_count())
    }

    /// Multiplies every position by `s` (e.g. metres per depth unit), the far layer's too.
    pub fn scale(&mut self, s: f32) {
        for p in &mut self.positions {
            *p = p.map(|v| v * s);
        }
        if let Some(far) = &mut self.far {
            far.scale(s);
        }
    }

    /// Axis-aligned bounds `(min, max)` of the positions (the near layer's, not the far
    /// layer's); `None` for an empty mesh.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(mut lo, mut hi), p| {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
            (lo, hi)
        }))
    }
}
