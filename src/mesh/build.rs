//! Building the per-pixel mesh.

use super::adaptive::{GridVertex, Lattice, Simplify, adaptive_indices};
use super::layer::{LayerGrid, LayerOptions, far_layer};
use super::{CutOptions, Mesh};
use crate::pano::{DepthError, DepthMap, Panorama, srgb_to_linear};
use glam::Vec3;
use rayon::prelude::*;

/// How the mesh carries colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorMode {
    /// One linear-RGB colour per vertex (COLOR_0 in glTF).
    #[default]
    Vertex,
    /// UVs into the panorama embedded as a texture (TEXCOORD_0 + base-colour texture). The seam
    /// column is duplicated with `u > 1` so the texture repeats across it.
    Texture,
}

/// Options for [`build_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshOptions {
    /// Use every `step`-th pixel in both directions (1 = every pixel). The last row is always
    /// included so the mesh spans the whole band.
    pub step: u32,
    /// Which triangles to drop at depth edges.
    pub cut: CutOptions,
    /// Close the top and bottom with a fan to a vertex on the axis.
    pub caps: bool,
    /// Vertex colours or texture.
    pub color: ColorMode,
    /// Accept scattered NaN depth (no vertex there); whole NaN rows are always accepted.
    pub allow_missing: bool,
    /// Build the far layer behind depth edges ([`Mesh::far`], [`super::layer`]) for eyes this
    /// far off centre; `None`: the mesh alone.
    pub layers: Option<LayerOptions>,
    /// With [`ColorMode::Texture`]: large triangles where the surface is flat ([`super::adaptive`]);
    /// `None` (and always in vertex mode, whose colours need every vertex): the uniform grid's
    /// two triangles per cell.
    pub simplify: Option<Simplify>,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self {
            step: 1,
            cut: CutOptions::default(),
            caps: false,
            color: ColorMode::Vertex,
            allow_missing: false,
            layers: None,
            simplify: None,
        }
    }
}

/// Why a mesh could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MeshError {
    /// Depth and image disagree, or the depth holds unusable values.
    #[error(transparent)]
    Depth(#[from] DepthError),
    /// `step` must be at least 1.
    #[error("mesh step must be at least 1 (got {0})")]
    Step(u32),
}

/// Builds the mesh of `pano` with per-pixel depth `depth` (same size; NaN = no vertex).
///
/// ```
/// use cylstereo::camera::{PanoCamera, ProjectionKind};
/// use cylstereo::mesh::{CutOptions, MeshOptions, build_mesh};
/// use cylstereo::pano::{DepthMap, Panorama};
/// let cam = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 16, 4).unwrap();
/// let pano = Panorama::from_srgb(cam, image::Rgb32FImage::new(16, 4));
/// let depth = DepthMap::filled(16, 4, 2.0);
/// let opts = MeshOptions { cut: CutOptions::NONE, ..Default::default() };
/// let mesh = build_mesh(&pano, &depth, &opts).unwrap();
/// assert_eq!(mesh.triangle_count(), 2 * 16 * 3); // 2·W·(H−1): the seam is closed
/// ```
pub fn build_mesh(pano: &Panorama, depth: &DepthMap, opts: &MeshOptions) -> Result<Mesh, MeshError> {
    let mut mesh = build_geometry(pano, depth, opts)?;
    if opts.color == ColorMode::Texture {
        mesh.texture = Some(image::DynamicImage::ImageRgb32F(pano.image.clone()).to_rgb8());
    }
    Ok(mesh)
}

/// Builds the mesh of `pano` and `depth` (both at the mesh's grid size, see
/// [`super::grid_size`]) textured with `texture`: the same panorama at any resolution, usually
/// the full-size photo. UVs are resolution-free (`u = (x + 0.5)/W`, `v = (y + 0.5)/H` of the
/// grid), so grid pixel `(x, y)` samples the texture in the same direction; `opts.color` is
/// taken as [`ColorMode::Texture`].
pub fn build_mesh_textured(
    pano: &Panorama,
    depth: &DepthMap,
    opts: &MeshOptions,
    texture: image::RgbImage,
) -> Result<Mesh, MeshError> {
    let mut mesh = build_geometry(pano, depth, &MeshOptions { color: ColorMode::Texture, ..*opts })?;
    mesh.texture = Some(texture);
    Ok(mesh)
}

