//! Fitting a mesh to the device's limits. Every pass binds a part's vertex array whole as a
//! storage buffer (vertex pulling) and its texture as one 2D texture, so a mesh whose arrays
//! exceed `max_storage_buffer_binding_size` / `max_buffer_size`, or whose texture is wider or
//! taller than `max_texture_dimension_2d`, is split into parts. Each part is drawn with its own
//! bindings in the same render pass; the depth test makes the draw order irrelevant, so the
//! image is the unsplit one's (up to ties between coincident triangles).
//!
//! **Texture tiles.** A texture of `L` texels along an axis with limit `T < L` is cut into
//! `n = ⌈L / (T − 2M)⌉` tiles whose cores (`T − 2M` texels) partition the axis, each stored
//! with `M` extra texels on both sides: wrapped in `u` (the sampler repeats in longitude),
//! clamped in `v`. A triangle goes to the tile whose core holds the lowest texel of its UV box
//! (`u` unwrapped by whole turns so that texel is in `[0, L)`); with `M = ⌈E⌉ + 2` for the
//! largest box extent `E`, its whole bilinear footprint lies inside the tile, so sampling the
//! tile at the re-based coordinate `u' = (u·L − start) / len` reads the same texels as the whole
//! texture. An axis that fits is not tiled and its coordinate is kept as it is.
//!
//! **Buffer parts.** Each tile's triangles, in mesh order, are packed greedily into parts of at
//! most `⌊B / 32⌋` vertices and `⌊B / 4⌋` indices (`B` = the array limit; 32-byte
//! [`GpuVertex`], `u32` indices), vertices re-indexed within the part.

use super::RenderError;
use super::limits::DeviceLimits;
use super::pipeline::GpuVertex;
use crate::mesh::Mesh;
use rayon::prelude::*;
use std::borrow::Cow;

/// Bytes of one vertex on the GPU.
const VERTEX_BYTES: u64 = std::mem::size_of::<GpuVertex>() as u64;
/// Bytes of one index.
const INDEX_BYTES: u64 = 4;
/// Texels a triangle's footprint reaches beyond its UV box: bilinear filtering reads one
/// neighbour, and one more absorbs the f32 rounding of re-based coordinates.
const FILTER_TEXELS: f64 = 2.0;

/// One texture (or tile of one) as uploaded: sRGB RGBA8, row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tile {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// A part of the mesh: positions and part-local indices (what the per-view CPU work reads),
/// the vertices to upload, and which tile colours it.
#[derive(Debug)]
pub(crate) struct Part<'a> {
    pub mesh: Cow<'a, Mesh>,
    pub vertices: Vec<GpuVertex>,
    pub tile: usize,
}

/// The mesh fitted to the device.
#[derive(Debug)]
pub(crate) struct Fitted<'a> {
    pub parts: Vec<Part<'a>>,
    pub tiles: Vec<Tile>,
}

/// The tiling of one texture axis of `len` texels.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    len: u32,
    count: u32,
    core: u32,
    margin: u32,
}

impl Axis {
    /// One tile, the whole axis.
    fn whole(len: u32) -> Self {
        Self { len, count: 1, core: len, margin: 0 }
    }

    /// The tiling of an axis of `len` texels under limit `limit`, for triangles whose UV boxes
    /// span at most `extent()` texels along it.
    fn new(len: u32, limit: u32, extent: impl FnOnce() -> f64, what: &str, adapter: &str) -> Result<Self, RenderError> {
        if len <= limit {
            return Ok(Self::whole(len));
        }
        let margin = (extent().ceil() + FILTER_TEXELS) as u64;
        if 2 * margin >= u64::from(limit) {
            return Err(RenderError::Limit {
                what: format!("a tile of the {what} texture with its {margin}-texel margins (pixels per side)"),
                needed: 2 * margin + 1,
                name: "max_texture_dimension_2d",
                max: u64::from(limit),
                adapter: adapter.to_owned(),
            });
        }
        let margin = margin as u32;
        let core = limit - 2 * margin;
        Ok(Self { len, count: len.div_ceil(core), core, margin })
    }

