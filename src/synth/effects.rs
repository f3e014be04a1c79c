//! Photographic camera effects: the "look" of a consumer 360° camera, applied to one frame.
//!
//! The renderer ([`mod@super::render`]) produces ideal radiance: exact exposure, no colour cast,
//! no lens falloff, no noise, no compression. Real 360° footage has all of these, and a depth
//! network trained only on ideal frames meets them for the first time at test time. A
//! [`CameraLook`] draws them once per drive ([`CameraLook::random`]), and [`apply`] turns a frame
//! of **linear** RGB radiance into the 8-bit sRGB image such a camera would have saved.
//!
//! # Frame geometry
//! [`apply`] assumes a full 360° frame, as every [`crate::camera::Cylinder`] image is: column `x`
//! looks along longitude `θ = 2π(x + 0.5)/W − π` ([`crate::camera::x_to_theta`]), so `θ = 0`
//! (forward) lies between the two centre columns and the seam `θ = ±π` (backward) between the
//! last column and the first. Rows are only ever blurred, so their vertical geometry is not
//! needed.
//!
//! # Steps
//! Values are linear radiance (1 = white at neutral exposure) until step 6; distances are in
//! pixels, exposure in stops.
//! 1. **Exposure** `e` stops: `v ← 2ᵉ·v`.
//! 2. **White balance**: `v_c ← g_c·v_c` with gains `g = (g_r, 1, g_b)` (green is the reference,
//!    as in raw converters, so white balance changes colour, not overall brightness).
//! 3. **Blur** (when `σ_b > 0`): separable Gaussian of standard deviation `σ_b` pixels, radius
//!    `⌈3σ_b⌉` (99.7 % of the weight), renormalised to sum 1. It wraps horizontally, since the
//!    seam is no edge of a 360° image, and clamps vertically (rows above the top and below the
//!    bottom repeat the edge row, so a flat image stays flat). Steps 1–2 are per-channel gains,
//!    which commute with the blur, so [`apply`] performs them in the same pass as step 4.
//! 4. **Vignetting** of strength `s`: `v ← (1 − s·(α/(π/2))²)·v`, where `α ∈ [0, π/2]` is the
//!    angle between the column's direction and the nearer lens axis. Dual-fisheye 360° cameras
//!    have one lens looking forward (`θ = 0`) and one backward (`θ = π`); each lens darkens
//!    towards the edge of its image circle, which the stitcher places at the seams `θ = ±π/2`.
//!    So `α = min(|θ|, π − |θ|)`, the gain is 1 on the lens axes and `1 − s` at the stitch seams,
//!    and it is symmetric left–right and front–back. `α` is measured in the horizontal plane:
//!    a real lens also darkens towards the zenith and nadir (90° from both axes), which this
//!    model leaves out, since [`apply`] does not know the frame's vertical field of view.
//! 5. **Sensor noise** of level `n`: `v ← v + σ(v)·z` with `z` standard normal and the usual
//!    read + shot model `σ(v)² = r² + k·max(v, 0)`, `r² = ρn²`, `k = (1 − ρ)n²/0.18`, `ρ` =
//!    [`READ_SHARE`]. So `n` is the standard deviation at mid grey (0.18) and a fraction `ρ`
//!    of that variance is signal-independent read noise. `z` depends only on
//!    `(seed, frame, row, column, channel)` through [`crate::rng::hash`], so the result is
//!    bit-identical on any number of threads.
//! 6. **Tone and encoding**: `v ← T(v)` with the filmic curve [`Tone::map`] (linear light in,
//!    display-linear `[0, 1]` out), then the sRGB OETF [`linear_to_srgb`] and 8-bit rounding
//!    `round(255·v)`.
//! 7. **JPEG** (when a quality `q` is set): encoded at quality `q` with `image`'s encoder and
//!    decoded again, for real block and ringing artefacts. That encoder keeps chroma at full
//!    resolution (4:4:4), so the colour bleeding of 4:2:0 video is not reproduced.
//!
//! # Brightness constancy
//! The photometric loss assumes a static point looks the same in every frame of a drive. Every
//! parameter of a [`CameraLook`] is therefore drawn once per drive and held for all its
//! frames, as a camera with locked exposure and white balance would record; the only per-frame
//! randomness is the sensor noise (step 5). One effect remains that real footage has as well:
//! vignetting depends on the direction in the *camera* frame, so it moves with the camera, and
//! a point that drifts from a lens axis towards a stitch seam darkens by up to `vignetting`
//! (relative), which the loss has to tolerate just as it must on real video.

