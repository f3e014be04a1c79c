//! Per-pixel photometric error between a warped source and the target.
//!
//! L1: `e = mean_c |I_w − I_t|`. With the SSIM mix (Monodepth): `e = α·(1 − SSIM)/2 +
//! (1 − α)·L1`, `α =` [`SSIM_WEIGHT`], SSIM averaged over channels.

use super::ssim::ssim;
use burn::tensor::Tensor;

/// Weight of the SSIM term in the mix (Godard et al. 2017, 2019).
pub const SSIM_WEIGHT: f64 = 0.85;

/// Per-pixel error `[B, 1, H, W]` of `warped` against `target` (`[B, C, H, W]` each).
pub fn photo_error(warped: Tensor<4>, target: Tensor<4>, use_ssim: bool, wrap: bool) -> Tensor<4> {
    let l1 = (warped.clone() - target.clone()).abs().mean_dim(1);
    if !use_ssim {
        return l1;
    }
    let dssim = ((ssim(warped, target, wrap).neg() + 1.0) * 0.5).clamp(0.0, 1.0).mean_dim(1);
    dssim * SSIM_WEIGHT + l1 * (1.0 - SSIM_WEIGHT)
}
