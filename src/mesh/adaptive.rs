//! Adaptive triangulation of a textured grid mesh: large triangles where the surface is flat,
//! the per-pixel triangles where it is not. On lavapipe the eyes' render is bound by triangles,
//! and a photo's depth is smooth at the network's scale, so most of a grid's triangles add
//! nothing.
//!
//! The grid's cells (the quads between 2×2 neighbouring vertices) are covered by a quadtree of
//! square blocks of `s × s` cells, `s` a power of two up to [`Simplify::max_cell`]. A block is a
//! leaf when `s = 1`, or when it is *flat*: every fine triangle in it is valid and kept by the
//! cut, and every vertex `p` in it is close to the bilinear patch of the block's corners,
//!
//! ```text
//! p̂(u, v) = (1−u)(1−v)·p₀₀ + u(1−v)·p₁₀ + (1−u)v·p₀₁ + uv·p₁₁,   e = p̂ − p,
//! |e·p̂₀| ≤ radial·|p|,   |e − (e·p̂₀)·p̂₀| ≤ tangential·|p|     (p̂₀ = p/|p|),
//! ```
//!
//! and the same holds for the block's centre vertex moved by a quarter of the patch's twist
//! `p₀₀ + p₁₁ − p₁₀ − p₀₁` (how far either diagonal split strays from the patch).
//!
//! No T-junctions: every vertex that is a corner of some leaf is *used*, and a flat leaf is
//! triangulated as the fan from its centre vertex over all used vertices on its boundary (two
//! triangles when only its corners are used), so neighbouring leaves of different sizes share
//! every edge vertex. The duplicated seam column (texture mode) shares its used vertices with
//! column 0. `s = 1` leaves keep the per-pixel triangles exactly as the uniform mesh (the cut
//! applied to each).

use super::CutOptions;
use glam::Vec3;
use rayon::prelude::*;

/// Options of the adaptive triangulation. The defaults keep the eyes within 66–72 dB PSNR of
/// the uniform mesh's on the 2048×1024 samples while drawing 2.7–5.6× fewer triangles
/// (`docs/scale.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Simplify {
    /// Largest deviation of a grid vertex from its block's bilinear patch across the line of
    /// sight, relative to its distance (≈ radians seen from the centre: how far the texture
    /// shifts). The default 5·10⁻⁴ is 0.16 pixels of a 2048-wide panorama.
    pub tangential: f32,
    /// Largest deviation along the line of sight, relative to the distance: the eyes' parallax
    /// changes by `radial · b/d` radians (`b` = half the IPD, `d` the distance). The default
    /// 10⁻² is 0.2 pixels of a 2048-wide eye at 0.5 m, less farther away.
    pub radial: f32,
    /// Largest block, in cells per side (a power of two). The default 16 is 5.6° of a
    /// 1024-wide grid, where the rasteriser's straight edges in the eyes' equirectangular image
    /// still follow the projected surface.
    pub max_cell: u32,
}

impl Default for Simplify {
    fn default() -> Self {
        Self { tangential: 5e-4, radial: 1e-2, max_cell: 16 }
    }
}

/// A vertex of the mesh's grid: position (camera frame), axis distance and whether it has
/// depth (`p` and `d` are meaningless when it does not).
#[derive(Debug, Clone, Copy)]
pub(super) struct GridVertex {
    /// Position.
    pub p: Vec3,
    /// Distance from the vertical axis.
    pub d: f32,
    /// Whether the vertex has depth.
    pub valid: bool,
}

/// The grid the triangulation covers: `nc × ny` vertices row-major (the last column the seam's
/// copy of column 0 when `seam`), borrowed from the mesh build.
pub(super) struct Lattice<'a> {
    /// Vertex columns.
    pub nc: usize,
    /// Vertex rows.
    pub ny: usize,
    /// The `nc × ny` vertices.
    pub vertices: &'a [GridVertex],
    /// Vertex index in the compacted vertex buffer (`u32::MAX` for invalid vertices).
    pub remap: &'a [u32],
    /// Column `nc − 1` is column 0's copy.
    pub seam: bool,
}

/// A leaf block: its top-left cell and side in cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Leaf {
    x: usize,
    y: usize,
    s: usize,
}

