//! The far layer: what lies behind depth edges, for eyes that look past them.
//!
//! A per-pixel mesh is cut where depth jumps ([`super::CutOptions`]): pixel `p` on the near
//! side (axis distance `d_n`) next to pixel `q` on the far side (`d_f > r·d_n`, `r` the cut's
//! `max_depth_ratio`). An eye moved by `R` from the centre sees a point at axis distance `d`
//! turned by up to `asin(R/d)`, so near and far edges part by
//!
//! `Δ = asin(R/d_n) − asin(R/d_f)` radians
//!
//! and a hole opens between them. The far layer continues the far surface behind the near one
//! over a band of `⌈Δ·columns/2π⌉ + MARGIN` grid pixels from the edge (rows use the rows' own
//! angular spacing), capped at a sixteenth of the width:
//! * horizontally `R = r_eye(φ) + m`, with `r_eye` the ODS viewing-circle radius at the row's
//!   elevation (IPD/2 faded to 0 by the pole merge, [`crate::camera::OdsCamera::radius`]) and
//!   `m` the largest move of the view centre ([`LayerOptions::moves`]);
//! * vertically `R = m` (ODS eyes move only horizontally), starting from the far pixels and
//!   from the horizontal band, so an object's corner is covered too.
//!
//! A band pixel's depth is the far edge pixel's depth, held constant along the band (the far
//! surface continued; nothing is interpolated across the edge). The band stops early at a pixel
//! that is not in front of that surface (`d·r ≥ d_f`: the far side again, past a thin
//! object). Where two edges claim a pixel, the nearer edge wins.
//!
//! Its colour comes from far-side pixels only, by push-pull (Gortler et al. 1996): pixels of
//! the far side are known (weight 1); the band and the whole run of near pixels behind it (up
//! to the cap) are unknown (weight 0), so no colour of a near object narrower than the cap
//! reaches the band, even from the coarsest levels.
//! Pull halves the grid (2×2 weighted means, weights clamped to 1) down to one pixel; push
//! goes back up filling each pixel by `w·own + (1 − w)·bilinear(coarser)`. Columns wrap at
//! every level (the seam is closed); rows clamp. The fill is a smooth membrane over the hole,
//! deterministic and O(pixels).
//!
//! The far layer's triangles are the grid's triangles with at least one band corner, with
//! depths `e = band depth` on the band and `e = d` elsewhere, kept by the same cut test on `e`:
//! they join the band to the far surface across the edge and stop at the near interior. From
//! the centre they lie behind the near layer (`e > r·d` on the band), which the depth test
//! draws over them; where there is no edge there is no far layer.

use super::{CutOptions, Mesh};
use glam::Vec3;
use rayon::prelude::*;

/// The glTF `extras` of the far layer's primitive (written by `export::glb`, read by
/// [`super::load_mesh`]).
pub const GLTF_EXTRAS: &str = r#"{"cylstereo_layer":"far"}"#;

/// Grid pixels added to the parallax width: the half pixel between the near and far edge
/// vertices that no triangle covers even from the centre, plus one for rasterisation.
const MARGIN: f64 = 2.0;
/// Cap on the band, as a fraction of the width (1/16 = 22.5°): an eye offset that moves an edge
/// further is beyond any head motion we render for, and the hole beyond shows the backdrop.
const MAX_BAND_FRACTION: usize = 16;
/// Widening of the unknown zone beside the band: with it each band's width reaches the cap, so
/// the zone is the whole run of near pixels in front of the far surface (up to W/16), and
/// push-pull's coarse levels see no colour of the near object (a 40-pixel pillar's middle
/// columns put 23 % of its colour into the band when the zone was two bands wide).
const GUARD: usize = usize::MAX;

/// How far the far layer must reach; lengths in the depth map's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerOptions {
    /// ODS viewing-circle radius at the horizon (IPD/2).
    pub eye_radius: f64,
    /// Elevations (degrees) over which `eye_radius` fades to 0 towards the poles.
    pub merge_deg: (f64, f64),
    /// Largest distance of any view centre from the capture point (`render --pose`, a 6-DoF
    /// viewer's head), in any direction.
    pub moves: f64,
}

