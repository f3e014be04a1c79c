//! The acceleration structure: a uniform grid of square cells over the ground plane (X, Z).
//!
//! Towns are flat and wide, so a 2D grid suits them: each cell lists the primitives whose
//! footprint overlaps it, and a ray walks the cells it crosses in order (Amanatides & Woo's
//! 3D-DDA restricted to X and Z), stopping at the first cell that holds a hit closer than the
//! cell's exit. Static and moving objects use two lists over the same [`GridLayout`], so one walk
//! serves both.

use super::primitive::{Footprint, Ray};

/// Cell geometry: `nx × nz` square cells of side `cell` from `(x0, z0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridLayout {
    /// West edge (m).
    pub x0: f64,
    /// South edge (m).
    pub z0: f64,
    /// Cell side (m).
    pub cell: f64,
    /// Cells along X.
    pub nx: usize,
    /// Cells along Z.
    pub nz: usize,
}

/// Primitive indices per cell, in compressed rows: cell `c` holds
/// `items[starts[c]..starts[c + 1]]`.
#[derive(Debug, Clone, Default)]
pub struct CellLists {
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl GridLayout {
    /// A layout covering `bounds` with cells of side `cell`.
    pub fn covering(bounds: Footprint, cell: f64) -> Self {
        let nx = (((bounds[2] - bounds[0]) / cell).ceil() as usize).max(1);
        let nz = (((bounds[3] - bounds[1]) / cell).ceil() as usize).max(1);
        Self { x0: bounds[0], z0: bounds[1], cell, nx, nz }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.nz
    }

    /// True for a layout without cells (never produced by [`GridLayout::covering`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn cell_range(&self, lo: f64, hi: f64, origin: f64, n: usize) -> (usize, usize) {
        let a = ((lo - origin) / self.cell).floor().max(0.0) as usize;
        let b = ((hi - origin) / self.cell).floor().max(0.0) as usize;
        (a.min(n - 1), b.min(n - 1))
    }

    /// The cells a footprint overlaps, row by row; a footprint beyond the grid's edge counts
    /// in the edge cells (as [`CellLists::build`] lists it).
    pub fn cells(&self, f: Footprint) -> impl Iterator<Item = usize> + use<> {
        let (ax, bx) = self.cell_range(f[0], f[2], self.x0, self.nx);
        let (az, bz) = self.cell_range(f[1], f[3], self.z0, self.nz);
        let nx = self.nx;
        (az..=bz).flat_map(move |iz| (ax..=bx).map(move |ix| iz * nx + ix))
    }