    /// First texel of tile `i` (its margin included; may be negative or past the end).
    fn start(&self, i: u32) -> i64 {
        i64::from(i * self.core) - i64::from(self.margin)
    }

    /// Texels stored for tile `i`.
    fn tile_len(&self, i: u32) -> u32 {
        self.core.min(self.len - i * self.core) + 2 * self.margin
    }

    /// The tile whose core holds texel coordinate `lo`.
    fn tile_of(&self, lo: f64) -> u32 {
        ((lo / f64::from(self.core)).floor().max(0.0) as u32).min(self.count - 1)
    }

    /// Texture coordinate in tile `i` of texel coordinate `t`, or `original` when untiled.
    fn rebase(&self, i: u32, t: f64, original: f32) -> f32 {
        if self.count == 1 { original } else { ((t - self.start(i) as f64) / f64::from(self.tile_len(i))) as f32 }
    }
}

/// A triangle's UV box in texels: lowest `x, y`, extents, and the whole turns subtracted from
/// its `u` so that `x ∈ [0, W)` (`v` is clamped to the texture, as the sampler clamps it).
#[derive(Debug, Clone, Copy)]
struct TexelBox {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    turns: f64,
}

fn texel_box(uvs: &[[f32; 2]], t: &[u32], (tw, th): (f64, f64)) -> TexelBox {
    let us = [0, 1, 2].map(|k| f64::from(uvs[t[k] as usize][0]) * tw);
    let vs = [0, 1, 2].map(|k| (f64::from(uvs[t[k] as usize][1]) * th).clamp(0.0, th));
    let lo_u = us.iter().copied().fold(f64::INFINITY, f64::min);
    let hi_u = us.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo_v, hi_v) =
        (vs.iter().copied().fold(f64::INFINITY, f64::min), vs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let turns = (lo_u / tw).floor();
    TexelBox { x: lo_u - turns * tw, y: lo_v, w: hi_u - lo_u, h: hi_v - lo_v, turns }
}

/// The GPU vertex `i` of `mesh` with texture coordinate `uv`: colour white and UV `(0, 0)`
/// where the mesh has none, so one shader handles both (colour × texture).
fn gpu_vertex(mesh: &Mesh, i: usize, uv: [f32; 2]) -> GpuVertex {
    GpuVertex { position: mesh.positions[i], color: mesh.colors.as_ref().map_or([1.0; 3], |c| c[i]), uv }
}

/// Tile `(ix, iy)` of `texture`: columns wrapped, rows clamped.
fn tile_pixels(texture: &image::RgbImage, ax: &Axis, ay: &Axis, ix: u32, iy: u32) -> Tile {
    let (width, height) = (ax.tile_len(ix), ay.tile_len(iy));
    let (sx, sy) = (ax.start(ix), ay.start(iy));
    let (tw, th) = (i64::from(texture.width()), i64::from(texture.height()));
    let raw = texture.as_raw();
    let mut rgba = vec![255u8; width as usize * height as usize * 4];
    rgba.par_chunks_mut(width as usize * 4).enumerate().for_each(|(b, row)| {
        let y = (sy + b as i64).clamp(0, th - 1);
        for (a, px) in row.chunks_exact_mut(4).enumerate() {
            let x = (sx + a as i64).rem_euclid(tw);
            let at = ((y * tw + x) * 3) as usize;
            px[..3].copy_from_slice(&raw[at..at + 3]);
        }
    });
    Tile { width, height, rgba }
}