use crate::camera::wrap_angle;
use crate::pano::linear_to_srgb;
use crate::rng::{Rng, hash};
use image::codecs::jpeg::JpegEncoder;
use image::{ImageFormat, RgbImage};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Largest exposure error of [`CameraLook::random`], in stops either way: auto-exposure of
/// consumer cameras on mixed sun-and-shade street scenes typically lands within about ⅔ stop
/// of the metered value; larger errors would clip much of the frame.
pub const EXPOSURE_RANGE: f64 = 0.7;

/// Largest colour-temperature error as a gain ratio: red is multiplied and blue divided by up
/// to this (or the reverse), about ±15 %, the spread of automatic white balance in daylight.
pub const TEMPERATURE_RANGE: f64 = 1.15;

/// Largest green–magenta tint as a gain ratio applied to red and blue together (±3 %): tint
/// errors of auto white balance are much smaller than temperature errors.
pub const TINT_RANGE: f64 = 1.03;

/// Range of [`Tone::contrast`]: from slightly flat (0.9, near a "flat" video profile) to the
/// punchy default of consumer processing (1.3); steeper would crush the shadows.
pub const CONTRAST_RANGE: (f64, f64) = (0.9, 1.3);

/// Largest [`Tone::shoulder`]: the highlight roll-off starts no lower than 0.7 of white, so
/// mid-tones keep their values and only highlights are compressed.
pub const SHOULDER_MAX: f64 = 0.3;

/// Largest vignetting strength: residual falloff after the camera's own correction, at most a
/// quarter (−0.4 stop) at the stitch seams.
pub const VIGNETTING_MAX: f64 = 0.25;

/// Range of the noise level (standard deviation at mid grey, linear units): SNR 90 (bright
/// daylight) to 15 (overcast, small sensor), i.e. about 0.7 to 3 sRGB codes at mid grey.
pub const NOISE_RANGE: (f64, f64) = (0.002, 0.012);

/// Largest blur σ in pixels: demosaicing, lens softness and stitching resampling soften real
/// panoramas by well under a pixel; more would hide the texture depth estimation relies on.
pub const BLUR_MAX: f64 = 0.8;

/// Probability that [`CameraLook::random`] adds JPEG compression: most consumer 360° footage is
/// compressed; the rest stands for uncompressed stills.
pub const JPEG_CHANCE: f64 = 0.85;

/// Range of JPEG qualities (inclusive): 70 is a heavily compressed export, 95 a camera's best
/// setting.
pub const JPEG_QUALITY: (u8, u8) = (70, 95);

/// Mid grey in linear light (18 % reflectance): the pivot of the tone curve's contrast and the
/// reference level of the noise.
pub const MID_GREY: f64 = 0.18;

/// Share of the mid-grey noise variance that is read noise: daylight exposures are shot-noise
/// limited, so read noise is the smaller part (σ at black is `√0.2 ≈ 0.45` of σ at mid grey).
pub const READ_SHARE: f64 = 0.2;

/// Input radiance is clamped to this (the largest half float, as in [`crate::pano`]'s tone
/// mapping), so `+∞` cannot turn into NaN in the noise.
const MAX_SIGNAL: f32 = 65504.0;

/// Salt of the noise hashes, so they never coincide with other per-pixel hashes of the same
/// seed and frame (e.g. the renderer's own noise).
const NOISE_SALT: u64 = u64::from_le_bytes(*b"camnoise");

/// A filmic tone curve: a highlight shoulder followed by an S-curve about mid grey.
///
/// [`Tone::map`] is `T(x) = S(R(x))` for linear `x`:
/// * shoulder `R`: with width `w` = `shoulder` and knee `k = 1 − w`, `R(x) = x` for `x ≤ k` and
///   `R(x) = k + w·(1 − e^(−(x − k)/w))` above, which joins with slope 1 and approaches white
///   asymptotically instead of clipping; `w = 0` gives the hard clip `min(x, 1)`;
/// * contrast `S`: `S(y) = yᶜ/(yᶜ + m(1 − y)ᶜ)` with `m = (p/(1 − p))^(c − 1)`, `p` =
///   [`MID_GREY`], `c` = `contrast`. It fixes 0, `p` and 1, has slope `c` at `p`, and for
///   `c > 1` darkens the shadows and brightens the highlights (the S); `c = 1` is the identity.
///
/// Both parts are monotone, so `T` is: it maps 0 (and anything below, and NaN) to 0, and with
/// [`Tone::NEUTRAL`] it is the identity on `[0, 1]` and 1 above.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tone {
    /// Slope at mid grey, positive; 1 = neutral.
    pub contrast: f64,
    /// Width of the highlight roll-off below white, in `[0, 1)`; 0 = hard clip at 1.
    pub shoulder: f64,
}

