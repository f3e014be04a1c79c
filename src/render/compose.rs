//! Composing two eye images into one stereo image, and comparing images.
//!
//! Layouts: over-under (left eye on top, the crate's stereo convention) and side-by-side
//! (left eye on the left). Red–cyan anaglyphs ([`AnaglyphMode`]) and PSNR over RGB8.

use crate::pano::{linear_to_srgb, srgb_to_linear};
use image::RgbImage;

/// Dubois' least-squares red–cyan matrix for the left eye, linear RGB in → linear RGB out
/// (E. Dubois, "A projection method to create anaglyph stereo images", ICASSP 2001; values as
/// published on his anaglyph page for red–cyan filters).
const DUBOIS_LEFT: [[f32; 3]; 3] = [
    [0.456_1, 0.500_484, 0.176_381],
    [-0.040_082_2, -0.037_824_6, -0.015_758_9],
    [-0.015_216_1, -0.020_597_1, -0.005_468_56],
];
/// Dubois' least-squares red–cyan matrix for the right eye (same source).
const DUBOIS_RIGHT: [[f32; 3]; 3] = [
    [-0.043_470_6, -0.087_938_8, -0.001_555_29],
    [0.378_476, 0.733_64, -0.018_450_3],
    [-0.072_152_7, -0.112_961, 1.226_4],
];

/// Largest 8-bit value, the peak signal of PSNR.
const PEAK: f64 = 255.0;

/// Why two images cannot be composed or compared.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ComposeError {
    /// The two images differ in size.
    #[error("image sizes differ: {}x{} vs {}x{}", a.0, a.1, b.0, b.1)]
    SizeMismatch {
        /// First image `(width, height)`.
        a: (u32, u32),
        /// Second image `(width, height)`.
        b: (u32, u32),
    },
    /// The mask does not have one entry per pixel.
    #[error("mask has {got} entries but the images have {expected} pixels")]
    MaskLength {
        /// Pixel count.
        expected: usize,
        /// Mask length.
        got: usize,
    },
    /// No pixel is selected (or the images are empty), so PSNR is undefined.
    #[error("no pixel to compare: the mask selects nothing or the images are empty")]
    NothingToCompare,
}

/// How a red–cyan anaglyph mixes the eyes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AnaglyphMode {
    /// Dubois' least-squares projection (less retinal rivalry, muted colours): each output is
    /// `clamp(M_L·left + M_R·right)` in linear light, re-encoded to sRGB.
    #[default]
    Dubois,
    /// Plain colour anaglyph: red from the left eye, green and blue from the right.
    Color,
}

fn check_same(a: &RgbImage, b: &RgbImage) -> Result<(u32, u32), ComposeError> {
    if a.dimensions() != b.dimensions() {
        return Err(ComposeError::SizeMismatch { a: a.dimensions(), b: b.dimensions() });
    }
    Ok(a.dimensions())
}

/// Stacks the eyes vertically, **left eye on top**: a `W×2H` image.
///
/// ```
/// use cylstereo::render::over_under;
/// let l = image::RgbImage::from_pixel(2, 1, image::Rgb([255, 0, 0]));
/// let r = image::RgbImage::from_pixel(2, 1, image::Rgb([0, 0, 255]));
/// let s = over_under(&l, &r).unwrap();
/// assert_eq!((s.width(), s.height()), (2, 2));
/// assert_eq!(s.get_pixel(0, 0).0, [255, 0, 0]);
/// ```
pub fn over_under(left: &RgbImage, right: &RgbImage) -> Result<RgbImage, ComposeError> {
    let (w, h) = check_same(left, right)?;
    let mut raw = Vec::with_capacity(left.as_raw().len() * 2);
    raw.extend_from_slice(left.as_raw());
    raw.extend_from_slice(right.as_raw());
    Ok(RgbImage::from_raw(w, 2 * h, raw).expect("buffer is exactly W×2H×3"))
}

/// Puts the eyes beside each other, left eye on the left: a `2W×H` image.
pub fn side_by_side(left: &RgbImage, right: &RgbImage) -> Result<RgbImage, ComposeError> {
    let (w, h) = check_same(left, right)?;
    let row = w as usize * 3;
    let mut raw = Vec::with_capacity(left.as_raw().len() * 2);
    for (l, r) in left.as_raw().chunks_exact(row).zip(right.as_raw().chunks_exact(row)) {
        raw.extend_from_slice(l);
        raw.extend_from_slice(r);
    }
    Ok(RgbImage::from_raw(2 * w, h, raw).expect("buffer is exactly 2W×H×3"))
}

/// Red–cyan anaglyph of two sRGB eye images (red filter over the left eye).
pub fn anaglyph(left: &RgbImage, right: &RgbImage, mode: AnaglyphMode) -> Result<RgbImage, ComposeError> {
    let (w, h) = check_same(left, right)?;
    let mut out = RgbImage::new(w, h);
    let pixels = out.pixels_mut().zip(left.pixels().zip(right.pixels()));
    match mode {
        AnaglyphMode::Color => {
            for (o, (l, r)) in pixels {
                o.0 = [l[0], r[1], r[2]];
            }
        }
        AnaglyphMode::Dubois => {
            let lut: Vec<f32> = (0..=255u8).map(|v| srgb_to_linear(f32::from(v) / 255.0)).collect();
            for (o, (l, r)) in pixels {
                let (l, r) = (l.0.map(|v| lut[v as usize]), r.0.map(|v| lut[v as usize]));
                for c in 0..3 {
                    let mut v = 0.0;
                    for k in 0..3 {
                        v += DUBOIS_LEFT[c][k] * l[k] + DUBOIS_RIGHT[c][k] * r[k];
                    }
                    // linear_to_srgb clamps to [0, 1] first.
                    o.0[c] = (linear_to_srgb(v) * 255.0).round() as u8;
                }
            }
        }
    }
    Ok(out)
}

