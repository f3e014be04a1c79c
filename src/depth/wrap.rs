//! Horizontal wrap padding and the wrap-aware convolution [`WrapConv2d`].
//!
//! A cylindrical panorama is periodic in x: column `W` *is* column `0`. Every convolution of the
//! network therefore pads **horizontally with columns from the opposite edge** and **vertically
//! with zeros** (the top and bottom of the cylinder are real borders).
//!
//! # The maths
//!
//! For an `[N, C, H, W]` tensor, [`wrap_pad_w`]`(x, l, r)` is the `[N, C, H, l + W + r]` tensor
//! whose column `c` is `x[(c − l) mod W]`: the `l` columns `W−l … W−1` go on the left, the `r`
//! columns `0 … r−1` on the right.
//!
//! A convolution with odd kernel `k`, `p = (k−1)/2`, stride `s ∈ {1, 2}` computes output column
//! `j` from input columns `s·j − p … s·j + p` (mod `W`). [`WrapConv2d`] pads
//! - stride 1: `l = r = p` (output width `W`);
//! - stride 2: `l = p`, `r = p − 1` — the last output column `W/2 − 1` reaches at most column
//!   `W − 2 + p`, so a `p`-th right column would never be read (output width `W/2`, `W` even);
//!
//! and then runs the convolution with horizontal padding 0 and vertical zero padding `p` (done by
//! the convolution itself, so no vertical copy is made). Layers with at most
//! [`IM2COL_MAX_PIXELS`] output pixels run as one matrix product instead
//! ([`super::im2col`]), which needs the vertical padding as a copy (small at those sizes).
//!
//! **Roll commutation.** Let `R_r` roll columns by `r` (`(R_r x)[c] = x[(c − r) mod W]`). Because
//! every output column is a function of input columns taken modulo `W`, a stride-`s` layer `f`
//! satisfies `f(R_r x) = R_{r/s} f(x)` whenever `s` divides `r`. The network chains seven stride-2
//! stages, so rolling its input by `k` columns, `k` a multiple of the total stride `2⁷ = 128`,
//! rolls each output at scale `1/σ` by exactly `k/σ` columns. With zero padding (`wrap = false`,
//! the `--no-wrap` ablation) this only holds away from the seam.

use super::im2col::{IM2COL_MAX_PIXELS, conv2d_im2col};
use super::profile::{Op, OpProfile};
use burn::module::Module;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::tensor::module::conv2d;
use burn::tensor::ops::{ConvOptions, PadMode};
use burn::tensor::{Device, Tensor};

/// Pads the last (width) axis of an `[N, C, H, W]` tensor circularly: `left` columns copied from
/// the right edge, `right` columns from the left edge. One copy of the tensor; differentiable.
///
/// # Panics
/// If `left` or `right` exceeds the width (a programming error: layer sizes are checked when the
/// network input is).
pub fn wrap_pad_w(x: Tensor<4>, left: usize, right: usize) -> Tensor<4> {
    if left == 0 && right == 0 {
        return x;
    }
    let w = x.dims()[3];
    assert!(left <= w && right <= w, "wrap padding {left}+{right} wider than the tensor ({w})");
    let mut parts = Vec::with_capacity(3);
    if left > 0 {
        parts.push(x.clone().narrow(3, w - left, left));
    }
    if right > 0 {
        parts.push(x.clone());
        parts.push(x.narrow(3, 0, right));
    } else {
        parts.push(x);
    }
    Tensor::cat(parts, 3)
}

/// Horizontal `(left, right)` padding for a kernel `k` (odd) and stride `s` (1 or 2) so that the
/// output is `W / s` wide and rolls commute (see the module docs).
pub fn wrap_padding(kernel: usize, stride: usize) -> (usize, usize) {
    let p = (kernel - 1) / 2;
    match stride {
        1 => (p, p),
        _ => (p, p.saturating_sub(1)),
    }
}

/// Configuration of a [`WrapConv2d`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WrapConv2dConfig {
    /// `[in, out]` channels.
    pub channels: [usize; 2],
    /// Square kernel size (odd).
    pub kernel: usize,
    /// Stride in both directions (1 or 2).
    pub stride: usize,
    /// Wrap horizontally (`true`) or zero-pad like an ordinary CNN (`false`, the ablation).
    pub wrap: bool,
}

impl WrapConv2dConfig {
    /// A stride-1 configuration.
    pub fn new(channels: [usize; 2], kernel: usize, wrap: bool) -> Self {
        Self { channels, kernel, stride: 1, wrap }
    }

    /// The same configuration with stride `stride`.
    pub fn with_stride(self, stride: usize) -> Self {
        Self { stride, ..self }
    }

    /// Builds the layer (Kaiming-uniform weights, burn's default for convolutions).
    ///
    /// # Panics
    /// On an even kernel or a stride other than 1 or 2 (the network only builds valid layers).
    pub fn init(&self, device: &Device) -> WrapConv2d {
        assert!(self.kernel % 2 == 1, "wrap convolutions need an odd kernel");
        assert!(matches!(self.stride, 1 | 2), "wrap convolutions support stride 1 or 2");
        let conv = Conv2dConfig::new(self.channels, [self.kernel, self.kernel])
            .with_stride([self.stride, self.stride])
            .with_padding(PaddingConfig2d::Valid)
            .init(device);
        WrapConv2d { conv, wrap: self.wrap }
    }
}