/// [`build_mesh`] without the texture image.
fn build_geometry(pano: &Panorama, depth: &DepthMap, opts: &MeshOptions) -> Result<Mesh, MeshError> {
    let (w, h) = pano.size();
    depth.check_size(&pano.source, w, h)?;
    depth.validate_with(&pano.source, opts.allow_missing)?;
    if opts.step == 0 {
        return Err(MeshError::Step(0));
    }
    let xs: Vec<u32> = (0..w).step_by(opts.step as usize).collect();
    let mut ys: Vec<u32> = (0..h).step_by(opts.step as usize).collect();
    if *ys.last().expect("h > 0") != h - 1 {
        ys.push(h - 1);
    }
    let textured = opts.color == ColorMode::Texture;
    // Texture mode appends a copy of column 0 at u > 1 so the seam quad does not span the image.
    let nc = xs.len() + usize::from(textured);
    let col = |i: usize| xs[i % xs.len()];

    let grid: Vec<GridVertex> = ys
        .par_iter()
        .flat_map_iter(|&y| {
            (0..nc).map(move |i| {
                let x = col(i);
                let (theta, hh) = pano.camera.pixel_to_theta_h(f64::from(x), f64::from(y));
                let d = depth.get(x, y);
                let valid = d.is_finite() && d > 0.0 && hh.is_finite();
                let (s, c) = (theta as f32).sin_cos();
                let p = if valid { Vec3::new(s, hh as f32, c) * d } else { Vec3::ZERO };
                GridVertex { p, d, valid }
            })
        })
        .collect();

    // Compact: only valid vertices are emitted.
    let mut remap = vec![u32::MAX; grid.len()];
    let mut next = 0u32;
    for (r, g) in remap.iter_mut().zip(&grid) {
        if g.valid {
            *r = next;
            next += 1;
        }
    }

    let mut positions = Vec::with_capacity(next as usize);
    let mut colors = (!textured).then(|| Vec::with_capacity(next as usize));
    let mut uvs = textured.then(|| Vec::with_capacity(next as usize));
    for (j, &y) in ys.iter().enumerate() {
        for i in 0..nc {
            let g = &grid[j * nc + i];
            if !g.valid {
                continue;
            }
            positions.push(g.p.to_array());
            let x = col(i);
            if let Some(c) = colors.as_mut() {
                let px = pano.image.get_pixel(x, y).0;
                c.push(px.map(srgb_to_linear));
            }
            if let Some(t) = uvs.as_mut() {
                // The duplicated seam column sits one full turn to the right.
                let xf = if i >= xs.len() { f64::from(w) } else { f64::from(x) };
                t.push([((xf + 0.5) / f64::from(w)) as f32, ((f64::from(y) + 0.5) / f64::from(h)) as f32]);
            }
        }
    }

    let cut = opts.cut;
    let mut indices: Vec<u32> = match opts.simplify.filter(|_| textured) {
        Some(simplify) => {
            let lattice = Lattice { nc, ny: ys.len(), vertices: &grid, remap: &remap, seam: true };
            adaptive_indices(&lattice, &cut, &simplify)
        }
        None => uniform_indices(&grid, &remap, nc, ys.len(), xs.len(), textured, &cut),
    };

    if opts.caps {
        add_cap(&grid, &remap, 0, nc, false, &mut positions, &mut colors, &mut uvs, &mut indices);
        add_cap(&grid, &remap, ys.len() - 1, nc, true, &mut positions, &mut colors, &mut uvs, &mut indices);
    }
    if opts.simplify.is_some() && textured {
        drop_unused(&mut positions, &mut uvs, &mut indices);
    }

    let far = opts.layers.and_then(|layers| {
        let nx = xs.len();
        let at = |j: usize, i: usize| &grid[j * nc + i];
        let cells = || (0..ys.len()).flat_map(|j| (0..nx).map(move |i| (j, i)));
        let layer_grid = LayerGrid {
            nx,
            ny: ys.len(),
            depth: cells().map(|(j, i)| if at(j, i).valid { at(j, i).d } else { f32::NAN }).collect(),
            dirs: cells().map(|(j, i)| if at(j, i).valid { at(j, i).p / at(j, i).d } else { Vec3::ZERO }).collect(),
            colors: cells().map(|(j, i)| pano.image.get_pixel(xs[i], ys[j]).0.map(srgb_to_linear)).collect(),
            phi: ys.iter().map(|&y| pano.camera.pixel_to_theta_h(0.0, f64::from(y)).1.atan()).collect(),
        };
        far_layer(&layer_grid, &layers, &cut).map(Box::new)
    });
    Ok(Mesh { positions, colors, uvs, texture: None, indices, far })
}

