//! The mesh's grid size, decoupled from the photo's: depth comes from a network that sees a
//! 512-pixel-wide cylinder, so its geometry is smooth far below a large photo's resolution. A
//! photo whose per-pixel mesh would exceed a triangle budget is meshed on a coarser grid of
//! the same projection and aspect, and coloured by the photo itself as a texture, so the eyes
//! keep the photo's sharpness while the mesh (and the render time, which grows with the
//! triangle count on lavapipe) stays bounded.

/// The default triangle budget, 2²⁰: a 1024×512 grid for any larger 2:1 photo (its cylindrical
/// equivalent for cylinders), textured by the full photo. The depth is the network's 512×256
/// upsampled, so a finer grid adds triangles more than geometry, and on lavapipe the render
/// time grows with the triangle count: `cargo bench --bench e2e` on the 2-core machine took
/// 1.48 s for the 2048×1024 sample on this grid against 3.98 s with its per-pixel mesh (2²²,
/// the budget before), with eyes 44–45 dB from the per-pixel mesh's (network or exact depth).
/// `--max-triangles 4194304` gives a 2048×1024 photo its per-pixel mesh back.
pub const DEFAULT_MAX_TRIANGLES: u64 = 1 << 20;

/// Fewest rows a grid may have: two rows make one row of quads.
const MIN_ROWS: u32 = 2;

/// The largest grid `(gw, gh)` of the aspect of a `w×h` photo whose mesh, `2·gw·(gh − 1)`
/// triangles with the seam closed, fits `max_triangles`; `(w, h)` itself when it fits. Never
/// smaller than 3×2 (one ring of quads needs three columns).
///
/// ```
/// use cylstereo::mesh::grid_size;
/// assert_eq!(grid_size(2048, 1024, 1 << 22), (2048, 1024));
/// assert_eq!(grid_size(7680, 3840, 1 << 22), (2048, 1024));
/// assert_eq!(grid_size(2048, 1024, 1 << 20), (1024, 512));
/// ```
pub fn grid_size(w: u32, h: u32, max_triangles: u64) -> (u32, u32) {
    let triangles = |gw: u32, gh: u32| 2 * u64::from(gw) * u64::from(gh.saturating_sub(1));
    if triangles(w, h) <= max_triangles {
        return (w, h);
    }
    // Scale s with 2·(w/s)·(h/s) ≈ max_triangles, then step down to the first grid that fits.
    let s = (2.0 * f64::from(w) * f64::from(h) / max_triangles.max(1) as f64).sqrt();
    let mut gw = ((f64::from(w) / s).floor() as u32).clamp(3, w);
    loop {
        let gh = ((f64::from(gw) * f64::from(h) / f64::from(w)).round() as u32).clamp(MIN_ROWS, h);
        if triangles(gw, gh) <= max_triangles || gw == 3 {
            return (gw, gh);
        }
        gw -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_fit_the_budget_and_keep_the_aspect() {
        for (w, h) in [(4096, 2048), (7680, 3840), (16384, 8192), (8192, 2048), (5000, 2501)] {
            let (gw, gh) = grid_size(w, h, DEFAULT_MAX_TRIANGLES);
            assert!(2 * u64::from(gw) * u64::from(gh - 1) <= DEFAULT_MAX_TRIANGLES, "{w}x{h} → {gw}x{gh}");
            // Within 1 % of the budget: the grid is the largest that fits, not just one that does.
            assert!(2 * u64::from(gw) * u64::from(gh - 1) > DEFAULT_MAX_TRIANGLES * 99 / 100, "{w}x{h} → {gw}x{gh}");
            let aspect = |a: u32, b: u32| f64::from(a) / f64::from(b);
            assert!((aspect(gw, gh) / aspect(w, h) - 1.0).abs() < 0.01, "{w}x{h} → {gw}x{gh}");
        }
    }

    #[test]
    fn small_photos_and_tiny_budgets() {
        assert_eq!(grid_size(512, 256, DEFAULT_MAX_TRIANGLES), (512, 256));
        assert_eq!(grid_size(1, 1, 0), (1, 1)); // no quads at all: nothing to shrink
        assert_eq!(grid_size(4096, 2048, 1), (3, 2));
        assert_eq!(grid_size(4096, 2, 100), (50, 2)); // one row of quads: 2·50 triangles
    }
}