impl Tone {
    /// The identity on `[0, 1]`, clipping above.
    pub const NEUTRAL: Self = Self { contrast: 1.0, shoulder: 0.0 };

    /// The curve's value at linear radiance `x`, in `[0, 1]` (see [`Tone`]).
    pub fn map(&self, x: f64) -> f64 {
        if x.is_nan() || x <= 0.0 {
            return 0.0;
        }
        let w = self.shoulder.clamp(0.0, 1.0);
        let knee = 1.0 - w;
        let y = if x <= knee {
            x
        } else if w > 0.0 {
            knee + w * (1.0 - (-(x - knee) / w).exp())
        } else {
            1.0
        };
        if y >= 1.0 {
            return 1.0;
        }
        let c = self.contrast;
        let m = (MID_GREY / (1.0 - MID_GREY)).powf(c - 1.0);
        let a = y.powf(c);
        a / (a + m * (1.0 - y).powf(c))
    }
}

/// One camera's photographic look, drawn once per drive (see the module documentation for the
/// maths of each effect).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraLook {
    /// Exposure offset in stops: linear values are multiplied by `2^exposure`.
    pub exposure: f64,
    /// Per-channel linear gains (red, green, blue), green = 1.
    pub white_balance: [f64; 3],
    /// Tone curve, applied in linear light before the sRGB encoding.
    pub tone: Tone,
    /// Vignetting strength in `[0, 1]`: the gain at the stitch seams (`θ = ±π/2`) is
    /// `1 − vignetting`.
    pub vignetting: f64,
    /// Sensor noise level: standard deviation at mid grey in linear units (0 = none).
    pub noise: f64,
    /// Gaussian blur σ in pixels (0 = none).
    pub blur: f64,
    /// JPEG quality of a compression round trip (`None` = uncompressed).
    pub jpeg_quality: Option<u8>,
}

impl CameraLook {
    /// The identity look: [`apply`] only clips to `[0, 1]`, encodes sRGB and rounds to 8 bits.
    pub fn neutral() -> Self {
        Self {
            exposure: 0.0,
            white_balance: [1.0, 1.0, 1.0],
            tone: Tone::NEUTRAL,
            vignetting: 0.0,
            noise: 0.0,
            blur: 0.0,
            jpeg_quality: None,
        }
    }

    /// A random look, uniform within the ranges of this module's constants: exposure within
    /// ±[`EXPOSURE_RANGE`]; red and blue gains `e^(±t + u)` with `|t| ≤ ln` [`TEMPERATURE_RANGE`]
    /// and `|u| ≤ ln` [`TINT_RANGE`] (uniform in log gain, so warm and cool casts are equally
    /// likely); contrast in [`CONTRAST_RANGE`]; shoulder up to [`SHOULDER_MAX`]; vignetting up
    /// to [`VIGNETTING_MAX`]; noise in [`NOISE_RANGE`]; blur up to [`BLUR_MAX`]; and with
    /// probability [`JPEG_CHANCE`] a JPEG quality in [`JPEG_QUALITY`]. Always draws the same
    /// number of values, in this order.
    pub fn random(rng: &mut Rng) -> Self {
        let exposure = rng.range(-EXPOSURE_RANGE, EXPOSURE_RANGE);
        let temperature = rng.range(-1.0, 1.0) * TEMPERATURE_RANGE.ln();
        let tint = rng.range(-1.0, 1.0) * TINT_RANGE.ln();
        let contrast = rng.range(CONTRAST_RANGE.0, CONTRAST_RANGE.1);
        let shoulder = rng.range(0.0, SHOULDER_MAX);
        let vignetting = rng.range(0.0, VIGNETTING_MAX);
        let noise = rng.range(NOISE_RANGE.0, NOISE_RANGE.1);
        let blur = rng.range(0.0, BLUR_MAX);
        let compressed = rng.chance(JPEG_CHANCE);
        let steps = usize::from(JPEG_QUALITY.1 - JPEG_QUALITY.0) + 1;
        // `below(steps)` < 26, so the sum stays within `JPEG_QUALITY`.
        let quality = JPEG_QUALITY.0 + rng.below(steps) as u8;
        Self {
            exposure,
            white_balance: [(temperature + tint).exp(), 1.0, (tint - temperature).exp()],
            tone: Tone { contrast, shoulder },
            vignetting,
            noise,
            blur,
            jpeg_quality: compressed.then_some(quality),
        }
    }
}

