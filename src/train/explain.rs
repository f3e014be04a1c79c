//! SfMLearner's explainability regulariser: the mask `E ∈ (0, 1)` is pulled towards 1 (every
//! pixel explained) by the cross-entropy `−mean log E`, so it can only drop where the warp
//! cannot explain the target.

use burn::tensor::Tensor;

/// Masks are clamped to at least this before `log` so a saturated sigmoid gives a finite loss.
const MIN_MASK: f64 = 1e-6;

/// `−mean log E` of an explainability mask `[B, N, H, W]`.
pub fn explain_reg(mask: Tensor<4>) -> Tensor<1> {
    mask.clamp_min(MIN_MASK).log().mean().neg()
}
