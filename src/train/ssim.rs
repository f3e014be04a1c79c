//! Structural similarity on 3×3 windows (Monodepth's variant), windows wrapping across the seam.
//!
//! `SSIM = (2μₓμᵧ + C₁)(2σₓᵧ + C₂) / ((μₓ² + μᵧ² + C₁)(σₓ² + σᵧ² + C₂))` with means, variances
//! and covariance over 3×3 box windows ([`super::shift::box3`]), `C₁ = 0.01²`, `C₂ = 0.03²`
//! (the standard constants for signals in `[0, 1]`).

use super::shift::box3;
use burn::tensor::Tensor;

/// Stabiliser of the luminance term, `(0.01·L)²` for dynamic range `L = 1`.
const C1: f64 = 0.01 * 0.01;
/// Stabiliser of the contrast term, `(0.03·L)²`.
const C2: f64 = 0.03 * 0.03;

/// Per-pixel SSIM of two `[B, C, H, W]` images in `[0, 1]`, in `[−1, 1]`.
pub fn ssim(x: Tensor<4>, y: Tensor<4>, wrap: bool) -> Tensor<4> {
    let mx = box3(x.clone(), wrap);
    let my = box3(y.clone(), wrap);
    let sxx = box3(x.clone().square(), wrap) - mx.clone().square();
    let syy = box3(y.clone().square(), wrap) - my.clone().square();
    let sxy = box3(x * y, wrap) - mx.clone() * my.clone();
    let num = (mx.clone() * my.clone() * 2.0 + C1) * (sxy * 2.0 + C2);
    let den = (mx.square() + my.square() + C1) * (sxx + syy + C2);
    num / den
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, Distribution};

    #[test]
    fn identical_images_score_one_and_noise_scores_less() {
        let dev = Device::flex();
        let a = Tensor::<4>::random([1, 3, 8, 16], Distribution::Uniform(0.0, 1.0), &dev);
        let b = Tensor::<4>::random([1, 3, 8, 16], Distribution::Uniform(0.0, 1.0), &dev);
        let same = ssim(a.clone(), a.clone(), true).min().into_scalar::<f32>();
        assert!((same - 1.0).abs() < 1e-4, "{same}");
        let diff = ssim(a, b, true).mean().into_scalar::<f32>();
        assert!(diff < 0.5, "{diff}");
    }
}
