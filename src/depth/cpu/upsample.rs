//! 2× bilinear upsampling of a disparity map, wrapping the seam (the CPU engine's
//! [`super::super::upsample2x`]).
//!
//! # The maths
//!
//! With half-pixel centres, output column `2m` is `¾·x[m] + ¼·x[m−1]` and `2m+1` is
//! `¾·x[m] + ¼·x[m+1]`; columns `−1` and `W` are `W−1` and `0` when wrapping and clamp to the
//! edge otherwise. Rows use the same weights and always clamp (real borders).

use super::map::FeatureMap;

/// `[C, H, W] → [C, rows, 2W]`, the first `rows ≤ 2H` rows of the 2× upsampling.
pub fn upsample2x(x: &FeatureMap, rows: usize, wrap: bool) -> FeatureMap {
    let (h, w) = (x.height, x.width);
    let rows = rows.min(2 * h);
    let neighbour = |m: usize, step: isize, n: usize, periodic: bool| -> usize {
        let k = m as isize + step;
        if periodic { k.rem_euclid(n as isize) as usize } else { k.clamp(0, n as isize - 1) as usize }
    };
    let mut out = FeatureMap::zeros(x.channels, rows, 2 * w);
    for (c, plane) in out.data.chunks_exact_mut(rows * 2 * w).enumerate() {
        let src = x.channel(c);
        for (oy, line) in plane.chunks_exact_mut(2 * w).enumerate() {
            let m = oy / 2;
            let m2 = neighbour(m, if oy % 2 == 0 { -1 } else { 1 }, h, false);
            let (near, far) = (&src[m * w..(m + 1) * w], &src[m2 * w..(m2 + 1) * w]);
            for (ox, v) in line.iter_mut().enumerate() {
                let n = ox / 2;
                let n2 = neighbour(n, if ox % 2 == 0 { -1 } else { 1 }, w, wrap);
                let row = |r: &[f32]| 0.75 * r[n] + 0.25 * r[n2];
                *v = 0.75 * row(near) + 0.25 * row(far);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_the_seam_columns_and_clamps_rows() {
        let x = FeatureMap::from_vec(1, 1, 4, vec![0.0, 4.0, 8.0, 12.0]);
        let y = upsample2x(&x, 2, true);
        assert_eq!(y.data[..8], [3.0, 1.0, 3.0, 5.0, 7.0, 9.0, 11.0, 9.0]);
        assert_eq!(y.data[..8], y.data[8..]);
        let clamped = upsample2x(&x, 2, false);
        assert_eq!((clamped.data[0], clamped.data[7]), (0.0, 12.0));
    }
}
