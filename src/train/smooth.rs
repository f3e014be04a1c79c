//! Disparity smoothness, with horizontal differences taken **across the seam** (column `W − 1`
//! against column 0) unless wrapping is off.
//!
//! - Second order (SfMLearner): `mean|∂²ₓD| + mean|∂ₓ∂ᵧD| + mean|∂ᵧ∂ₓD| + mean|∂²ᵧD|`.
//! - Image-aware first order (Monodepth2): with `D̄ = D / mean(D)`,
//!   `mean(|∂ₓD̄|·e^{−|∂ₓI|}) + mean(|∂ᵧD̄|·e^{−|∂ᵧI|})`, `|∂I|` averaged over channels.
//!
//! Differences are forward: `∂ₓf(c) = f(c + 1) − f(c)` ([`super::shift`]); at the bottom row
//! `∂ᵧ` is 0 (rows do not wrap), and without wrap so is `∂ₓ` at the last column.

use super::shift::{shift_cols, shift_rows};
use burn::tensor::Tensor;

/// Which smoothness term to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum SmoothKind {
    /// The paper's second-order smoothness of disparity.
    #[default]
    SecondOrder,
    /// Image-edge-aware first-order smoothness of mean-normalised disparity.
    EdgeAware,
}

fn dx(x: Tensor<4>, wrap: bool) -> Tensor<4> {
    shift_cols(x.clone(), 1, wrap) - x
}

fn dy(x: Tensor<4>) -> Tensor<4> {
    shift_rows(x.clone(), 1) - x
}

/// Scalar smoothness of disparity `disp` (`[B, 1, H, W]`) guided by `image` (`[B, C, H, W]`,
/// used by [`SmoothKind::EdgeAware`] only).
pub fn smoothness(kind: SmoothKind, disp: Tensor<4>, image: Tensor<4>, wrap: bool) -> Tensor<1> {
    match kind {
        SmoothKind::SecondOrder => {
            let gx = dx(disp.clone(), wrap);
            let gy = dy(disp);
            dx(gx.clone(), wrap).abs().mean()
                + dy(gx).abs().mean()
                + dx(gy.clone(), wrap).abs().mean()
                + dy(gy).abs().mean()
        }
        SmoothKind::EdgeAware => {
            let [b, _, _, _] = disp.dims();
            let mean = disp.clone().mean_dims(&[1, 2, 3]).reshape([b, 1, 1, 1]);
            let d = disp / mean;
            let wx = dx(image.clone(), wrap).abs().mean_dim(1).neg().exp();
            let wy = dy(image).abs().mean_dim(1).neg().exp();
            (dx(d.clone(), wrap).abs() * wx).mean() + (dy(d).abs() * wy).mean()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    /// A disparity ramp 0, 1, …, W−1 along x is second-order smooth except at the seam, where it
    /// jumps back: wrapping must see that jump, the no-wrap ablation must not.
    #[test]
    fn second_order_sees_the_seam_only_when_wrapping() {
        let dev = Device::flex();
        let w = 8;
        let ramp: Vec<f32> = (0..2 * w).map(|i| (i % w) as f32).collect();
        let d = Tensor::<4>::from_data(TensorData::new(ramp, [1, 1, 2, w]), &dev);
        let img = Tensor::<4>::zeros([1, 3, 2, w], &dev);
        let wrapped = smoothness(SmoothKind::SecondOrder, d.clone(), img.clone(), true).into_scalar::<f32>();
        let clamped = smoothness(SmoothKind::SecondOrder, d, img, false).into_scalar::<f32>();
        assert!(wrapped > 1.0, "{wrapped}");
        // Without wrap only the clamped last column bends the ramp: |0 − 1| at one column of 8.
        assert!((clamped - 1.0 / 8.0).abs() < 1e-6, "{clamped}");
    }

    #[test]
    fn edge_aware_is_zero_for_constant_disparity_and_drops_at_image_edges() {
        let dev = Device::flex();
        let flat = Tensor::<4>::ones([1, 1, 4, 8], &dev);
        let img = Tensor::<4>::zeros([1, 3, 4, 8], &dev);
        assert_eq!(smoothness(SmoothKind::EdgeAware, flat, img.clone(), true).into_scalar::<f32>(), 0.0);
        let step: Vec<f32> = (0..32).map(|i| if i % 8 < 4 { 1.0 } else { 2.0 }).collect();
        let d = Tensor::<4>::from_data(TensorData::new(step.clone(), [1, 1, 4, 8]), &dev);
        let edge = Tensor::<4>::from_data(TensorData::new(step, [1, 1, 4, 8]), &dev).repeat_dim(1, 3) * 5.0;
        let plain = smoothness(SmoothKind::EdgeAware, d.clone(), img, true).into_scalar::<f32>();
        let guided = smoothness(SmoothKind::EdgeAware, d, edge, true).into_scalar::<f32>();
        assert!(guided < 0.1 * plain, "{guided} vs {plain}");
    }
}