impl LayerOptions {
    /// Eye offset to cover horizontally at elevation `phi` (radians).
    fn horizontal_reach(&self, phi: f64) -> f64 {
        let (from, to) = (self.merge_deg.0.to_radians(), self.merge_deg.1.to_radians());
        let fade = if to > from { ((to - phi.abs()) / (to - from)).clamp(0.0, 1.0) } else { 1.0 };
        self.eye_radius * fade + self.moves
    }
}

/// The mesh grid as the far layer needs it: `nx × ny` vertices (columns wrap), row-major.
pub(crate) struct LayerGrid {
    /// Columns (the seam joins the last to the first).
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Axis distance per vertex, NaN where there is none.
    pub depth: Vec<f32>,
    /// `(sin θ, h, cos θ)` per vertex: the position at unit axis distance.
    pub dirs: Vec<Vec3>,
    /// Linear-RGB colour per vertex.
    pub colors: Vec<[f32; 3]>,
    /// Elevation of each row (radians).
    pub phi: Vec<f64>,
}

/// Background depth per pixel (NaN: none) and its distance from the edge in pixels.
struct Band {
    depth: Vec<f32>,
    dist: Vec<u32>,
}

impl Band {
    fn new(n: usize) -> Self {
        Self { depth: vec![f32::NAN; n], dist: vec![u32::MAX; n] }
    }

    /// Offers `far` at `dist` pixels from its edge to pixel `i`: the nearer edge wins, then the
    /// nearer surface.
    fn offer(&mut self, i: usize, far: f32, dist: u32) {
        if dist < self.dist[i] || (dist == self.dist[i] && far < self.depth[i]) {
            self.depth[i] = far;
            self.dist[i] = dist;
        }
    }
}

/// Band width in pixels for an edge from `near` to `far` seen by eyes `reach` off centre, with
/// `per_rad` pixels per radian, scaled by `widen` and capped at `max`.
fn band_width(near: f32, far: f32, reach: f64, per_rad: f64, widen: usize, max: usize) -> usize {
    let turn = |d: f32| (reach / f64::from(d)).min(1.0).asin();
    let w = ((turn(near) - turn(far)).max(0.0) * per_rad + MARGIN).ceil() as usize;
    w.saturating_mul(widen).min(max)
}

/// Walks from `start` along `step` (pixel index of the `k`-th pixel) over near pixels, offering
/// `far` to each of the first `width`; stops at a pixel without depth or not in front of `far`.
fn extend(depth: &[f32], ratio: f32, far: f32, width: usize, step: impl Fn(usize) -> usize, band: &mut Band) {
    for k in 0..width {
        let i = step(k);
        let d = depth[i];
        if !d.is_finite() || d * ratio >= far {
            return;
        }
        band.offer(i, far, k as u32);
    }
}

/// The band of `grid` (see the module docs), each width scaled by `widen`.
fn find_band(grid: &LayerGrid, opts: &LayerOptions, ratio: f32, widen: usize) -> Band {
    let (nx, ny) = (grid.nx, grid.ny);
    let d = &grid.depth;
    let max = (nx / MAX_BAND_FRACTION).max(1);
    let per_rad_x = nx as f64 / std::f64::consts::TAU;
    let mut band = Band::new(nx * ny);
    // Horizontal: row by row, each row its own slice.
    let rows: Vec<Band> = (0..ny)
        .into_par_iter()
        .map(|y| {
            let row = &d[y * nx..(y + 1) * nx];
            let reach = opts.horizontal_reach(grid.phi[y]);
            let mut b = Band::new(nx);
            if reach <= 0.0 || nx < 2 {
                return b;
            }
            for x in 0..nx {
                let x1 = (x + 1) % nx;
                let (a, c) = (row[x], row[x1]);
                if !(a.is_finite() && c.is_finite()) {
                    continue;
                }
                if c > ratio * a {
                    let w = band_width(a, c, reach, per_rad_x, widen, max);
                    extend(row, ratio, c, w, |k| (x + nx - k % nx) % nx, &mut b);
                } else if a > ratio * c {
                    let w = band_width(c, a, reach, per_rad_x, widen, max);
                    extend(row, ratio, a, w, |k| (x1 + k) % nx, &mut b);
                }
            }
            b
        })
        .collect();
    for (y, r) in rows.into_iter().enumerate() {
        band.depth[y * nx..(y + 1) * nx].copy_from_slice(&r.depth);
        band.dist[y * nx..(y + 1) * nx].copy_from_slice(&r.dist);
    }
    if opts.moves <= 0.0 || ny < 2 {
        return band;
    }
    // Vertical: from far pixels and from the horizontal band into near pixels, column by column.
    let source = |i: usize| if band.depth[i].is_finite() { band.depth[i] } else { d[i] };
    let sources: Vec<f32> = (0..nx * ny).map(source).collect();
    let mut vertical = Band::new(nx * ny);
    let col = |x: usize| move |y: usize| y * nx + x;
    for x in 0..nx {
        let at = col(x);
        for y in 0..ny - 1 {
            let (p, q) = (at(y), at(y + 1));
            let spacing = (grid.phi[y + 1] - grid.phi[y]).abs().max(1e-9);
            let (sp, sq) = (sources[p], sources[q]);
            if d[q].is_finite() && sp.is_finite() && sp > ratio * d[q] {
                let w = band_width(d[q], sp, opts.moves, 1.0 / spacing, widen, max);
                extend(d, ratio, sp, w.min(ny - 1 - y), |k| at(y + 1 + k), &mut vertical);
            }
            if d[p].is_finite() && sq.is_finite() && sq > ratio * d[p] {
                let w = band_width(d[p], sq, opts.moves, 1.0 / spacing, widen, max);
                extend(d, ratio, sq, w.min(y + 1), |k| at(y - k), &mut vertical);
            }
        }
    }
    for i in 0..nx * ny {
        if vertical.depth[i].is_finite() && !band.depth[i].is_finite() {
            band.depth[i] = vertical.depth[i];
            band.dist[i] = vertical.dist[i];
        }
    }
    band
}