/// Triangle indices of the adaptive triangulation of `grid` (wound as the uniform mesh's:
/// counter-clockwise seen from the origin).
pub(super) fn adaptive_indices(grid: &Lattice<'_>, cut: &CutOptions, opts: &Simplify) -> Vec<u32> {
    let (nx, ny) = (grid.nc - 1, grid.ny - 1);
    if nx == 0 || ny == 0 {
        return Vec::new();
    }
    let at = |x: usize, y: usize| y * grid.nc + x;
    let fine = |x: usize, y: usize| -> [Option<[u32; 3]>; 2] {
        let (a, b, c, d) = (at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1));
        let tri = |t: [usize; 3]| {
            let [p, q, r] = t.map(|k| grid.vertices[k]);
            (p.valid && q.valid && r.valid && cut.keep(p.p, q.p, r.p, [p.d, q.d, r.d]))
                .then(|| t.map(|k| grid.remap[k]))
        };
        [tri([a, c, b]), tri([b, c, d])]
    };
    // Summed-area table of cells whose two fine triangles are both kept.
    let full: Vec<bool> = (0..ny * nx)
        .into_par_iter()
        .map(|k| {
            let [t, u] = fine(k % nx, k / nx);
            t.is_some() && u.is_some()
        })
        .collect();
    let mut sat = vec![0u32; (nx + 1) * (ny + 1)];
    for y in 0..ny {
        let mut row = 0;
        for x in 0..nx {
            row += u32::from(full[y * nx + x]);
            sat[(y + 1) * (nx + 1) + x + 1] = sat[y * (nx + 1) + x + 1] + row;
        }
    }
    let all_full = |x: usize, y: usize, s: usize| {
        let q = |x: usize, y: usize| sat[y * (nx + 1) + x];
        (q(x + s, y + s) + q(x, y) - q(x + s, y) - q(x, y + s)) as usize == s * s
    };
    // Whether `q̂` stays within the tolerances of `q`, seen from the origin.
    let close = |q: Vec3, q_hat: Vec3| {
        let r = q.length();
        let dir = q / r;
        let e = q_hat - q;
        let along = e.dot(dir);
        along.abs() <= opts.radial * r && (e - along * dir).length() <= opts.tangential * r
    };
    let flat = |x0: usize, y0: usize, s: usize| {
        if !all_full(x0, y0, s) {
            return false;
        }
        let p = |x: usize, y: usize| grid.vertices[at(x, y)].p;
        let (p00, p10, p01, p11) = (p(x0, y0), p(x0 + s, y0), p(x0, y0 + s), p(x0 + s, y0 + s));
        // The split along a diagonal leaves the patch by at most a quarter of its twist.
        let centre = p(x0 + s / 2, y0 + s / 2);
        if !close(centre, centre + 0.25 * (p00 + p11 - p10 - p01)) {
            return false;
        }
        let inv = 1.0 / s as f32;
        (0..=s).all(|j| {
            let v = j as f32 * inv;
            let (l, r) = (p00.lerp(p01, v), p10.lerp(p11, v));
            (0..=s).all(|i| close(p(x0 + i, y0 + j), l.lerp(r, i as f32 * inv)))
        })
    };
    let max = opts.max_cell.max(1).next_power_of_two() as usize;
    let blocks: Vec<(usize, usize)> =
        (0..ny.div_ceil(max)).flat_map(|by| (0..nx.div_ceil(max)).map(move |bx| (bx * max, by * max))).collect();
    let leaves: Vec<Leaf> = blocks
        .par_iter()
        .flat_map_iter(|&(x, y)| {
            let mut out = Vec::new();
            split(x, y, max, nx, ny, &flat, &mut out);
            out
        })
        .collect();

    // Every corner of a leaf is used; the seam's copy column shares column 0's.
    let mut used = vec![false; grid.nc * grid.ny];
    for l in &leaves {
        for (x, y) in [(l.x, l.y), (l.x + l.s, l.y), (l.x, l.y + l.s), (l.x + l.s, l.y + l.s)] {
            used[at(x, y)] = true;
        }
    }
    if grid.seam {
        for y in 0..grid.ny {
            let either = used[at(0, y)] || used[at(nx, y)];
            used[at(0, y)] = either;
            used[at(nx, y)] = either;
        }
    }

    leaves
        .par_iter()
        .flat_map_iter(|l| {
            let mut out: Vec<u32> = Vec::new();
            if l.s == 1 {
                out.extend(fine(l.x, l.y).into_iter().flatten().flatten());
                return out;
            }
            let (x0, y0, x1, y1) = (l.x, l.y, l.x + l.s, l.y + l.s);
            // The boundary, in the uniform mesh's winding: down the left edge, along the
            // bottom, up the right edge, back along the top.
            let ring: Vec<usize> = (y0..y1)
                .map(|y| at(x0, y))
                .chain((x0..x1).map(|x| at(x, y1)))
                .chain((y0 + 1..=y1).rev().map(|y| at(x1, y)))
                .chain((x0 + 1..=x1).rev().map(|x| at(x, y0)))
                .filter(|&k| used[k])
                .collect();
            let id = |k: usize| grid.remap[k];
            if ring.len() == 4 {
                let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
                out.extend([a, c, b, b, c, d].map(id));
            } else {
                let centre = id(at(x0 + l.s / 2, y0 + l.s / 2));
                for (k, &v) in ring.iter().enumerate() {
                    out.extend([centre, id(v), id(ring[(k + 1) % ring.len()])]);
                }
            }
            out
        })
        .collect()
}