    /// Visits the cells `ray` crosses for `t ∈ [t_start, t_end]`, nearest first, as
    /// `visit(cell, t_exit)`; stops when `visit` returns true. Parts of the ray outside the grid
    /// are skipped.
    pub fn walk(&self, ray: &Ray, t_start: f64, t_end: f64, mut visit: impl FnMut(usize, f64) -> bool) {
        let x1 = self.x0 + self.cell * self.nx as f64;
        let z1 = self.z0 + self.cell * self.nz as f64;
        let (mut t0, mut t1) = (t_start, t_end);
        for (o, inv, lo, hi) in [(ray.origin.x, ray.inv_dir.x, self.x0, x1), (ray.origin.z, ray.inv_dir.z, self.z0, z1)]
        {
            if inv.is_infinite() {
                if o < lo || o > hi {
                    return;
                }
                continue;
            }
            let (a, b) = ((lo - o) * inv, (hi - o) * inv);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        if t0 > t1 {
            return;
        }
        let p = ray.at(t0);
        let mut ix = (((p.x - self.x0) / self.cell).floor().max(0.0) as usize).min(self.nx - 1);
        let mut iz = (((p.z - self.z0) / self.cell).floor().max(0.0) as usize).min(self.nz - 1);
        let axis = |d: f64, inv: f64, o: f64, i: usize, origin: f64| -> (f64, f64, isize) {
            if d > 0.0 {
                ((origin + (i + 1) as f64 * self.cell - o) * inv, self.cell * inv, 1)
            } else if d < 0.0 {
                ((origin + i as f64 * self.cell - o) * inv, -self.cell * inv, -1)
            } else {
                (f64::INFINITY, f64::INFINITY, 0)
            }
        };
        let (mut tx, dtx, sx) = axis(ray.dir.x, ray.inv_dir.x, ray.origin.x, ix, self.x0);
        let (mut tz, dtz, sz) = axis(ray.dir.z, ray.inv_dir.z, ray.origin.z, iz, self.z0);
        loop {
            let t_exit = tx.min(tz).min(t1);
            if visit(iz * self.nx + ix, t_exit) || t_exit >= t1 {
                return;
            }
            if tx < tz {
                let next = ix as isize + sx;
                if next < 0 || next >= self.nx as isize {
                    return;
                }
                ix = next as usize;
                tx += dtx;
            } else {
                let next = iz as isize + sz;
                if next < 0 || next >= self.nz as isize {
                    return;
                }
                iz = next as usize;
                tz += dtz;
            }
        }
    }
}

impl CellLists {
    /// Lists for `layout` from `(index, footprint)` pairs; each index goes into every cell its
    /// footprint overlaps.
    pub fn build(layout: &GridLayout, footprints: impl Iterator<Item = (u32, Footprint)> + Clone) -> Self {
        let mut counts = vec![0u32; layout.len() + 1];
        for (_, f) in footprints.clone() {
            for c in layout.cells(f) {
                counts[c + 1] += 1;
            }
        }
        for c in 0..layout.len() {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; counts[layout.len()] as usize];
        for (i, f) in footprints {
            for c in layout.cells(f) {
                items[fill[c] as usize] = i;
                fill[c] += 1;
            }
        }
        Self { starts: counts, items }
    }

    /// The indices listed in `cell`.
    pub fn cell(&self, cell: usize) -> &[u32] {
        if self.starts.is_empty() {
            return &[];
        }
        &self.items[self.starts[cell] as usize..self.starts[cell + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn walk_visits_cells_in_order_and_clips() {
        let g = GridLayout::covering([0.0, 0.0, 4.0, 2.0], 1.0);
        assert_eq!((g.nx, g.nz), (4, 2));
        let ray = Ray::new(DVec3::new(-1.0, 0.0, 0.5), DVec3::new(1.0, 0.0, 0.0));
        let mut seen = Vec::new();
        g.walk(&ray, 0.0, 100.0, |c, _| {
            seen.push(c);
            false
        });
        assert_eq!(seen, vec![0, 1, 2, 3]);
        let diag = Ray::new(DVec3::new(0.5, -3.0, 0.5), DVec3::new(1.0, 0.0, 1.0));
        let mut seen = Vec::new();
        g.walk(&diag, 0.0, 100.0, |c, _| {
            seen.push(c);
            c == 5
        });
        assert_eq!(*seen.last().unwrap(), 5);
        // A vertical ray visits only its own cell; a ray outside the grid visits none.
        let mut n = 0;
        g.walk(&Ray::new(DVec3::new(2.5, -5.0, 1.5), DVec3::Y), 0.0, 9.0, |c, _| {
            n += 1;
            assert_eq!(c, 6);
            false
        });
        assert_eq!(n, 1);
        g.walk(&Ray::new(DVec3::new(9.0, 0.0, 9.0), DVec3::X), 0.0, 9.0, |_, _| panic!("outside"));
    }

    #[test]
    fn lists_hold_overlapping_footprints() {
        let g = GridLayout::covering([0.0, 0.0, 3.0, 3.0], 1.0);
        let lists = CellLists::build(&g, [(7u32, [0.5, 0.5, 1.5, 0.8])].into_iter());
        assert_eq!(lists.cell(0), &[7]);
        assert_eq!(lists.cell(1), &[7]);
        assert!(lists.cell(3).is_empty());
        // A footprint beyond the grid's edge lands in the edge cells.
        assert_eq!(g.cells([-5.0, 2.5, -4.0, 9.0]).collect::<Vec<_>>(), vec![6]);
        assert_eq!(g.cells([0.5, 0.5, 1.5, 1.5]).collect::<Vec<_>>(), vec![0, 1, 3, 4]);
    }
}