/// One level of the push-pull pyramid: colour and weight in `[0, 1]` per pixel.
struct Level {
    w: usize,
    h: usize,
    color: Vec<[f32; 3]>,
    weight: Vec<f32>,
}

impl Level {
    /// Bilinear colour at continuous pixel `(x, y)` (centres at integers), columns wrapping.
    fn sample(&self, x: f64, y: f64) -> [f32; 3] {
        let (x0, y0) = (x.floor(), y.floor().clamp(0.0, (self.h - 1) as f64));
        let (fx, fy) = ((x - x0) as f32, (y - y0).clamp(0.0, 1.0) as f32);
        let xi = |k: f64| (k as i64).rem_euclid(self.w as i64) as usize;
        let (xa, xb) = (xi(x0), xi(x0 + 1.0));
        let (ya, yb) = (y0 as usize, (y0 as usize + 1).min(self.h - 1));
        let px = |x: usize, y: usize| self.color[y * self.w + x];
        let mut out = [0.0; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let top = px(xa, ya)[c] * (1.0 - fx) + px(xb, ya)[c] * fx;
            let bottom = px(xa, yb)[c] * (1.0 - fx) + px(xb, yb)[c] * fx;
            *o = top * (1.0 - fy) + bottom * fy;
        }
        out
    }

    /// The next coarser level: `⌈w/2⌉ × ⌈h/2⌉`, each pixel the weighted mean of its 2×2
    /// children (columns wrap, rows past the end are left out), weight the clamped sum.
    fn pull(&self) -> Level {
        let (w, h) = (self.w.div_ceil(2), self.h.div_ceil(2));
        let (color, weight): (Vec<[f32; 3]>, Vec<f32>) = (0..w * h)
            .into_par_iter()
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let (mut sum, mut total) = ([0.0f32; 3], 0.0f32);
                for cy in [2 * y, 2 * y + 1].into_iter().filter(|&r| r < self.h) {
                    for cx in [2 * x, (2 * x + 1) % self.w] {
                        let k = cy * self.w + cx;
                        let a = self.weight[k];
                        for (s, v) in sum.iter_mut().zip(self.color[k]) {
                            *s += a * v;
                        }
                        total += a;
                    }
                }
                if total > 0.0 { (sum.map(|s| s / total), total.min(1.0)) } else { ([0.0; 3], 0.0) }
            })
            .unzip();
        Level { w, h, color, weight }
    }

    /// Fills this level from `coarse` (its [`Level::pull`]): `w·own + (1 − w)·coarse`.
    fn push(&mut self, coarse: &Level) {
        let w = self.w;
        self.color.par_iter_mut().zip(&self.weight).enumerate().for_each(|(i, (c, &a))| {
            if a >= 1.0 {
                return;
            }
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let s = coarse.sample((x + 0.5) / 2.0 - 0.5, (y + 0.5) / 2.0 - 0.5);
            for (v, coarse) in c.iter_mut().zip(s) {
                *v = a * *v + (1.0 - a) * coarse;
            }
        });
    }
}