/// Appends the leaves of block `(x, y, s)` (clipped to the `nx × ny` cells) to `out`.
fn split(
    x: usize,
    y: usize,
    s: usize,
    nx: usize,
    ny: usize,
    flat: &(impl Fn(usize, usize, usize) -> bool + Sync),
    out: &mut Vec<Leaf>,
) {
    if x >= nx || y >= ny {
        return;
    }
    if s == 1 || (x + s <= nx && y + s <= ny && flat(x, y, s)) {
        out.push(Leaf { x, y, s });
        return;
    }
    let h = s / 2;
    for (dx, dy) in [(0, 0), (h, 0), (0, h), (h, h)] {
        split(x + dx, y + dy, h, nx, ny, flat, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// A `nx`-column, `ny`-row cylinder grid (plus the seam's copy column) of `h ∈ [−1, 1]`
    /// whose vertex in direction `v = (sin θ, h, cos θ)` sits at `depth(v)·v`.
    struct TestGrid {
        nc: usize,
        ny: usize,
        vertices: Vec<GridVertex>,
        remap: Vec<u32>,
    }

    impl TestGrid {
        fn new(nx: usize, ny: usize, depth: impl Fn(Vec3, usize) -> f32) -> Self {
            let nc = nx + 1;
            let mut vertices = Vec::new();
            for y in 0..ny {
                for i in 0..nc {
                    let x = i % nx;
                    let theta = std::f32::consts::TAU * (x as f32 + 0.5) / nx as f32 - std::f32::consts::PI;
                    let h = 2.0 * (y as f32 + 0.5) / ny as f32 - 1.0;
                    let v = Vec3::new(theta.sin(), h, theta.cos());
                    let d = depth(v, x);
                    vertices.push(GridVertex { p: v * d, d, valid: true });
                }
            }
            let remap = (0..vertices.len() as u32).collect();
            Self { nc, ny, vertices, remap }
        }

        fn lattice(&self) -> Lattice<'_> {
            Lattice { nc: self.nc, ny: self.ny, vertices: &self.vertices, remap: &self.remap, seam: true }
        }
    }

    /// Distance from the axis to a box room of half-sizes `(3, 1.5, 4)` along `v`.
    fn room(v: Vec3) -> f32 {
        (3.0 / v.x.abs()).min(1.5 / v.y.abs()).min(4.0 / v.z.abs())
    }

    /// Signed area of each triangle in grid coordinates `(x, y)` (x right, y down).
    fn grid_areas(idx: &[u32], nc: usize) -> Vec<f64> {
        let xy = |k: u32| ((k as usize % nc) as f64, (k as usize / nc) as f64);
        idx.chunks_exact(3)
            .map(|t| {
                let (a, b, c) = (xy(t[0]), xy(t[1]), xy(t[2]));
                0.5 * ((b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0))
            })
            .collect()
    }

    #[test]
    fn a_box_room_is_covered_once_without_cracks_by_far_fewer_triangles() {
        // The grid of a 2048×1024 photo's mesh: 1024 columns (0.35°), rows of similar angle.
        let (nx, ny) = (1024, 257);
        let g = TestGrid::new(nx, ny, |v, _| room(v));
        let idx = adaptive_indices(&g.lattice(), &CutOptions::NONE, &Simplify::default());
        let uniform = 2 * nx * (ny - 1);
        let tris = idx.len() / 3;
        assert!(tris * 4 < uniform, "{tris} of {uniform}");
        // Every triangle has the uniform mesh's winding and together they tile the grid once.
        let areas = grid_areas(&idx, g.nc);
        assert!(areas.iter().all(|&a| a < 0.0), "winding");
        let total: f64 = areas.iter().sum();
        assert!((total + (nx * (ny - 1)) as f64).abs() < 1e-6, "{total}");
        // Watertight: every edge away from the top and bottom rows has two triangles, the seam
        // included (the copy column is column 0).
        let key = |k: u32| ((k as usize % g.nc) % nx, k as usize / g.nc);
        type Vertex = (usize, usize);
        let mut edges: HashMap<(Vertex, Vertex), i32> = HashMap::new();
        for t in idx.chunks_exact(3) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let (ka, kb) = (key(a), key(b));
                *edges.entry(if ka < kb { (ka, kb) } else { (kb, ka) }).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            let border = a.1 == b.1 && (a.1 == 0 || a.1 == ny - 1);
            assert_eq!(n, if border { 1 } else { 2 }, "edge {a:?}–{b:?}");
        }
    }

    #[test]
    fn the_winding_faces_the_origin() {
        let g = TestGrid::new(64, 16, |v, _| room(v));
        let idx = adaptive_indices(&g.lattice(), &CutOptions::NONE, &Simplify::default());
        for t in idx.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|k| g.vertices[k as usize].p);
            assert!((b - a).cross(c - a).dot(a + b + c) < 0.0);
        }
    }

    #[test]
    fn depth_edges_stay_cut_and_their_cells_stay_fine() {
        // A near pillar (1 m) in front of the room over 8 of 128 columns.
        let g = TestGrid::new(128, 32, |v, x| if (60..68).contains(&x) { 1.0 } else { room(v) });
        let cut = CutOptions::default();
        let idx = adaptive_indices(&g.lattice(), &cut, &Simplify::default());
        for t in idx.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|k| g.vertices[k as usize]);
            assert!(cut.keep(a.p, b.p, c.p, [a.d, b.d, c.d]), "a triangle spans the edge");
        }
        // The cells across each silhouette are dropped as in the uniform mesh: the kept area is
        // the grid less one column of cells on each side.
        let total: f64 = grid_areas(&idx, g.nc).iter().sum();
        assert!((total + (126 * 31) as f64).abs() < 1e-6, "{total}");
    }

    #[test]
    fn a_curved_surface_within_the_tolerance_is_merged_and_beyond_it_is_not() {
        // A cylinder of radius 2 about the axis: flat along h, curved along θ.
        let g = TestGrid::new(512, 17, |_, _| 2.0);
        let count = |s: Simplify| adaptive_indices(&g.lattice(), &CutOptions::NONE, &s).len() / 3;
        // The sag of a chord over k columns of 2π/512, 1 − cos(kπ/1024) relative, is radial:
        // 4.7·10⁻⁶ over 2 columns, 4.8·10⁻³ over 16.
        let strict = Simplify { radial: 4e-6, ..Simplify::default() };
        assert_eq!(count(strict), 2 * 512 * 16, "no block may merge");
        // The defaults merge blocks of 4×4 cells at least (their sag seen from the centre at
        // up to ±45° also tilts the line of sight by 0.7× its size, which `tangential` bounds).
        let merged = count(Simplify::default());
        assert!(merged <= 2 * 512 * 16 / 16, "{merged}");
    }

    #[test]
    fn odd_sizes_and_missing_depth_are_covered_exactly() {
        // 37×5 cells (no power of two), with one vertex without depth.
        let mut g = TestGrid::new(37, 6, |v, _| room(v));
        let hole = 3 * g.nc + 20;
        g.vertices[hole].valid = false;
        let idx = adaptive_indices(&g.lattice(), &CutOptions::NONE, &Simplify::default());
        assert!(idx.iter().all(|&k| k as usize != hole));
        // The six triangles round the hole are gone, as in the uniform mesh: three cells' area.
        let total: f64 = grid_areas(&idx, g.nc).iter().sum();
        assert!((total + (37 * 5 - 3) as f64).abs() < 1e-6, "{total}");
        assert!(
            adaptive_indices(&TestGrid::new(1, 1, |_, _| 1.0).lattice(), &CutOptions::NONE, &Simplify::default())
                .is_empty()
        );
        let one = adaptive_indices(&TestGrid::new(1, 2, |_, _| 1.0).lattice(), &CutOptions::NONE, &Simplify::default());
        assert_eq!(one.len(), 6);
    }
}