/// The uniform grid's triangles: two per cell of the `nc × ny` vertex grid, those with an
/// invalid vertex or dropped by `cut` left out. Texture mode's extra column closes the seam
/// itself; vertex mode wraps to column 0.
fn uniform_indices(
    grid: &[GridVertex],
    remap: &[u32],
    nc: usize,
    ny: usize,
    quads_per_row: usize,
    textured: bool,
    cut: &CutOptions,
) -> Vec<u32> {
    let right = |i: usize| if textured { i + 1 } else { (i + 1) % quads_per_row };
    (0..ny.saturating_sub(1))
        .into_par_iter()
        .flat_map_iter(|j| {
            (0..quads_per_row).flat_map(move |i| {
                let a = j * nc + i;
                let b = j * nc + right(i);
                let c = (j + 1) * nc + i;
                let d = (j + 1) * nc + right(i);
                let tri = move |t: [usize; 3]| {
                    let [p, q, r] = t.map(|k| grid[k]);
                    (p.valid && q.valid && r.valid && cut.keep(p.p, q.p, r.p, [p.d, q.d, r.d]))
                        .then(|| t.map(|k| remap[k]))
                };
                // Wound so the normal faces the origin (see `Mesh`).
                [tri([a, c, b]), tri([b, c, d])].into_iter().flatten().flatten()
            })
        })
        .collect()
}

/// Removes the vertices no triangle uses (inside an adaptive mesh's large triangles), keeping
/// the order of the rest.
fn drop_unused(positions: &mut Vec<[f32; 3]>, uvs: &mut Option<Vec<[f32; 2]>>, indices: &mut [u32]) {
    let mut new_id = vec![u32::MAX; positions.len()];
    for &i in indices.iter() {
        new_id[i as usize] = 0;
    }
    let mut next = 0;
    for id in &mut new_id {
        if *id == 0 {
            *id = next;
            next += 1;
        }
    }
    let keep = |k: usize| new_id[k] != u32::MAX;
    *positions = positions.iter().enumerate().filter(|&(k, _)| keep(k)).map(|(_, p)| *p).collect();
    if let Some(t) = uvs.as_mut() {
        *t = t.iter().enumerate().filter(|&(k, _)| keep(k)).map(|(_, p)| *p).collect();
    }
    indices.par_iter_mut().for_each(|i| *i = new_id[*i as usize]);
}

/// Fans grid row `row` to a new vertex on the axis at the row's mean height. `bottom` flips the
/// winding so the cap faces the origin.
#[allow(clippy::too_many_arguments)]
fn add_cap(
    grid: &[GridVertex],
    remap: &[u32],
    row: usize,
    nc: usize,
    bottom: bool,
    positions: &mut Vec<[f32; 3]>,
    colors: &mut Option<Vec<[f32; 3]>>,
    uvs: &mut Option<Vec<[f32; 2]>>,
    indices: &mut Vec<u32>,
) {
    let ring = &grid[row * nc..(row + 1) * nc];
    let valid: Vec<usize> = (0..nc).filter(|&i| ring[i].valid).collect();
    if valid.is_empty() {
        return;
    }
    let mean_y = valid.iter().map(|&i| ring[i].p.y).sum::<f32>() / valid.len() as f32;
    let centre = positions.len() as u32;
    positions.push([0.0, mean_y, 0.0]);
    if let Some(c) = colors.as_mut() {
        let ids: Vec<u32> = valid.iter().map(|&i| remap[row * nc + i]).collect();
        let mut mean = [0.0f32; 3];
        for &k in &ids {
            for ch in 0..3 {
                mean[ch] += c[k as usize][ch] / ids.len() as f32;
            }
        }
        c.push(mean);
    }
    if let Some(t) = uvs.as_mut() {
        let v = t[remap[row * nc + valid[0]] as usize][1];
        t.push([0.5, v]);
    }
    // Vertex mode's ring closes by wrapping to column 0; texture mode's by its duplicate column.
    let closes_by_wrap = colors.is_some();
    let segments = if closes_by_wrap { nc } else { nc - 1 };
    for i in 0..segments {
        let (p, q) = (row * nc + i, row * nc + (i + 1) % nc);
        if grid[p].valid && grid[q].valid {
            let (p, q) = (remap[p], remap[q]);
            indices.extend_from_slice(&if bottom { [centre, q, p] } else { [centre, p, q] });
        }
    }
}