/// Push-pull fill of the pixels where `known` is false from those where it is true (see the
/// module docs); `colors` unchanged when nothing is known.
fn push_pull(nx: usize, ny: usize, colors: &[[f32; 3]], known: &[bool]) -> Vec<[f32; 3]> {
    let base = Level {
        w: nx,
        h: ny,
        color: colors.iter().zip(known).map(|(&c, &k)| if k { c } else { [0.0; 3] }).collect(),
        weight: known.iter().map(|&k| if k { 1.0 } else { 0.0 }).collect(),
    };
    if !known.contains(&true) {
        return colors.to_vec();
    }
    let mut levels = vec![base];
    while levels.last().is_some_and(|l| l.w > 1 || l.h > 1) {
        let next = levels.last().expect("non-empty").pull();
        levels.push(next);
    }
    for i in (0..levels.len() - 1).rev() {
        let (fine, coarse) = levels.split_at_mut(i + 1);
        fine[i].push(&coarse[0]);
    }
    levels.swap_remove(0).color
}

/// The far layer of `grid` (vertex-coloured, see the module docs), or `None` where no depth
/// edge needs one (no edges, no eye offset, or cutting without a depth-ratio test).
pub(crate) fn far_layer(grid: &LayerGrid, opts: &LayerOptions, cut: &CutOptions) -> Option<Mesh> {
    let ratio = cut.max_depth_ratio?;
    let (nx, ny) = (grid.nx, grid.ny);
    if nx < 2 || ny < 2 {
        return None;
    }
    let band = find_band(grid, opts, ratio, 1);
    if !band.depth.iter().any(|d| d.is_finite()) {
        return None;
    }
    let guard = find_band(grid, opts, ratio, GUARD);
    let known: Vec<bool> = (0..nx * ny)
        .map(|i| grid.depth[i].is_finite() && !band.depth[i].is_finite() && !guard.depth[i].is_finite())
        .collect();
    let filled = push_pull(nx, ny, &grid.colors, &known);

    let in_band = |i: usize| band.depth[i].is_finite();
    let e = |i: usize| if in_band(i) { band.depth[i] } else { grid.depth[i] };
    let pos = |i: usize| grid.dirs[i] * e(i);
    let triangles: Vec<[usize; 3]> = (0..ny - 1)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..nx).flat_map(move |x| {
                let (a, b) = (y * nx + x, y * nx + (x + 1) % nx);
                let (c, d) = (a + nx, b + nx);
                // Wound like the near layer's (see `Mesh`).
                [[a, c, b], [b, c, d]].into_iter().filter(move |t| {
                    let ds = t.map(e);
                    t.iter().any(|&i| in_band(i))
                        && ds.iter().all(|v| v.is_finite())
                        && cut.keep(pos(t[0]), pos(t[1]), pos(t[2]), ds)
                })
            })
        })
        .collect();
    if triangles.is_empty() {
        return None;
    }
    let mut remap = vec![u32::MAX; nx * ny];
    let mut mesh = Mesh { colors: Some(Vec::new()), ..Default::default() };
    let colors = mesh.colors.as_mut().expect("set above");
    for t in &triangles {
        for &i in t {
            if remap[i] == u32::MAX {
                remap[i] = mesh.positions.len() as u32;
                mesh.positions.push(pos(i).to_array());
                colors.push(if in_band(i) { filled[i] } else { grid.colors[i] });
            }
            mesh.indices.push(remap[i]);
        }
    }
    Some(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `nx × ny` cylinder grid of square pixels about the horizon: a wall at `far` with a
    /// pillar at `near` over columns `pillar`, wall red, pillar green.
    fn pillar_grid(nx: usize, ny: usize, pillar: std::ops::Range<usize>, near: f32, far: f32) -> LayerGrid {
        let n = nx * ny;
        let on = |i: usize| pillar.contains(&(i % nx));
        let dirs = (0..n)
            .map(|i| {
                let step = std::f32::consts::TAU / nx as f32;
                let (theta, h) = ((i % nx) as f32 * step, (i / nx) as f32 * step);
                Vec3::new(theta.sin(), h, theta.cos())
            })
            .collect();
        LayerGrid {
            nx,
            ny,
            depth: (0..n).map(|i| if on(i) { near } else { far }).collect(),
            dirs,
            colors: (0..n).map(|i| if on(i) { [0.0, 1.0, 0.0] } else { [1.0, 0.0, 0.0] }).collect(),
            phi: (0..ny).map(|y| (y as f64 * std::f64::consts::TAU / nx as f64).atan()).collect(),
        }
    }

    const ODS: LayerOptions = LayerOptions { eye_radius: 0.032, merge_deg: (60.0, 75.0), moves: 0.0 };

    #[test]
    fn band_width_follows_the_parallax() {
        // 0.3 m from 1 m to infinity at 1024 columns: asin(0.3)·1024/2π = 49.6 → 50 + 2.
        assert_eq!(band_width(1.0, f32::INFINITY, 0.3, 1024.0 / std::f64::consts::TAU, 1, 1000), 52);
        // Same depths on both sides: only the margin; capped at `max`.
        assert_eq!(band_width(2.0, 2.0, 0.3, 100.0, 1, 1000), 2);
        assert_eq!(band_width(0.1, 10.0, 0.3, 1000.0, 2, 64), 64);
    }

    #[test]
    fn a_pillar_gets_a_wall_coloured_band_behind_it_on_both_sides() {
        let grid = pillar_grid(512, 4, 100..140, 0.5, 3.0);
        let far = far_layer(&grid, &ODS, &CutOptions::default()).unwrap();
        // Band: asin(0.032/0.5) − asin(0.032/3) = 0.0534 rad = 4.4 columns → 5 + 2 = 7 on each side.
        let mut band_cols: Vec<usize> = (0..grid.nx)
            .filter(|&x| {
                far.positions.iter().any(|p| {
                    let t = (p[0].atan2(p[2]) / std::f32::consts::TAU * 512.0).rem_euclid(512.0).round() as usize;
                    t == x && (p[0].hypot(p[2]) - 3.0).abs() < 1e-4 && (100..140).contains(&x)
                })
            })
            .collect();
        band_cols.sort();
        assert_eq!(band_cols, [100, 101, 102, 103, 104, 105, 106, 133, 134, 135, 136, 137, 138, 139]);
        // Every far vertex is at the wall's distance and wall-coloured: the whole pillar is
        // unknown to push-pull, so no green reaches the band, not even from its middle columns.
        for (p, c) in far.positions.iter().zip(far.colors.as_ref().unwrap()) {
            assert!((p[0].hypot(p[2]) - 3.0).abs() < 1e-4, "{p:?}");
            assert!((c[0] - 1.0).abs() < 1e-5 && c[1].abs() < 1e-5 && c[2].abs() < 1e-5, "{c:?}");
        }
    }

    #[test]
    fn the_band_wraps_at_the_seam_and_nothing_without_edges() {
        let grid = pillar_grid(256, 3, 0..10, 0.5, 3.0);
        let far = far_layer(&grid, &ODS, &CutOptions::default()).unwrap();
        // The edge between column 255 (wall) and 0 (pillar) is found: band from column 0 on.
        let near_seam = far.positions.iter().any(|p| p[0].abs() < 1e-3 && p[2] > 2.9);
        assert!(near_seam);
        let flat = pillar_grid(256, 3, 0..0, 0.5, 3.0);
        assert!(far_layer(&flat, &ODS, &CutOptions::default()).is_none());
        assert!(far_layer(&grid, &ODS, &CutOptions::NONE).is_none());
        let still = LayerOptions { eye_radius: 0.0, moves: 0.0, ..ODS };
        assert!(far_layer(&grid, &still, &CutOptions::default()).is_none());
    }

    #[test]
    fn push_pull_fills_from_the_known_pixels_only() {
        let (nx, ny) = (16, 8);
        let colors: Vec<[f32; 3]> = (0..nx * ny).map(|i| if i % nx < 8 { [1.0; 3] } else { [0.0; 3] }).collect();
        // Only the left half is known: the right half fills white, the left stays.
        let known: Vec<bool> = (0..nx * ny).map(|i| i % nx < 8).collect();
        let out = push_pull(nx, ny, &colors, &known);
        assert!(out.iter().all(|c| (c[0] - 1.0).abs() < 1e-6), "{out:?}");
    }
}
