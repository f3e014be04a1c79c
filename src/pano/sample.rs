//! Image sampling that wraps horizontally (the 360° seam) and clamps vertically.
//!
//! Pixel centres sit at integer coordinates. A column coordinate `x` is taken modulo `W`;
//! a row coordinate is clamped to `[0, H−1]`.

/// Bilinear sample of a `w×h` image with `C` interleaved channels at `(x, y)`.
///
/// ```
/// use cylstereo::pano::sample_bilinear;
/// // Two columns: 0 and 1. Half-way across the seam (x = 1.5) blends column 1 with column 0.
/// let img = [0.0f32, 1.0];
/// let v: [f32; 1] = sample_bilinear(&img, 2, 1, 1.5, 0.0);
/// assert!((v[0] - 0.5).abs() < 1e-6);
/// ```
pub fn sample_bilinear<const C: usize>(data: &[f32], w: u32, h: u32, x: f64, y: f64) -> [f32; C] {
    let (w_us, h_us) = (w as usize, h as usize);
    debug_assert_eq!(data.len(), w_us * h_us * C);
    let xf = x.floor();
    let fx = (x - xf) as f32;
    let x0 = (xf as i64).rem_euclid(w as i64) as usize;
    let x1 = (x0 + 1) % w_us;
    let yc = y.clamp(0.0, f64::from(h - 1));
    let yf = yc.floor();
    let fy = (yc - yf) as f32;
    let y0 = yf as usize;
    let y1 = (y0 + 1).min(h_us - 1);
    let mut out = [0.0f32; C];
    let at = |xx: usize, yy: usize, c: usize| data[(yy * w_us + xx) * C + c];
    for (c, o) in out.iter_mut().enumerate() {
        let top = at(x0, y0, c) * (1.0 - fx) + at(x1, y0, c) * fx;
        let bot = at(x0, y1, c) * (1.0 - fx) + at(x1, y1, c) * fx;
        *o = top * (1.0 - fy) + bot * fy;
    }
    out
}

/// Nearest-neighbour sample with the same wrapping and clamping as [`sample_bilinear`].
pub fn sample_nearest<const C: usize>(data: &[f32], w: u32, h: u32, x: f64, y: f64) -> [f32; C] {
    let xi = (x.round() as i64).rem_euclid(i64::from(w)) as usize;
    let yi = (y.round().clamp(0.0, f64::from(h - 1))) as usize;
    let base = (yi * w as usize + xi) * C;
    let mut out = [0.0f32; C];
    out.copy_from_slice(&data[base..base + C]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_x_wraps_and_rows_clamp() {
        let img = [1.0f32, 2.0, 3.0, 4.0];
        let v: [f32; 1] = sample_bilinear(&img, 4, 1, -1.0, 5.0);
        assert_eq!(v[0], 4.0);
        let n: [f32; 1] = sample_nearest(&img, 4, 1, 3.6, -2.0);
        assert_eq!(n[0], 1.0);
    }
}
