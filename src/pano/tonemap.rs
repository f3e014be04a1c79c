//! Tone mapping of HDR radiance to display sRGB, and the sRGB transfer functions.
//!
//! The operator is Reinhard et al. 2002's global operator: with the log-average luminance
//! `L̄ = exp(mean(ln(δ + L)))` and key `a = 0.18`, `Ls = a·L/L̄` and
//! `Ld = Ls·(1 + Ls/Lw²)/(1 + Ls)`, where `Lw` is the 99.5th percentile of `Ls` (so a few
//! specular pixels or the sun do not darken the whole picture). Each pixel's RGB is scaled by
//! `Ld/L` and then sRGB-encoded.

use image::Rgb32FImage;

/// Reinhard's key value for an average scene.
const KEY: f32 = 0.18;
/// Keeps `ln` finite on black pixels.
const LOG_DELTA: f32 = 1e-4;
/// Percentile taken as white, so isolated highlights do not set the white point.
const WHITE_PERCENTILE: f64 = 0.995;
/// Radiance above this is clipped: the largest half-float, the sample type of most HDR files,
/// where `+∞` means a light source (the sun) overflowed and must stay the brightest thing.
const MAX_RADIANCE: f32 = 65504.0;

/// Rec. 709 luminance of linear RGB.
fn luminance(p: &[f32]) -> f32 {
    0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
}

/// sRGB OETF: linear `[0, 1]` → encoded `[0, 1]`.
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 }
}

/// sRGB EOTF: encoded `[0, 1]` → linear `[0, 1]`.
pub fn srgb_to_linear(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.040_45 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
}

/// Tone-maps scene-linear radiance to sRGB-encoded `[0, 1]` with the operator above.
/// NaN and negative radiance is treated as black, `+∞` as `MAX_RADIANCE` (65504).
pub fn reinhard_tonemap(linear: &Rgb32FImage) -> Rgb32FImage {
    let clean = |v: f32| if v > 0.0 { v.min(MAX_RADIANCE) } else { 0.0 };
    let lums: Vec<f32> =
        linear.as_raw().chunks_exact(3).map(|p| luminance(&[clean(p[0]), clean(p[1]), clean(p[2])])).collect();
    let n = lums.len().max(1) as f64;
    let log_avg = (lums.iter().map(|&l| f64::from((LOG_DELTA + l).ln())).sum::<f64>() / n).exp();
    let scale = KEY / log_avg as f32;
    let mut scaled: Vec<f32> = lums.iter().map(|&l| l * scale).collect();
    let white = if scaled.is_empty() {
        1.0
    } else {
        let k = ((scaled.len() - 1) as f64 * WHITE_PERCENTILE) as usize;
        let (_, w, _) = scaled.select_nth_unstable_by(k, f32::total_cmp);
        w.max(1e-6)
    };
    let white2 = white * white;
    let mut out = Rgb32FImage::new(linear.width(), linear.height());
    for ((o, p), &l) in out.as_mut().chunks_exact_mut(3).zip(linear.as_raw().chunks_exact(3)).zip(&lums) {
        let ls = l * scale;
        let ld = ls * (1.0 + ls / white2) / (1.0 + ls);
        let ratio = if l > 0.0 { ld / l } else { 0.0 };
        for c in 0..3 {
            o[c] = linear_to_srgb(clean(p[c]) * ratio);
        }
    }
    scaled.clear();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip() {
        for i in 0..=20 {
            let v = i as f32 / 20.0;
            assert!((srgb_to_linear(linear_to_srgb(v)) - v).abs() < 1e-5);
        }
    }

    #[test]
    fn tonemap_is_monotonic_and_bounded() {
        let mut img = Rgb32FImage::new(4, 1);
        for (i, p) in img.pixels_mut().enumerate() {
            let v = [0.01, 0.5, 10.0, 1e6][i];
            *p = image::Rgb([v, v, v]);
        }
        let t = reinhard_tonemap(&img);
        let g: Vec<f32> = t.pixels().map(|p| p[1]).collect();
        // Monotonic; strictly below the white point, which the brightest pixels reach.
        assert!(g.windows(2).all(|w| w[0] <= w[1]) && g[0] < g[1] && g[1] < g[2], "{g:?}");
        assert!((g[3] - 1.0).abs() < 1e-5, "above white saturates: {g:?}");
        assert!(g.iter().all(|&v| (0.0..=1.0).contains(&v)));
    }

    #[test]
    fn nan_is_black_and_infinity_is_bright() {
        let mut img = Rgb32FImage::new(3, 1);
        img.put_pixel(0, 0, image::Rgb([f32::NAN, -1.0, f32::NAN]));
        img.put_pixel(1, 0, image::Rgb([1.0, 1.0, 1.0]));
        img.put_pixel(2, 0, image::Rgb([f32::INFINITY, f32::INFINITY, 5.0]));
        let t = reinhard_tonemap(&img);
        assert_eq!(t.get_pixel(0, 0).0, [0.0, 0.0, 0.0]);
        let sun = t.get_pixel(2, 0).0;
        assert!(sun[0] > 0.9 && sun[1] > 0.9, "an overflowed sun stays bright: {sun:?}");
    }
}
