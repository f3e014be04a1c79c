//! Reprojection between panorama cameras (equirectangular ↔ cylindrical, any size and `h_max`).
//!
//! For each target pixel the viewing direction is projected into the source and sampled with
//! horizontal wrap. When the source is denser than the target, `k×k` sub-samples
//! (`k = ⌈W_src/W_dst⌉`, at most [`MAX_SUPERSAMPLE`]) are averaged so downsampling does not
//! alias. Target pixels the source does not cover (outside a cylinder's band) get `fill`.

use super::sample::{sample_bilinear, sample_nearest};
use crate::camera::PanoCamera;
use image::Rgb32FImage;
use rayon::prelude::*;

/// Sub-sampling beyond 4×4 costs more than it gains: at that ratio the residual aliasing is
/// below 8-bit quantisation for natural images.
const MAX_SUPERSAMPLE: u32 = 4;

/// Interpolation used when sampling the source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interp {
    /// Nearest pixel.
    Nearest,
    /// Bilinear; for depth, falls back to nearest where a neighbour is unknown (NaN).
    Bilinear,
}

fn source_covers(src: &PanoCamera, y: f64) -> bool {
    match src {
        PanoCamera::Cylinder(c) => c.row_inside(y),
        PanoCamera::Equirect(_) => true,
    }
}

/// Generic reprojection of a `C`-channel image; `out` is row-major `dst` size.
fn resample_into<const C: usize>(
    data: &[f32],
    src: &PanoCamera,
    dst: &PanoCamera,
    interp: Interp,
    supersample: bool,
    fill: f32,
    out: &mut [f32],
) {
    let (sw, sh) = src.size();
    let (dw, _) = dst.size();
    let k = if supersample { sw.div_ceil(dw).clamp(1, MAX_SUPERSAMPLE) } else { 1 };
    out.par_chunks_mut(dw as usize * C).enumerate().for_each(|(y, row)| {
        for x in 0..dw as usize {
            let mut acc = [0.0f32; C];
            let mut n = 0u32;
            for sy in 0..k {
                for sx in 0..k {
                    let ox = (f64::from(sx) + 0.5) / f64::from(k) - 0.5;
                    let oy = (f64::from(sy) + 0.5) / f64::from(k) - 0.5;
                    let dir = dst.direction(x as f64 + ox, y as f64 + oy);
                    let Some((px, py)) = src.project(dir) else { continue };
                    if !source_covers(src, py) {
                        continue;
                    }
                    let v: [f32; C] = match interp {
                        Interp::Nearest => sample_nearest(data, sw, sh, px, py),
                        Interp::Bilinear => {
                            let b = sample_bilinear(data, sw, sh, px, py);
                            if b.iter().any(|v| v.is_nan()) { sample_nearest(data, sw, sh, px, py) } else { b }
                        }
                    };
                    for c in 0..C {
                        acc[c] += v[c];
                    }
                    n += 1;
                }
            }
            let px = &mut row[x * C..(x + 1) * C];
            if n == 0 {
                px.fill(fill);
            } else {
                for c in 0..C {
                    px[c] = acc[c] / n as f32;
                }
            }
        }
    });
}

/// Reprojects a colour image from camera `src` to camera `dst` (uncovered pixels black).
///
/// ```
/// use cylstereo::camera::{PanoCamera, ProjectionKind};
/// use cylstereo::pano::{Interp, resample_rgb};
/// let src = PanoCamera::new(ProjectionKind::Equirect, 64, 32).unwrap();
/// let dst = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 64, 16).unwrap();
/// let img = image::Rgb32FImage::from_pixel(64, 32, image::Rgb([0.5, 0.25, 1.0]));
/// let cyl = resample_rgb(&img, &src, &dst, Interp::Bilinear);
/// assert_eq!(cyl.dimensions(), (64, 16));
/// assert!((cyl.get_pixel(3, 3)[1] - 0.25).abs() < 1e-6);
/// ```
pub fn resample_rgb(img: &Rgb32FImage, src: &PanoCamera, dst: &PanoCamera, interp: Interp) -> Rgb32FImage {
    let (dw, dh) = dst.size();
    let mut out = Rgb32FImage::new(dw, dh);
    resample_into::<3>(img.as_raw(), src, dst, interp, true, 0.0, &mut out);
    out
}

/// Reprojects a depth map (axis distance `d` is the same in every panorama camera sharing the
/// centre, so values are carried over unchanged). Uncovered pixels are NaN. No supersampling:
/// averaging across a depth edge would invent depths that belong to neither side.
pub fn resample_depth(depth: &super::DepthMap, src: &PanoCamera, dst: &PanoCamera, interp: Interp) -> super::DepthMap {
    let (dw, dh) = dst.size();
    let mut out = super::DepthMap::filled(dw, dh, f32::NAN);
    resample_into::<1>(&depth.data, src, dst, interp, false, f32::NAN, &mut out.data);
    out
}
