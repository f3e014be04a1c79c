//! Depth that holds still over time: each frame's depth blended with the last frame's where the
//! picture did not change, and the metric scale smoothed.
//!
//! Per frame `t` the network gives relative depth `d_t` and the ground plane a scale `s_t`
//! (metres per unit). Both flicker: `s_t` with the RANSAC's choice of inliers, `d_t` with sensor
//! noise and compression. The filter keeps
//! - the **scale** as an exponential moving average in log space,
//!   `log s̄_t = β·log s̄_{t−1} + (1 − β)·log s_t` ([`TemporalOptions::scale_memory`] = β);
//! - the **disparity** `q = 1 / (d·s̄)` per pixel as
//!   `q̂_t = (1 − w)·q_t + w·q̂_{t−1}(shifted)`, with `w = α·exp(−Δ² / 2σ²)`, where `Δ` is the
//!   change of the frame's luma at that pixel between the frames (on a guide image of
//!   [`GUIDE_WIDTH`] columns, box-averaged, so sensor noise averages out before it is compared),
//!   α = [`TemporalOptions::depth_memory`] and σ = [`TemporalOptions::colour_sigma`]. A pixel
//!   whose colour changed (something moved, or the camera did) takes this frame's depth; a still
//!   one averages over about `(1 + α)/(1 − α)` frames.
//! - a **pan** (the camera turning about the vertical axis) shifts every column alike: the shift
//!   minimising the mean absolute luma difference between the guides (±[`MAX_PAN_DEG`], with a
//!   parabola through the best three for sub-pixel precision) is applied to `q̂_{t−1}` first.
//!
//! For independent noise of variance σ_q² on a still pixel the filtered disparity changes from
//! frame to frame with a standard deviation of `(1 − α)·√(2/(1 + α))·σ_q` against `√2·σ_q`
//! unfiltered: 3.2× less at α = 0.6, 6.7× at 0.8, the default. (The scale's smoothing does more on real
//! frames, where the ground plane's scale jumps by far more than the network's noise.)
//!
//! ```
//! use cylstereo::video::{TemporalFilter, TemporalOptions};
//! use cylstereo::pano::DepthMap;
//! let frame = image::Rgb32FImage::from_pixel(64, 32, image::Rgb([0.5, 0.5, 0.5]));
//! let mut f = TemporalFilter::new(TemporalOptions::default());
//! let first = f.filter(&frame, &DepthMap::filled(64, 32, 2.0), 1.5);
//! assert!((first.data[0] - 3.0).abs() < 1e-6); // the first frame: depth × scale
//! let second = f.filter(&frame, &DepthMap::filled(64, 32, 4.0), 1.5);
//! assert!(second.data[0] < 4.0); // a still picture keeps most of the last depth
//! ```

use crate::pano::DepthMap;
use image::Rgb32FImage;

/// Columns of the guide image the colour change and the pan are measured on (1.4° a column):
/// coarse enough that sensor noise averages out over the box, fine enough to follow an object's
/// outline within a few degrees.
pub const GUIDE_WIDTH: u32 = 256;
/// Largest pan compensated between two frames, degrees (a turn of 180°/s at 30 frames/s).
pub const MAX_PAN_DEG: f64 = 6.0;

/// How strongly the filter holds on to the past.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemporalOptions {
    /// α: the weight of the last frame's disparity on a pixel whose colour did not change
    /// (0 = per-frame depth). 0.8 averages a still pixel over 9 frames. With model v2.4 on the
    /// synthetic frames of `tests/video.rs` (30 frames/s) it makes a still room's depth change
    /// 4.6× less than per frame (0.6: 2.8×) and keeps both walks within 0.5 % of per-frame
    /// abs_rel; with model v2.1 it had lagged behind a walking camera (+2.5 % in a room).
    pub depth_memory: f32,
    /// σ: the change of luma (sRGB, 0–1, on the guide) at which that weight has fallen to
    /// `e^{−1/2}` of α. 0.03 is above the guide's noise (a 8×8 box of pixels with noise of
    /// σ = 0.05 leaves 0.006) and below the change of an edge moving into the pixel.
    pub colour_sigma: f32,
    /// β: the weight of the last scale (0 = per-frame scale; 0.5 ≈ 2 frames). With model v2.4
    /// and α = 0.8 on the synthetic room walk of `tests/video.rs` 0.8 lagged (metric abs_rel
    /// +1.1 % over per-frame) and 0.5 stayed within 0.5 %: v2.4's per-frame scale is steady
    /// enough that a long memory only lags.
    pub scale_memory: f64,
}

impl Default for TemporalOptions {
    fn default() -> Self {
        Self { depth_memory: 0.8, colour_sigma: 0.03, scale_memory: 0.5 }
    }
}

impl TemporalOptions {
    /// No filtering: every frame's own depth and scale.
    pub fn off() -> Self {
        Self { depth_memory: 0.0, colour_sigma: 1.0, scale_memory: 0.0 }
    }
}

