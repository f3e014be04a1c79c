//! Wrap-aware 2× up-convolution ([`WrapUpConv2d`]): DispNet's transposed convolution with kernel
//! 3, stride 2, padding 1, output padding 1.
//!
//! # The maths
//!
//! A transposed convolution (kernel `w[0..3]`, stride 2, padding 1) writes output column `o` as
//! `Σ_i x[i]·w[o + 1 − 2i]`, so
//! - even columns `o = 2m` read only `x[m]` (tap 1);
//! - odd columns `o = 2m + 1` read `x[m]` (tap 2) and `x[m + 1]` (tap 0).
//!
//! The last odd column, `2W − 1`, needs `x[W]`, which an ordinary CNN (SfMLearner's code
//! included) takes as zero. On a cylinder `x[W] = x[0]`: [`WrapUpConv2d`] appends column 0 on
//! the right ([`wrap_pad_w`]`(x, 0, 1)`), runs the transposed convolution with horizontal output
//! padding 0 (width `2(W+1) − 1 = 2W + 1`) and keeps columns `0 … 2W−1`; the dropped column
//! `2W` would duplicate column 0. Vertically it is the ordinary `padding 1, output padding 1`
//! (`H → 2H`, zeros beyond the edges). Rolling the input by `r` rolls the output by `2r`.

use super::profile::{Op, OpProfile};
use super::wrap::wrap_pad_w;
use burn::module::Module;
use burn::nn::conv::{ConvTranspose2d, ConvTranspose2dConfig};
use burn::tensor::module::conv_transpose2d;
use burn::tensor::ops::ConvTransposeOptions;
use burn::tensor::{Device, Tensor};

/// Kernel of DispNet's up-convolutions; the wrap maths above is written for it.
const KERNEL: usize = 3;

/// Configuration of a [`WrapUpConv2d`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WrapUpConv2dConfig {
    /// `[in, out]` channels.
    pub channels: [usize; 2],
    /// Wrap horizontally (`false`: zero padding, the ablation).
    pub wrap: bool,
}

impl WrapUpConv2dConfig {
    /// Builds the layer (burn's default initialisation for transposed convolutions).
    pub fn init(&self, device: &Device) -> WrapUpConv2d {
        let conv = ConvTranspose2dConfig::new(self.channels, [KERNEL, KERNEL])
            .with_stride([2, 2])
            .with_padding([1, 1])
            .with_padding_out([1, 1])
            .init(device);
        WrapUpConv2d { conv, wrap: self.wrap }
    }
}

/// 2× transposed convolution, `[N, C, H, W] → [N, C', 2H, 2W]`, wrapping horizontally.
#[derive(Module, Debug)]
pub struct WrapUpConv2d {
    /// Weights `[in, out, 3, 3]` and bias `[out]`.
    pub conv: ConvTranspose2d,
    /// Wrap horizontally.
    pub wrap: bool,
}

impl WrapUpConv2d {
    /// Applies the up-convolution.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        self.forward_profiled(x, &mut OpProfile::disabled())
    }

    /// [`Self::forward`], charging padding and convolution time to `profile`.
    pub fn forward_profiled(&self, x: Tensor<4>, profile: &mut OpProfile) -> Tensor<4> {
        let w = x.dims()[3];
        let weight = self.conv.weight.val();
        let bias = self.conv.bias.as_ref().map(|b| b.val());
        if self.wrap {
            let x = profile.time(Op::Pad, || wrap_pad_w(x, 0, 1));
            let options = ConvTransposeOptions::new([2, 2], [1, 1], [1, 0], [1, 1], 1);
            profile.time(Op::UpConv, || conv_transpose2d(x, weight, bias, options).narrow(3, 0, 2 * w))
        } else {
            let options = ConvTransposeOptions::new([2, 2], [1, 1], [1, 1], [1, 1], 1);
            profile.time(Op::UpConv, || conv_transpose2d(x, weight, bias, options))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    fn max_abs_diff(a: Tensor<4>, b: Tensor<4>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    #[test]
    fn doubles_the_size_and_commutes_with_rolls() {
        let dev = Device::flex();
        let up = WrapUpConv2dConfig { channels: [2, 3], wrap: true }.init(&dev);
        let x = Tensor::<4>::random([1, 2, 3, 8], Distribution::Normal(0.0, 1.0), &dev);
        let y = up.forward(x.clone());
        assert_eq!(y.dims(), [1, 3, 6, 16]);
        let d = max_abs_diff(up.forward(x.roll_dim(3, 3)), y.roll_dim(6, 3));
        assert!(d < 1e-5, "roll mismatch {d}");
    }

    #[test]
    fn differs_from_zero_padding_only_in_the_last_column() {
        let dev = Device::flex();
        let wrapped = WrapUpConv2dConfig { channels: [2, 3], wrap: true }.init(&dev);
        let zero = WrapUpConv2d { conv: wrapped.conv.clone(), wrap: false };
        let x = Tensor::<4>::random([1, 2, 3, 8], Distribution::Normal(0.0, 1.0), &dev);
        let (a, b) = (wrapped.forward(x.clone()), zero.forward(x));
        assert_eq!(a.dims(), b.dims());
        assert!(max_abs_diff(a.clone().narrow(3, 0, 15), b.clone().narrow(3, 0, 15)) < 1e-5);
        assert!(max_abs_diff(a.narrow(3, 15, 1), b.narrow(3, 15, 1)) > 1e-4);
    }
}