/// Peak signal-to-noise ratio in dB over the RGB channels of the pixels where `mask` is true
/// (all pixels for `None`): `10·log10(255² / MSE)`. Identical images give `+∞`.
///
/// ```
/// use cylstereo::render::psnr;
/// let a = image::RgbImage::from_pixel(4, 4, image::Rgb([100, 100, 100]));
/// let mut b = a.clone();
/// b.get_pixel_mut(0, 0).0 = [110, 100, 100]; // one error of 10 among 48 samples
/// let db = psnr(&a, &b, None).unwrap();
/// assert!((db - 10.0 * (255.0f64 * 255.0 * 48.0 / 100.0).log10()).abs() < 1e-9);
/// ```
pub fn psnr(a: &RgbImage, b: &RgbImage, mask: Option<&[bool]>) -> Result<f64, ComposeError> {
    let (w, h) = check_same(a, b)?;
    let n = w as usize * h as usize;
    if let Some(m) = mask
        && m.len() != n
    {
        return Err(ComposeError::MaskLength { expected: n, got: m.len() });
    }
    let (mut sum, mut count) = (0.0f64, 0usize);
    for (i, (p, q)) in a.pixels().zip(b.pixels()).enumerate() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        for c in 0..3 {
            let d = f64::from(p[c]) - f64::from(q[c]);
            sum += d * d;
        }
        count += 3;
    }
    if count == 0 {
        return Err(ComposeError::NothingToCompare);
    }
    let mse = sum / count as f64;
    Ok(if mse == 0.0 { f64::INFINITY } else { 10.0 * (PEAK * PEAK / mse).log10() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    fn pair() -> (RgbImage, RgbImage) {
        let l = RgbImage::from_fn(3, 2, |x, y| Rgb([10 * x as u8, 20 * y as u8, 1]));
        let r = RgbImage::from_fn(3, 2, |x, y| Rgb([200, 100 + x as u8, 50 + y as u8]));
        (l, r)
    }

    #[test]
    fn layouts_put_left_first() {
        let (l, r) = pair();
        let ou = over_under(&l, &r).unwrap();
        assert_eq!(ou.dimensions(), (3, 4));
        assert_eq!(ou.get_pixel(2, 1), l.get_pixel(2, 1));
        assert_eq!(ou.get_pixel(2, 3), r.get_pixel(2, 1));
        let sbs = side_by_side(&l, &r).unwrap();
        assert_eq!(sbs.dimensions(), (6, 2));
        assert_eq!(sbs.get_pixel(1, 1), l.get_pixel(1, 1));
        assert_eq!(sbs.get_pixel(4, 1), r.get_pixel(1, 1));
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let (l, _) = pair();
        let r = RgbImage::new(2, 2);
        let e = ComposeError::SizeMismatch { a: (3, 2), b: (2, 2) };
        assert_eq!(over_under(&l, &r), Err(e.clone()));
        assert_eq!(side_by_side(&l, &r), Err(e.clone()));
        assert_eq!(anaglyph(&l, &r, AnaglyphMode::Color), Err(e.clone()));
        assert_eq!(psnr(&l, &r, None), Err(e));
    }

    #[test]
    fn colour_anaglyph_takes_red_from_left() {
        let (l, r) = pair();
        let a = anaglyph(&l, &r, AnaglyphMode::Color).unwrap();
        assert_eq!(a.get_pixel(2, 1).0, [20, 102, 51]);
    }

    #[test]
    fn dubois_anaglyph_filters_eyes() {
        // White in both eyes stays close to white: the rows of M_L + M_R sum to about 1.
        let w = RgbImage::from_pixel(1, 1, Rgb([255, 255, 255]));
        let a = anaglyph(&w, &w, AnaglyphMode::Dubois).unwrap();
        assert!(a.get_pixel(0, 0).0.iter().all(|&v| v >= 250), "{:?}", a.get_pixel(0, 0));
        // Red in the left eye only reaches the red channel; blue in the right eye only blue.
        let red = RgbImage::from_pixel(1, 1, Rgb([255, 0, 0]));
        let blue = RgbImage::from_pixel(1, 1, Rgb([0, 0, 255]));
        let a = anaglyph(&red, &blue, AnaglyphMode::Dubois).unwrap().get_pixel(0, 0).0;
        assert!(a[0] > 150 && a[1] == 0 && a[2] > 250, "{a:?}");
    }

    #[test]
    fn psnr_masks_and_edge_cases() {
        let (l, _) = pair();
        assert_eq!(psnr(&l, &l, None), Ok(f64::INFINITY));
        let mut m = l.clone();
        m.get_pixel_mut(0, 0).0 = [255, 255, 255];
        let mut mask = vec![true; 6];
        mask[0] = false;
        assert_eq!(psnr(&l, &m, Some(&mask)), Ok(f64::INFINITY));
        assert!(psnr(&l, &m, None).unwrap() < 20.0);
        assert_eq!(psnr(&l, &m, Some(&[true; 5])), Err(ComposeError::MaskLength { expected: 6, got: 5 }));
        assert_eq!(psnr(&l, &m, Some(&[false; 6])), Err(ComposeError::NothingToCompare));
    }
}