/// Vignetting gain of a dual-fisheye camera with strength `strength` in direction `theta`
/// (longitude in the camera frame, any range): `1 − strength·(α/(π/2))²` with
/// `α = min(|θ|, π − |θ|)` the angle from the nearer lens axis (`θ = 0` or `π`).
///
/// ```
/// use cylstereo::synth::effects::vignetting_gain;
/// use std::f64::consts::FRAC_PI_2;
/// assert_eq!(vignetting_gain(0.2, 0.0), 1.0);
/// assert!((vignetting_gain(0.2, FRAC_PI_2) - 0.8).abs() < 1e-12);
/// assert!((vignetting_gain(0.2, -FRAC_PI_2) - 0.8).abs() < 1e-12);
/// ```
pub fn vignetting_gain(strength: f64, theta: f64) -> f64 {
    let t = wrap_angle(theta).abs();
    let a = t.min(PI - t) / FRAC_PI_2;
    1.0 - strength * a * a
}

/// Applies `look` to a full 360° frame of `width × height` pixels and returns the 8-bit sRGB
/// image (steps 1–7 of the module documentation).
///
/// `linear_rgb` is row-major interleaved **linear** RGB radiance; values above 1 are fine (the
/// tone curve rolls them off or clips them), negative and NaN values count as black. `seed` and
/// `frame` select the sensor noise only, so frames of one drive share one `look` and differ
/// only in noise. The result is bit-identical on any number of threads.
///
/// ```
/// use cylstereo::pano::linear_to_srgb;
/// use cylstereo::synth::effects::{CameraLook, apply};
/// // The neutral look leaves a flat grey frame grey: only the sRGB encoding remains.
/// let grey = vec![0.2f32; 8 * 4 * 3];
/// let img = apply(&CameraLook::neutral(), 8, 4, &grey, 1, 0);
/// let expected = (linear_to_srgb(0.2) * 255.0).round() as u8;
/// assert!(img.pixels().all(|p| p.0 == [expected; 3]));
/// ```
///
/// # Panics
/// If `linear_rgb.len() != 3·width·height`, or if a JPEG quality is set and a side exceeds
/// 65 535 pixels (the format's limit).
pub fn apply(look: &CameraLook, width: u32, height: u32, linear_rgb: &[f32], seed: u64, frame: u64) -> RgbImage {
    let (w, h) = (width as usize, height as usize);
    assert_eq!(linear_rgb.len(), 3 * w * h, "a {width}×{height} RGB frame needs {} values", 3 * w * h);
    if w == 0 || h == 0 {
        return RgbImage::new(width, height);
    }
    let exposure = look.exposure.exp2();
    let gain = look.white_balance.map(|g| exposure * g);
    let blurred = (look.blur > 0.0).then(|| blur(linear_rgb, w, h, look.blur));
    let src = blurred.as_deref().unwrap_or(linear_rgb);
    let vignette: Vec<f64> = (0..w).map(|x| column_vignetting(look.vignetting, x, w)).collect();
    let noise = SensorNoise::new(look.noise);
    let mut out = vec![0u8; 3 * w * h];
    out.par_chunks_mut(3 * w).zip(src.par_chunks(3 * w)).enumerate().for_each(|(y, (dst, row))| {
        for (x, (px, v)) in dst.chunks_exact_mut(3).zip(row.chunks_exact(3)).enumerate() {
            for c in 0..3 {
                let mut s = f64::from(clean(v[c])) * gain[c] * vignette[x];
                if let Some(n) = noise {
                    s += n.sigma(s) * gaussian(hash(&[NOISE_SALT, seed, frame, y as u64, x as u64, c as u64]));
                }
                px[c] = (linear_to_srgb(look.tone.map(s) as f32) * 255.0).round() as u8;
            }
        }
    });
    let img = RgbImage::from_raw(width, height, out).expect("the buffer has 3·W·H bytes");
    match look.jpeg_quality {
        Some(q) => jpeg_round_trip(&img, q),
        None => img,
    }
}