/// The state carried from frame to frame.
#[derive(Debug, Clone)]
struct Past {
    guide: Guide,
    disparity: Vec<f32>,
    log_scale: f64,
    size: (u32, u32),
}

/// A frame's luma box-averaged to [`GUIDE_WIDTH`] columns.
#[derive(Debug, Clone)]
struct Guide {
    w: usize,
    h: usize,
    luma: Vec<f32>,
}

impl Guide {
    fn new(img: &Rgb32FImage) -> Self {
        let (iw, ih) = (img.width() as usize, img.height() as usize);
        let f = (iw / GUIDE_WIDTH as usize).max(1);
        let (w, h) = (iw.div_ceil(f), ih.div_ceil(f));
        let mut sum = vec![0f32; w * h];
        let mut n = vec![0u32; w * h];
        for (x, y, p) in img.enumerate_pixels() {
            let i = (y as usize / f) * w + x as usize / f;
            // Rec. 709 luma of the sRGB values.
            sum[i] += 0.2126 * p.0[0] + 0.7152 * p.0[1] + 0.0722 * p.0[2];
            n[i] += 1;
        }
        let luma = sum.iter().zip(&n).map(|(s, &c)| s / c as f32).collect();
        Self { w, h, luma }
    }

    /// The pan from `prev` to `self` in guide columns (positive: the picture moved right).
    fn pan_from(&self, prev: &Self) -> f64 {
        let max = ((MAX_PAN_DEG / 360.0 * self.w as f64).ceil() as i64).max(1);
        let cost = |s: i64| -> f64 {
            let mut total = 0.0f64;
            for y in 0..self.h {
                let (row, prow) = (&self.luma[y * self.w..][..self.w], &prev.luma[y * self.w..][..self.w]);
                for (x, v) in row.iter().enumerate() {
                    let px = (x as i64 - s).rem_euclid(self.w as i64) as usize;
                    total += f64::from((v - prow[px]).abs());
                }
            }
            total
        };
        let costs: Vec<f64> = (-max..=max).map(cost).collect();
        let best = costs.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map_or(0, |(i, _)| i);
        let mut shift = best as f64 - max as f64;
        if best > 0 && best + 1 < costs.len() {
            let (a, b, c) = (costs[best - 1], costs[best], costs[best + 1]);
            let curvature = a - 2.0 * b + c;
            if curvature > 0.0 {
                shift += 0.5 * (a - c) / curvature;
            }
        }
        shift
    }
}

/// The filter of the module docs, fed one frame after another.
#[derive(Debug, Clone)]
pub struct TemporalFilter {
    opts: TemporalOptions,
    past: Option<Past>,
}

impl TemporalFilter {
    /// A filter with no past.
    pub fn new(opts: TemporalOptions) -> Self {
        Self { opts, past: None }
    }

    /// The smoothed scale of the last frame (metres per unit), if there was one.
    pub fn scale(&self) -> Option<f64> {
        self.past.as_ref().map(|p| p.log_scale.exp())
    }