/// A 2-D convolution that pads horizontally by wrapping and vertically with zeros (or, with
/// `wrap = false`, zero-pads both ways). Output size `⌈H/s⌉ × W/s`.
#[derive(Module, Debug)]
pub struct WrapConv2d {
    /// Weights `[out, in, k, k]` and bias `[out]`; its own padding is unused.
    pub conv: Conv2d,
    /// Wrap horizontally.
    pub wrap: bool,
}

impl WrapConv2d {
    /// Applies the convolution to `[N, C, H, W]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        self.forward_profiled(x, &mut OpProfile::disabled())
    }

    /// [`Self::forward`], charging padding and convolution time to `profile`.
    pub fn forward_profiled(&self, x: Tensor<4>, profile: &mut OpProfile) -> Tensor<4> {
        let k = self.conv.kernel_size[0];
        let s = self.conv.stride[0];
        let p = (k - 1) / 2;
        let [_, _, h, w] = x.dims();
        let (x, horizontal) = if self.wrap {
            let (l, r) = wrap_padding(k, s);
            (profile.time(Op::Pad, || wrap_pad_w(x, l, r)), (0, 0))
        } else {
            (x, (p, p))
        };
        let weight = self.conv.weight.val();
        let bias = self.conv.bias.as_ref().map(|b| b.val());
        if h.div_ceil(s) * w.div_ceil(s) <= IM2COL_MAX_PIXELS {
            let x = profile.time(Op::Pad, || x.pad([(p, p), horizontal], PadMode::Constant(0.0)));
            return profile.time(Op::Conv, || conv2d_im2col(x, weight, bias, s));
        }
        let options = ConvOptions::new_with_padding([s, s], [(p, p), horizontal], [1, 1], 1);
        profile.time(Op::Conv, || conv2d(x, weight, bias, options))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Distribution, TensorData};

    fn device() -> Device {
        Device::flex()
    }

    fn max_abs_diff(a: Tensor<4>, b: Tensor<4>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    #[test]
    fn wrap_pad_takes_columns_from_the_opposite_edge() {
        let x = Tensor::<4>::from_data(TensorData::new(vec![0.0f32, 1., 2., 3., 4.], [1, 1, 1, 5]), &device());
        let y = wrap_pad_w(x, 2, 1).into_data().try_into_vec::<f32>().unwrap();
        assert_eq!(y, vec![3., 4., 0., 1., 2., 3., 4., 0.]);
    }

    #[test]
    fn wrap_pad_is_differentiable() {
        let dev = device().autodiff();
        let x = Tensor::<4>::ones([1, 1, 1, 4], &dev).require_grad();
        let g = wrap_pad_w(x.clone(), 1, 1).sum().backward();
        // Columns 0 and 3 appear twice in the padded tensor, 1 and 2 once.
        let grad = x.grad(&g).unwrap().into_data().try_into_vec::<f32>().unwrap();
        assert_eq!(grad, vec![2., 1., 1., 2.]);
    }

    #[test]
    fn strided_wrap_conv_commutes_with_even_rolls() {
        for (k, s) in [(7, 2), (5, 2), (3, 2), (3, 1)] {
            let layer = WrapConv2dConfig::new([2, 3], k, true).with_stride(s).init(&device());
            let x = Tensor::<4>::random([1, 2, 6, 16], Distribution::Normal(0.0, 1.0), &device());
            let y = layer.forward(x.clone());
            assert_eq!(y.dims(), [1, 3, 6usize.div_ceil(s), 16 / s]);
            let y_rolled = layer.forward(x.roll_dim(4, 3));
            let d = max_abs_diff(y_rolled, y.roll_dim((4 / s) as i64, 3));
            assert!(d < 1e-5, "k={k} s={s}: roll mismatch {d}");
        }
    }

    #[test]
    fn zero_padded_conv_breaks_roll_commutation_at_the_seam() {
        let layer = WrapConv2dConfig::new([2, 3], 3, false).init(&device());
        let x = Tensor::<4>::random([1, 2, 6, 16], Distribution::Normal(0.0, 1.0), &device());
        let d = max_abs_diff(layer.forward(x.clone().roll_dim(4, 3)), layer.forward(x).roll_dim(4, 3));
        assert!(d > 1e-3, "zero padding unexpectedly commuted with a roll ({d})");
    }

    #[test]
    fn wrap_conv_matches_zero_padding_away_from_the_seam() {
        let wrapped = WrapConv2dConfig::new([2, 3], 5, true).with_stride(2).init(&device());
        let zero = WrapConv2d { conv: wrapped.conv.clone(), wrap: false };
        let x = Tensor::<4>::random([1, 2, 8, 16], Distribution::Normal(0.0, 1.0), &device());
        let a = wrapped.forward(x.clone()).narrow(3, 1, 6);
        let b = zero.forward(x).narrow(3, 1, 6);
        assert!(max_abs_diff(a, b) < 1e-5);
    }
}
