//! Edge-aware upsampling of the network's disparity back to any panorama camera: joint
//! bilateral upsampling (Kopf et al. 2007) guided by the full-resolution image.
//!
//! # The maths
//!
//! The network gives disparity `D` on its cylinder (`w×h` pixels) together with the colour it
//! saw there, `G` (the input reprojected to that cylinder). For each target pixel `p` of any
//! [`PanoCamera`] with colour `I_p`, its viewing direction lands at continuous cylinder
//! coordinates `(u, v)`. Then
//!
//! `D̂(p) = Σ_q D_q·s(q)·r(q) / Σ_q s(q)·r(q)`, over the `(2R+1)²` cylinder pixels `q` around
//! `(u, v)` (columns wrapped modulo `w`, rows clamped to the image), with
//! `s(q) = exp(−|q − (u,v)|² / 2σ_s²)` (σ_s in cylinder pixels) and
//! `r(q) = exp(−|I_p − G_q|² / 2σ_r²)` (sRGB distance).
//!
//! The range exponent is capped at [`MAX_RANGE_EXPONENT`], so a pixel whose colour matches no
//! neighbour falls back to spatial weights instead of `0/0`.
//!
//! The range term keeps a target pixel from taking disparity across a colour edge, so depth
//! boundaries follow the full-resolution image. Target pixels whose direction falls outside the
//! cylinder's band (`|h| > h_max`) get NaN.

use crate::camera::{Cylinder, PanoCamera};
use crate::pano::DepthMap;
use image::Rgb32FImage;
use rayon::prelude::*;

/// Cap on `|I_p − G_q|²/2σ_r²`: `e^−30 ≈ 10⁻¹³` is negligible beside any matching neighbour yet,
/// times the smallest spatial weight in the window, still far above `f32` underflow (10⁻³⁸).
pub const MAX_RANGE_EXPONENT: f32 = 30.0;

/// Joint bilateral upsampling parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidedConfig {
    /// Window half-size `R` in cylinder pixels.
    pub radius: i64,
    /// Spatial σ_s in cylinder pixels.
    pub sigma_space: f32,
    /// Range σ_r in sRGB units (`[0, 1]` per channel).
    pub sigma_range: f32,
}

impl Default for GuidedConfig {
    /// `R = 2`, `σ_s = 1`: the window covers ±2σ_s, past which the spatial weight is below
    /// e⁻² ≈ 0.14 of the centre's. `σ_r = 0.1`: a colour step of 0.25 (a clear edge in 8-bit
    /// sRGB) weighs e^(−3.1) ≈ 0.04 of a same-colour neighbour.
    fn default() -> Self {
        Self { radius: 2, sigma_space: 1.0, sigma_range: 0.1 }
    }
}

/// Upsamples `disp` (on `net`, with its guide colour `net_guide`) to camera `target` guided by
/// `guide` (the panorama in `target`'s projection and size). Returns a `target`-sized map, NaN
/// outside the cylinder's band.
pub fn guided_upsample(
    disp: &[f32],
    net: &Cylinder,
    net_guide: &Rgb32FImage,
    guide: &Rgb32FImage,
    target: &PanoCamera,
    config: &GuidedConfig,
) -> DepthMap {
    let (tw, th) = target.size();
    let (nw, nh) = (i64::from(net.width), i64::from(net.height));
    assert_eq!(disp.len() as i64, nw * nh, "disparity does not match the network cylinder");
    let mut out = DepthMap::filled(tw, th, f32::NAN);
    let inv_2ss = 1.0 / (2.0 * config.sigma_space * config.sigma_space);
    let inv_2sr = 1.0 / (2.0 * config.sigma_range * config.sigma_range);
    out.data.par_chunks_mut(tw as usize).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let dir = target.direction(x as f64, y as f64);
            let Some((u, v, _)) = net.project(dir) else { continue };
            if !net.row_inside(v) {
                continue;
            }
            let ip = guide.get_pixel(x as u32, y as u32).0;
            let (u, v) = (u as f32, v as f32);
            let (cu, cv) = (u.round() as i64, v.round() as i64);
            let (mut num, mut den) = (0.0f32, 0.0f32);
            for qy in (cv - config.radius).max(0)..=(cv + config.radius).min(nh - 1) {
                for dx in -config.radius..=config.radius {
                    let qx = cu + dx;
                    let (du, dv) = (qx as f32 - u, qy as f32 - v);
                    let qx = qx.rem_euclid(nw);
                    let g = net_guide.get_pixel(qx as u32, qy as u32).0;
                    let dc = (ip[0] - g[0]).powi(2) + (ip[1] - g[1]).powi(2) + (ip[2] - g[2]).powi(2);
                    let wgt = (-(du * du + dv * dv) * inv_2ss - (dc * inv_2sr).min(MAX_RANGE_EXPONENT)).exp();
                    num += wgt * disp[(qy * nw + qx) as usize];
                    den += wgt;
                }
            }
            *px = num / den;
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Cylinder;

    /// A disparity step at net column 16 of 32 and a black/white guide edge at the same place;
    /// the target is the same cylinder at 4× the resolution.
    fn step(config: &GuidedConfig) -> DepthMap {
        let net = Cylinder::new(32, 8, 1.0).unwrap();
        let target = PanoCamera::Cylinder(Cylinder::new(128, 32, 1.0).unwrap());
        let disp: Vec<f32> = (0..8 * 32).map(|i| if i % 32 < 16 { 1.0 } else { 5.0 }).collect();
        let colour = |x: u32, edge: u32| if x < edge { image::Rgb([0.0; 3]) } else { image::Rgb([1.0; 3]) };
        let net_guide = Rgb32FImage::from_fn(32, 8, |x, _| colour(x, 16));
        let guide = Rgb32FImage::from_fn(128, 32, |x, _| colour(x, 64));
        guided_upsample(&disp, &net, &net_guide, &guide, &target, config)
    }

    #[test]
    fn depth_edges_follow_the_guide_image() {
        let out = step(&GuidedConfig::default());
        for x in [62, 63] {
            assert!((out.get(x, 16) - 1.0).abs() < 0.05, "x={x}: {}", out.get(x, 16));
        }
        for x in [64, 65] {
            assert!((out.get(x, 16) - 5.0).abs() < 0.05, "x={x}: {}", out.get(x, 16));
        }
        // Without the range term the same pixels blur across the edge.
        let blurred = step(&GuidedConfig { sigma_range: 1e3, ..GuidedConfig::default() });
        assert!(blurred.get(63, 16) > 1.5 && blurred.get(64, 16) < 4.5);
    }

    #[test]
    fn wraps_across_the_seam() {
        // Spatial weights only: target column 0 neighbours net columns 30 and 31 (disparity 5)
        // across the seam, as well as columns 0–2 (disparity 1).
        let out = step(&GuidedConfig { sigma_range: 1e3, ..GuidedConfig::default() });
        assert!(out.get(0, 16) > 1.2, "{}", out.get(0, 16));
        assert!(out.get(127, 16) < 4.8, "{}", out.get(127, 16));
    }
}