    /// Metric depth of the next frame: its colour `image` (sRGB, any size), its relative
    /// `depth` (NaN = none) and that frame's own `scale`.
    pub fn filter(&mut self, image: &Rgb32FImage, depth: &DepthMap, scale: f64) -> DepthMap {
        let guide = Guide::new(image);
        let size = (depth.width, depth.height);
        let past = self.past.take().filter(|p| p.size == size && p.guide.w == guide.w && p.guide.h == guide.h);
        let log_scale = match &past {
            Some(p) => self.opts.scale_memory * p.log_scale + (1.0 - self.opts.scale_memory) * scale.ln(),
            None => scale.ln(),
        };
        let s = log_scale.exp() as f32;
        let mut disparity: Vec<f32> = depth.data.iter().map(|d| 1.0 / (d * s)).collect();
        if let Some(p) = &past {
            let (w, h) = (size.0 as usize, size.1 as usize);
            let pan = guide.pan_from(&p.guide);
            let shift = (pan * w as f64 / guide.w as f64).round() as i64;
            let (sx, sy) = (w as f64 / guide.w as f64, h as f64 / guide.h as f64);
            let two_sigma2 = 2.0 * self.opts.colour_sigma * self.opts.colour_sigma;
            let gshift = pan.round() as i64;
            for y in 0..h {
                let gy = ((y as f64 / sy) as usize).min(guide.h - 1);
                for x in 0..w {
                    let i = y * w + x;
                    let px = (x as i64 - shift).rem_euclid(w as i64) as usize;
                    let (q, q_prev) = (disparity[i], p.disparity[y * w + px]);
                    if !q.is_finite() || !q_prev.is_finite() {
                        continue;
                    }
                    let gx = ((x as f64 / sx) as usize).min(guide.w - 1);
                    let gpx = (gx as i64 - gshift).rem_euclid(guide.w as i64) as usize;
                    let change = guide.luma[gy * guide.w + gx] - p.guide.luma[gy * guide.w + gpx];
                    let weight = self.opts.depth_memory * (-change * change / two_sigma2).exp();
                    disparity[i] = q + weight * (q_prev - q);
                }
            }
        }
        let out = DepthMap { width: size.0, height: size.1, data: disparity.iter().map(|q| 1.0 / q).collect() };
        self.past = Some(Past { guide, disparity, log_scale, size });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noisy(w: u32, h: u32, seed: u64, shift: u32) -> Rgb32FImage {
        let mut rng = crate::rng::Rng::new(seed);
        Rgb32FImage::from_fn(w, h, |x, y| {
            let xs = (x + w - shift) % w;
            let v = 0.5 + 0.3 * ((xs as f32 / w as f32) * 12.0).sin() * ((y as f32 / h as f32) * 3.0).cos();
            let n = (rng.unit() as f32 - 0.5) * 0.1;
            image::Rgb([v + n, v + n, v + n])
        })
    }

    #[test]
    fn a_still_noisy_scene_changes_far_less_from_frame_to_frame() {
        let (w, h) = (1024, 512);
        let mut rng = crate::rng::Rng::new(7);
        let mut filt = TemporalFilter::new(TemporalOptions { depth_memory: 0.8, ..TemporalOptions::default() });
        let (mut raw_change, mut filtered_change) = (0.0f64, 0.0f64);
        let (mut last_raw, mut last_filtered): (Option<Vec<f32>>, Option<Vec<f32>>) = (None, None);
        for t in 0..30 {
            let data = (0..w * h).map(|_| 2.0 * (1.0 + 0.05 * (rng.unit() as f32 - 0.5))).collect();
            let depth = DepthMap { width: w, height: h, data };
            let out = filt.filter(&noisy(w, h, t, 0), &depth, 1.0);
            if t >= 10 {
                let diff = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| f64::from((x - y).abs())).sum::<f64>();
                raw_change += diff(&depth.data, last_raw.as_ref().unwrap());
                filtered_change += diff(&out.data, last_filtered.as_ref().unwrap());
            }
            last_raw = Some(depth.data.clone());
            last_filtered = Some(out.data);
        }
        let ratio = raw_change / filtered_change;
        assert!(ratio > 4.0, "frame-to-frame change only {ratio:.2}× lower");
    }

    #[test]
    fn a_changed_pixel_takes_the_new_depth_and_a_pan_carries_the_old_one() {
        let (w, h) = (512u32, 256u32);
        let mut filt = TemporalFilter::new(TemporalOptions::default());
        let near_left = DepthMap::from_fn(w, h, |x, _| if x < 256 { 1.0 } else { 4.0 });
        filt.filter(&noisy(w, h, 1, 0), &near_left, 1.0);
        // The picture pans right by 10 columns; the network's depth is flat 2 this frame.
        let out = filt.filter(&noisy(w, h, 2, 10), &DepthMap::filled(w, h, 2.0), 1.0);
        let at = |x: usize| out.data[128 * w as usize + x];
        // Columns 256–265 now show what was at 246–255, near: the near depth came along (without
        // the pan they would blend with the far 4 at 256–265 and stay above 2).
        assert!(at(260) < 1.5, "{}", at(260));
        // Columns 0–9 show what was at 502–511, far; unshifted they would blend with the near 1.
        assert!(at(5) > 2.2, "{}", at(5));
        // A wholly different picture: the new depth.
        let flat = Rgb32FImage::from_pixel(w, h, image::Rgb([1.0, 1.0, 1.0]));
        let out = filt.filter(&flat, &DepthMap::filled(w, h, 3.0), 1.0);
        assert!((out.data[1000] - 3.0).abs() < 1e-3, "{}", out.data[1000]);
    }

    #[test]
    fn the_scale_is_smoothed_in_log_space_and_nan_stays_nan() {
        let img = Rgb32FImage::from_pixel(64, 32, image::Rgb([0.5; 3]));
        let opts = TemporalOptions { depth_memory: 0.0, scale_memory: 0.8, ..Default::default() };
        let mut filt = TemporalFilter::new(opts);
        let mut d = DepthMap::filled(64, 32, 1.0);
        d.data[5] = f32::NAN;
        filt.filter(&img, &d, 1.0);
        let out = filt.filter(&img, &d, 2.0);
        // β = 0.8: log s̄ = 0.8·log 1 + 0.2·log 2.
        assert!((filt.scale().unwrap() - 2f64.powf(0.2)).abs() < 1e-9);
        assert!((f64::from(out.data[0]) - 2f64.powf(0.2)).abs() < 1e-5);
        assert!(out.data[5].is_nan());
        let mut off = TemporalFilter::new(TemporalOptions::off());
        off.filter(&img, &d, 1.0);
        assert_eq!(off.filter(&img, &d, 2.0).data[0], 2.0);
    }
}