/// Finite, non-negative radiance (NaN and negatives → 0, `+∞` → [`MAX_SIGNAL`]).
fn clean(v: f32) -> f32 {
    if v > 0.0 { v.min(MAX_SIGNAL) } else { 0.0 }
}

/// Vignetting gain of column `x` of `w`, exactly symmetric left–right and front–back: with
/// `d = |2x + 1 − W|`, `|θ| = πd/W`, so `α/(π/2) = 2·min(d, W − d)/W` in integers.
fn column_vignetting(strength: f64, x: usize, w: usize) -> f64 {
    let d = (2 * x + 1).abs_diff(w);
    let a = 2.0 * d.min(w - d) as f64 / w as f64;
    1.0 - strength * a * a
}

/// Normalised Gaussian weights of standard deviation `sigma`, offsets `−r..=r`, `r = ⌈3σ⌉`.
fn gaussian_kernel(sigma: f64) -> Vec<f64> {
    let r = (3.0 * sigma).ceil().max(1.0) as i64;
    let weights: Vec<f64> = (-r..=r).map(|i| (-((i * i) as f64) / (2.0 * sigma * sigma)).exp()).collect();
    let total: f64 = weights.iter().sum();
    weights.into_iter().map(|k| k / total).collect()
}

/// Separable Gaussian blur of an interleaved RGB frame (step 3): wraps horizontally, clamps
/// vertically; cleans the input ([`clean`]) on the way.
fn blur(src: &[f32], w: usize, h: usize, sigma: f64) -> Vec<f32> {
    let kernel = gaussian_kernel(sigma);
    let r = (kernel.len() / 2) as isize;
    let stride = 3 * w;
    let mut across = vec![0f32; src.len()];
    across.par_chunks_mut(stride).zip(src.par_chunks(stride)).for_each(|(dst, row)| {
        for x in 0..w {
            for c in 0..3 {
                let sum: f64 = kernel
                    .iter()
                    .enumerate()
                    .map(|(k, &wk)| {
                        let xs = (x as isize + k as isize - r).rem_euclid(w as isize) as usize;
                        wk * f64::from(clean(row[3 * xs + c]))
                    })
                    .sum();
                dst[3 * x + c] = sum as f32;
            }
        }
    });
    let mut down = vec![0f32; src.len()];
    down.par_chunks_mut(stride).enumerate().for_each(|(y, dst)| {
        for (i, d) in dst.iter_mut().enumerate() {
            let sum: f64 = kernel
                .iter()
                .enumerate()
                .map(|(k, &wk)| {
                    let ys = (y as isize + k as isize - r).clamp(0, h as isize - 1) as usize;
                    wk * f64::from(across[ys * stride + i])
                })
                .sum();
            *d = sum as f32;
        }
    });
    down
}

/// The read + shot noise model of step 5.
#[derive(Debug, Clone, Copy)]
struct SensorNoise {
    /// Read-noise variance `r²`.
    read2: f64,
    /// Shot-noise variance per unit signal `k`.
    shot: f64,
}

impl SensorNoise {
    /// The model with standard deviation `level` at mid grey; `None` when there is no noise.
    fn new(level: f64) -> Option<Self> {
        (level > 0.0).then(|| {
            let n2 = level * level;
            Self { read2: READ_SHARE * n2, shot: (1.0 - READ_SHARE) * n2 / MID_GREY }
        })
    }

    /// Standard deviation at linear signal `v`.
    fn sigma(&self, v: f64) -> f64 {
        (self.read2 + self.shot * v.max(0.0)).sqrt()
    }
}