/// [`fit_mesh`] of `mesh` and of its far layer ([`Mesh::far`]), the far layer's parts after the
/// near layer's, each part keeping its own layer's tiles.
pub(crate) fn fit_layers<'a>(mesh: &'a Mesh, limits: &DeviceLimits, adapter: &str) -> Result<Fitted<'a>, RenderError> {
    let mut fitted = fit_mesh(mesh, limits, adapter)?;
    if let Some(far) = mesh.far.as_deref() {
        let layer = fit_mesh(far, limits, adapter)?;
        let first_tile = fitted.tiles.len();
        fitted.parts.extend(layer.parts.into_iter().map(|p| Part { tile: p.tile + first_tile, ..p }));
        fitted.tiles.extend(layer.tiles);
    }
    Ok(fitted)
}

/// Splits `mesh` into parts and its texture into tiles that fit `limits` (see the module
/// docs); a mesh that fits is one borrowed part. A [`RenderError::Limit`] names what cannot be
/// split small enough: one triangle over the array limit, or tile margins over the texture
/// limit.
pub(crate) fn fit_mesh<'a>(mesh: &'a Mesh, limits: &DeviceLimits, adapter: &str) -> Result<Fitted<'a>, RenderError> {
    let array = limits.array_bytes();
    let limit_name =
        if limits.binding_bytes <= limits.buffer_bytes { "max_storage_buffer_binding_size" } else { "max_buffer_size" };
    if 3 * VERTEX_BYTES > array {
        return Err(RenderError::Limit {
            what: "the vertex buffer of one triangle (bytes)".into(),
            needed: 3 * VERTEX_BYTES,
            name: limit_name,
            max: array,
            adapter: adapter.to_owned(),
        });
    }
    let textured = match (&mesh.texture, &mesh.uvs) {
        (Some(t), Some(uv)) => Some((t, uv)),
        _ => None,
    };
    let side = limits.texture_side;
    let boxes: Option<Vec<TexelBox>> =
        textured.filter(|(t, _)| t.width() > side || t.height() > side).map(|(t, uv)| {
            let size = (f64::from(t.width()), f64::from(t.height()));
            mesh.indices.par_chunks_exact(3).map(|tri| texel_box(uv, tri, size)).collect()
        });
    let (ax, ay) = match textured {
        Some((t, _)) => {
            let what = format!("{}x{}", t.width(), t.height());
            let extent =
                |f: fn(&TexelBox) -> f64| boxes.as_ref().map_or(0.0, |b| b.par_iter().map(f).reduce(|| 0.0, f64::max));
            (
                Axis::new(t.width(), side, || extent(|b| b.w), &what, adapter)?,
                Axis::new(t.height(), side, || extent(|b| b.h), &what, adapter)?,
            )
        }
        None => (Axis::whole(1), Axis::whole(1)),
    };
    let untiled = ax.count == 1 && ay.count == 1;
    let fits = mesh.positions.len() as u64 * VERTEX_BYTES <= array && mesh.indices.len() as u64 * INDEX_BYTES <= array;
    let whole_tile = |t: &image::RgbImage| tile_pixels(t, &ax, &ay, 0, 0);
    if untiled && fits {
        let vertices = (0..mesh.positions.len())
            .into_par_iter()
            .map(|i| gpu_vertex(mesh, i, mesh.uvs.as_ref().map_or([0.0; 2], |t| t[i])))
            .collect();
        let tile = textured.map_or_else(|| Tile { width: 1, height: 1, rgba: vec![255; 4] }, |(t, _)| whole_tile(t));
        return Ok(Fitted { parts: vec![Part { mesh: Cow::Borrowed(mesh), vertices, tile: 0 }], tiles: vec![tile] });
    }

    // Triangles by tile (row-major grid index), in mesh order.
    let tile_count = (ax.count * ay.count) as usize;
    let mut by_tile: Vec<Vec<u32>> = vec![Vec::new(); tile_count];
    for t in 0..mesh.indices.len() / 3 {
        let k = boxes.as_ref().map_or(0, |b| (ay.tile_of(b[t].y) * ax.count + ax.tile_of(b[t].x)) as usize);
        by_tile[k].push(t as u32);
    }
    let max_vertices = (array / VERTEX_BYTES) as usize;
    let max_indices = (array / INDEX_BYTES) as usize;
    let size = mesh.texture.as_ref().map_or((1.0, 1.0), |t| (f64::from(t.width()), f64::from(t.height())));
    // Per global vertex: its index in the part being built and the turns its `u` was shifted by
    // (a vertex shared by triangles unwrapped differently is duplicated).
    let mut local = vec![(u32::MAX, 0.0f64); mesh.positions.len()];
    let mut fitted = Fitted { parts: Vec::new(), tiles: Vec::new() };
    for (grid, tris) in by_tile.iter().enumerate() {
        if tris.is_empty() {
            continue;
        }
        let (ix, iy) = (grid as u32 % ax.count, grid as u32 / ax.count);
        let tile = fitted.tiles.len();
        fitted.tiles.push(match textured {
            Some((t, _)) => tile_pixels(t, &ax, &ay, ix, iy),
            None => Tile { width: 1, height: 1, rgba: vec![255; 4] },
        });
        let mut touched: Vec<u32> = Vec::new();
        let mut part = Part { mesh: Cow::Owned(Mesh::default()), vertices: Vec::new(), tile };
        for &t in tris {
            let corners = &mesh.indices[3 * t as usize..3 * t as usize + 3];
            let turns = boxes.as_ref().map_or(0.0, |b| b[t as usize].turns);
            let new =
                corners.iter().filter(|&&c| local[c as usize].0 == u32::MAX || local[c as usize].1 != turns).count();
            if part.vertices.len() + new > max_vertices || part.mesh.indices.len() + 3 > max_indices {
                for &c in &touched {
                    local[c as usize] = (u32::MAX, 0.0);
                }
                touched.clear();
                let full = std::mem::replace(
                    &mut part,
                    Part { mesh: Cow::Owned(Mesh::default()), vertices: Vec::new(), tile },
                );
                fitted.parts.push(full);
            }
            for &c in corners {
                let (id, shift) = local[c as usize];
                let index = if id != u32::MAX && shift == turns {
                    id
                } else {
                    let id = part.vertices.len() as u32;
                    let uv = mesh.uvs.as_ref().map_or([0.0; 2], |uvs| {
                        let [u, v] = uvs[c as usize];
                        let tu = (f64::from(u) - turns) * size.0;
                        [ax.rebase(ix, tu, u), ay.rebase(iy, f64::from(v) * size.1, v)]
                    });
                    part.vertices.push(gpu_vertex(mesh, c as usize, uv));
                    let m = part.mesh.to_mut();
                    m.positions.push(mesh.positions[c as usize]);
                    if local[c as usize].0 == u32::MAX {
                        local[c as usize] = (id, turns);
                        touched.push(c);
                    }
                    id
                };
                part.mesh.to_mut().indices.push(index);
            }
        }
        for &c in &touched {
            local[c as usize] = (u32::MAX, 0.0);
        }
        fitted.parts.push(part);
    }
    Ok(fitted)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(binding: u64, side: u32) -> DeviceLimits {
        DeviceLimits { binding_bytes: binding, buffer_bytes: u64::MAX, texture_side: side }
    }

    /// A `w×h` grid of quads textured with a `tw×th` gradient, UVs at pixel centres and the
    /// seam column at `u > 1`, as `mesh::build_mesh` makes them.
    fn grid(w: u32, h: u32, tw: u32, th: u32) -> Mesh {
        let mut m = Mesh { uvs: Some(Vec::new()), ..Default::default() };
        for y in 0..h {
            for x in 0..=w {
                m.positions.push([x as f32, y as f32, 1.0]);
                let uv = [(x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32];
                m.uvs.as_mut().unwrap().push(uv);
            }
        }
        for y in 0..h - 1 {
            for x in 0..w {
                let a = y * (w + 1) + x;
                m.indices.extend([a, a + w + 1, a + 1, a + 1, a + w + 1, a + w + 2]);
            }
        }
        m.texture = Some(image::RgbImage::from_fn(tw, th, |x, y| image::Rgb([x as u8, y as u8, (x ^ y) as u8])));
        m
    }

    /// The texel of `tile` (nearest) under `uv`, and of the whole texture under the original.
    fn texel(tile: &Tile, uv: [f32; 2]) -> [u8; 3] {
        let x = ((uv[0] * tile.width as f32).floor() as i64).rem_euclid(i64::from(tile.width)) as usize;
        let y = ((uv[1] * tile.height as f32).floor() as i64).clamp(0, i64::from(tile.height) - 1) as usize;
        let at = (y * tile.width as usize + x) * 4;
        [tile.rgba[at], tile.rgba[at + 1], tile.rgba[at + 2]]
    }

    /// Every triangle of `fitted` as its three (position, texel) corners, sorted.
    fn corners(fitted: &Fitted) -> Vec<[([u32; 3], [u8; 3]); 3]> {
        let mut out: Vec<_> = fitted
            .parts
            .iter()
            .flat_map(|p| {
                p.mesh.indices.chunks_exact(3).map(move |t| {
                    [0, 1, 2].map(|k| {
                        let v = &p.vertices[t[k] as usize];
                        (v.position.map(f32::to_bits), texel(&fitted.tiles[p.tile], v.uv))
                    })
                })
            })
            .collect();
        out.sort();
        out
    }

    #[test]
    fn a_mesh_that_fits_is_one_borrowed_part() {
        let m = grid(8, 4, 16, 8);
        let f = fit_mesh(&m, &limits(1 << 20, 64), "test").unwrap();
        assert_eq!(f.parts.len(), 1);
        assert!(matches!(f.parts[0].mesh, Cow::Borrowed(_)));
        assert_eq!((f.tiles[0].width, f.tiles[0].height), (16, 8));
    }

    #[test]
    fn parts_stay_within_the_binding_and_keep_every_triangle() {
        let m = grid(16, 8, 32, 16);
        let whole = fit_mesh(&m, &limits(1 << 20, 64), "test").unwrap();
        // 40 vertices (1280 bytes) per part at most, against 136 in the mesh.
        let split = fit_mesh(&m, &limits(1280, 64), "test").unwrap();
        assert!(split.parts.len() >= 4, "{} parts", split.parts.len());
        for p in &split.parts {
            assert!(p.vertices.len() * 32 <= 1280 && p.mesh.indices.len() * 4 <= 1280);
            assert_eq!(p.mesh.positions.len(), p.vertices.len());
        }
        assert_eq!(corners(&split), corners(&whole));
    }

    #[test]
    fn tiles_read_the_texels_of_the_whole_texture() {
        // 224×112 texture (UVs at texel centres), 64-texel limit: 7-texel quads, so 9-texel
        // margins, 46-texel cores and 5×3 tiles.
        let m = grid(32, 16, 224, 112);
        let whole = fit_mesh(&m, &limits(1 << 20, 256), "test").unwrap();
        let tiled = fit_mesh(&m, &limits(1 << 20, 64), "test").unwrap();
        assert_eq!(tiled.tiles.len(), 15);
        assert!(tiled.tiles.iter().all(|t| t.width <= 64 && t.height <= 64));
        assert_eq!(corners(&tiled), corners(&whole));
    }

    #[test]
    fn what_cannot_be_split_is_a_limit_error() {
        let m = grid(4, 2, 256, 128);
        // 64-texel quads need 2·66 texels of margin: more than a 100-texel tile.
        let e = fit_mesh(&m, &limits(1 << 20, 100), "test").unwrap_err();
        assert!(matches!(e, RenderError::Limit { name: "max_texture_dimension_2d", max: 100, .. }), "{e}");
        let e = fit_mesh(&m, &limits(64, 4096), "test").unwrap_err();
        assert!(matches!(e, RenderError::Limit { needed: 96, max: 64, .. }), "{e}");
    }
}