/// A standard normal value from 64 random bits (Box–Muller on two 32-bit uniforms; `u₁` lies
/// in `(0, 1]` so the logarithm is finite, which bounds `|z|` by `√(2·ln 2³²) ≈ 6.7`).
fn gaussian(bits: u64) -> f64 {
    const SCALE: f64 = 1.0 / 4_294_967_296.0;
    let u1 = ((bits >> 32) as f64 + 1.0) * SCALE;
    let u2 = (bits & 0xFFFF_FFFF) as f64 * SCALE;
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// Encodes `img` as JPEG at `quality` and decodes it again (step 7).
fn jpeg_round_trip(img: &RgbImage, quality: u8) -> RgbImage {
    let mut bytes = Vec::new();
    if let Err(e) = JpegEncoder::new_with_quality(&mut bytes, quality).encode_image(img) {
        panic!("cannot JPEG-encode a {}×{} frame: {e}", img.width(), img.height());
    }
    image::load_from_memory_with_format(&bytes, ImageFormat::Jpeg).expect("the JPEG just encoded decodes").to_rgb8()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::x_to_theta;
    use crate::pano::srgb_to_linear;

    /// A look that is neutral except for `edit`.
    fn with(edit: impl FnOnce(&mut CameraLook)) -> CameraLook {
        let mut look = CameraLook::neutral();
        edit(&mut look);
        look
    }

    /// `W × H` frame of constant linear value `v`.
    fn flat(w: u32, h: u32, v: f32) -> Vec<f32> {
        vec![v; (3 * w * h) as usize]
    }

    /// A varied frame with values in `[0, max)`, from a fixed hash.
    fn varied(w: u32, h: u32, max: f64) -> Vec<f32> {
        (0..3 * w * h).map(|i| (crate::rng::hash_unit(&[9, u64::from(i)]) * max) as f32).collect()
    }

    /// Peak signal-to-noise ratio of `b` against `a` in dB (8-bit peak).
    fn psnr(a: &RgbImage, b: &RgbImage) -> f64 {
        let se: f64 = a.as_raw().iter().zip(b.as_raw()).map(|(&p, &q)| (f64::from(p) - f64::from(q)).powi(2)).sum();
        let mse = se / a.as_raw().len() as f64;
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }

    #[test]
    fn neutral_look_is_the_identity_up_to_8_bit_rounding() {
        let (w, h) = (24, 10);
        // Up to 1.5: values above white must clip to 255.
        let rgb = varied(w, h, 1.5);
        let img = apply(&CameraLook::neutral(), w, h, &rgb, 3, 7);
        for (&v, &p) in rgb.iter().zip(img.as_raw()) {
            let expected = linear_to_srgb(v.min(1.0)) * 255.0;
            assert!((f32::from(p) - expected).abs() <= 1.0, "{v} → {p}, expected {expected}");
        }
    }

    #[test]
    fn tone_curve_is_monotone_fixes_black_and_mid_grey_and_is_neutral_by_default() {
        for i in 0..=1000 {
            let x = f64::from(i) / 1000.0;
            assert!((Tone::NEUTRAL.map(x) - x).abs() < 1e-12, "neutral at {x}");
        }
        assert_eq!(Tone::NEUTRAL.map(3.0), 1.0);
        for (contrast, shoulder) in [(0.9, 0.0), (1.3, 0.3), (1.1, 0.15)] {
            let t = Tone { contrast, shoulder };
            assert_eq!(t.map(0.0), 0.0);
            assert_eq!(t.map(-1.0), 0.0);
            assert_eq!(t.map(f64::NAN), 0.0);
            assert!((t.map(MID_GREY) - MID_GREY).abs() < 1e-12);
            let mut last = 0.0;
            for i in 1..=4000 {
                let y = t.map(f64::from(i) / 1000.0);
                assert!(y >= last && y <= 1.0, "contrast {contrast}, shoulder {shoulder} at {i}");
                last = y;
            }
            if shoulder > 0.0 {
                // The shoulder rolls highlights off instead of clipping them.
                assert!(t.map(1.0) < 1.0 && t.map(2.0) > t.map(1.0));
            }
        }
        // Contrast above 1 is an S: darker shadows, brighter highlights.
        let punchy = Tone { contrast: 1.3, shoulder: 0.0 };
        assert!(punchy.map(0.05) < 0.05 && punchy.map(0.6) > 0.6);
    }

    #[test]
    fn one_stop_more_exposure_doubles_linear_values() {
        let (w, h) = (16, 8);
        let rgb = varied(w, h, 0.45);
        let doubled: Vec<f32> = rgb.iter().map(|v| 2.0 * v).collect();
        let halved: Vec<f32> = rgb.iter().map(|v| 0.5 * v).collect();
        let up = apply(&with(|l| l.exposure = 1.0), w, h, &rgb, 0, 0);
        assert_eq!(up, apply(&CameraLook::neutral(), w, h, &doubled, 0, 0));
        let down = apply(&with(|l| l.exposure = -1.0), w, h, &rgb, 0, 0);
        assert_eq!(down, apply(&CameraLook::neutral(), w, h, &halved, 0, 0));
        // And the decoded values really are twice the input (within 8-bit quantisation).
        for (&v, &p) in rgb.iter().zip(up.as_raw()) {
            let decoded = srgb_to_linear(f32::from(p) / 255.0);
            assert!((decoded - 2.0 * v).abs() <= 0.01 * (2.0 * v) + 0.002, "{v}: {decoded}");
        }
    }

    #[test]
    fn white_balance_scales_red_and_blue_only() {
        let look = with(|l| l.white_balance = [1.1, 1.0, 0.9]);
        let img = apply(&look, 4, 2, &flat(4, 2, 0.3), 0, 0);
        let code = |v: f32| (linear_to_srgb(v) * 255.0).round() as u8;
        assert_eq!(img.get_pixel(0, 0).0, [code(0.33), code(0.3), code(0.27)]);
    }

    #[test]
    fn noise_is_deterministic_differs_per_frame_and_has_the_requested_level() {
        let (w, h) = (128, 64);
        let rgb = flat(w, h, MID_GREY as f32);
        let look = with(|l| l.noise = 0.01);
        let a = apply(&look, w, h, &rgb, 5, 0);
        assert_eq!(a, apply(&look, w, h, &rgb, 5, 0));
        assert_ne!(a, apply(&look, w, h, &rgb, 5, 1));
        assert_ne!(a, apply(&look, w, h, &rgb, 6, 0));
        // Same result on one thread as on many.
        let single = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        assert_eq!(a, single.install(|| apply(&look, w, h, &rgb, 5, 0)));
        // Without noise the frame number does not matter (brightness constancy).
        let quiet = with(|l| l.vignetting = 0.2);
        assert_eq!(apply(&quiet, w, h, &rgb, 5, 0), apply(&quiet, w, h, &rgb, 5, 1));
        // Standard deviation at mid grey is the noise level.
        let lin: Vec<f64> = a.as_raw().iter().map(|&p| f64::from(srgb_to_linear(f32::from(p) / 255.0))).collect();
        let mean = lin.iter().sum::<f64>() / lin.len() as f64;
        let sd = (lin.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / lin.len() as f64).sqrt();
        assert!((mean - MID_GREY).abs() < 0.002, "mean {mean}");
        assert!((sd - 0.01).abs() < 0.001, "sd {sd}");
    }

    #[test]
    fn noise_grows_with_signal() {
        let n = SensorNoise::new(0.01).unwrap();
        assert!((n.sigma(MID_GREY) - 0.01).abs() < 1e-15);
        assert!((n.sigma(0.0) - 0.01 * READ_SHARE.sqrt()).abs() < 1e-15);
        assert!(n.sigma(0.8) > n.sigma(MID_GREY));
        assert!(SensorNoise::new(0.0).is_none());
    }

    #[test]
    fn blur_wraps_across_the_seam_and_clamps_vertically() {
        let (w, h) = (32u32, 6u32);
        let mut rgb = flat(w, h, 0.0);
        for y in 0..h as usize {
            rgb[y * 3 * w as usize..][..3].fill(1.0);
        }
        let img = apply(&with(|l| l.blur = 0.8), w, h, &rgb, 0, 0);
        let last = img.get_pixel(w - 1, 2).0;
        assert!(last[0] > 0, "the bright column at x = 0 bleeds into x = W − 1");
        assert_eq!(last, img.get_pixel(1, 2).0);
        assert!(img.get_pixel(0, 2).0[0] > last[0]);
        assert_eq!(img.get_pixel(w / 2, 2).0, [0; 3]);
        // Clamped, not zero-padded: the edge rows keep the column's full brightness.
        for y in 0..h {
            assert_eq!(img.get_pixel(w - 1, y), img.get_pixel(w - 1, 2));
        }
        // A flat frame stays flat.
        let grey = apply(&with(|l| l.blur = 0.8), w, h, &flat(w, h, 0.4), 0, 0);
        assert_eq!(grey, apply(&CameraLook::neutral(), w, h, &flat(w, h, 0.4), 0, 0));
    }

    #[test]
    fn vignetting_darkens_the_stitch_seams_symmetrically() {
        let (w, h) = (64u32, 2u32);
        let s = 0.25;
        let img = apply(&with(|l| l.vignetting = s), w, h, &flat(w, h, 0.5), 0, 0);
        let at = |x: u32| img.get_pixel(x, 0).0[0];
        // Columns W/2 − 1 and W/2 straddle θ = 0; W/4 and 3W/4 − 1 lie next to θ = ∓π/2.
        assert!(at(w / 2) > at(w / 4) + 15);
        assert!(at(w / 2) > at(3 * w / 4 - 1) + 15);
        for x in 0..w {
            assert_eq!(at(x), at(w - 1 - x), "left–right at {x}");
            assert_eq!(at(x), at((x + w / 2) % w), "front–back at {x}");
        }
        for x in 0..w as usize {
            let theta = x_to_theta(x as f64, w);
            assert!((column_vignetting(s, x, w as usize) - vignetting_gain(s, theta)).abs() < 1e-12);
        }
        assert!((vignetting_gain(s, PI) - 1.0).abs() < 1e-12);
        assert!((vignetting_gain(s, 0.25 * PI) - (1.0 - s / 4.0)).abs() < 1e-12);
    }

    #[test]
    fn jpeg_round_trip_changes_pixels_but_stays_close() {
        let (w, h) = (64u32, 48u32);
        let mut rgb = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let (u, v) = (f64::from(x) / f64::from(w), f64::from(y) / f64::from(h));
                rgb.extend([u, v, 0.5 * (u + v)].map(|c| (0.05 + 0.8 * c) as f32));
            }
        }
        let plain = apply(&CameraLook::neutral(), w, h, &rgb, 0, 0);
        let jpeg = apply(&with(|l| l.jpeg_quality = Some(JPEG_QUALITY.0)), w, h, &rgb, 0, 0);
        assert_ne!(plain, jpeg);
        let db = psnr(&plain, &jpeg);
        assert!(db > 30.0, "PSNR {db} dB");
    }

    #[test]
    fn random_looks_stay_within_the_documented_ranges() {
        let mut compressed = 0;
        let wb = TEMPERATURE_RANGE * TINT_RANGE;
        for seed in 0..100 {
            let l = CameraLook::random(&mut Rng::derive(seed, 0));
            assert!((-EXPOSURE_RANGE..EXPOSURE_RANGE).contains(&l.exposure));
            assert_eq!(l.white_balance[1], 1.0);
            for g in [l.white_balance[0], l.white_balance[2]] {
                assert!((1.0 / wb..=wb).contains(&g), "gain {g}");
            }
            assert!((CONTRAST_RANGE.0..CONTRAST_RANGE.1).contains(&l.tone.contrast));
            assert!((0.0..SHOULDER_MAX).contains(&l.tone.shoulder));
            assert!((0.0..VIGNETTING_MAX).contains(&l.vignetting));
            assert!((NOISE_RANGE.0..NOISE_RANGE.1).contains(&l.noise));
            assert!((0.0..BLUR_MAX).contains(&l.blur));
            if let Some(q) = l.jpeg_quality {
                assert!((JPEG_QUALITY.0..=JPEG_QUALITY.1).contains(&q));
                compressed += 1;
            }
            assert_eq!(l, CameraLook::random(&mut Rng::derive(seed, 0)));
        }
        assert!((50..100).contains(&compressed), "{compressed} of 100 compressed");
        assert_ne!(CameraLook::random(&mut Rng::new(1)), CameraLook::random(&mut Rng::new(2)));
    }

    #[test]
    fn looks_round_trip_through_json() {
        let look = CameraLook::random(&mut Rng::new(4));
        let back: CameraLook = serde_json::from_str(&serde_json::to_string(&look).unwrap()).unwrap();
        // serde_json without its `float_roundtrip` feature may parse the last bit differently.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * a.abs().max(1.0);
        let floats = |l: &CameraLook| {
            let [r, g, b] = l.white_balance;
            [l.exposure, r, g, b, l.tone.contrast, l.tone.shoulder, l.vignetting, l.noise, l.blur]
        };
        assert!(floats(&back).iter().zip(floats(&look)).all(|(&a, b)| close(a, b)), "{back:?}");
        assert_eq!(back.jpeg_quality, look.jpeg_quality);
    }

    #[test]
    fn random_looks_apply_to_odd_sizes_and_empty_frames() {
        let look = CameraLook::random(&mut Rng::new(11));
        let img = apply(&look, 7, 3, &varied(7, 3, 2.0), 1, 2);
        assert_eq!(img.dimensions(), (7, 3));
        assert_eq!(apply(&look, 0, 0, &[], 1, 2).dimensions(), (0, 0));
        let infinite = apply(&look, 2, 2, &[f32::INFINITY; 12], 1, 2);
        assert!(infinite.as_raw().iter().all(|&p| p > 200));
    }
}
