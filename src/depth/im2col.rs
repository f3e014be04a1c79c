//! Convolution as one matrix product (im2col), used by [`super::WrapConv2d`] for layers with few
//! output pixels.
//!
//! # The maths
//!
//! For a padded input `x` `[N, C, H, W]`, kernel `w` `[O, C, k, k]`, stride `s`, the output is
//! `y[n, o, i, j] = b[o] + Σ_{c, u, v} w[o, c, u, v]·x[n, c, s·i + u, s·j + v]`. Stacking the `k²`
//! strided views `x[:, :, u :: s, v :: s]` (each `[N, C, H', W']`) along a new axis after `C`
//! gives columns `[N, C·k², H'·W']` whose row index `c·k² + u·k + v` matches `w` flattened to
//! `[O, C·k²]` in its natural layout, so `y = w_flat · cols + b` is one matrix product.
//!
//! burn's flex backend parallelises its own convolution over 512-pixel output tiles; a layer
//! with at most that many output pixels runs as a single tile on one thread plus a
//! re-layout of its weights on every call. Deep DispNet layers (hundreds of channels, a few
//! hundred pixels) are exactly that case; as one matrix product they parallelise over output
//! channels instead (1.1–3.6× faster per layer on 2 threads, `benches/depth.rs` shows the
//! effect on the whole network). The result is the same convolution up to float rounding, and
//! everything is differentiable.

use burn::tensor::{Tensor, s};

/// Output pixels (`H'·W'`) up to which [`super::WrapConv2d`] uses [`conv2d_im2col`]: flex's
/// output tile size, below which its convolution cannot split work across threads.
pub const IM2COL_MAX_PIXELS: usize = 512;

/// Convolution of an already padded `x` (no further padding) with `weight` `[O, C, k, k]`,
/// optional `bias` `[O]` and stride `stride`, as one matrix product.
pub fn conv2d_im2col(x: Tensor<4>, weight: Tensor<4>, bias: Option<Tensor<1>>, stride: usize) -> Tensor<4> {
    let [o, c, k, _] = weight.dims();
    let [n, _, h, w] = x.dims();
    let (ho, wo) = ((h - k) / stride + 1, (w - k) / stride + 1);
    let (rows, cols) = (stride * (ho - 1) + 1, stride * (wo - 1) + 1);
    let mut taps = Vec::with_capacity(k * k);
    for u in 0..k {
        for v in 0..k {
            taps.push(x.clone().slice(s![.., .., u..u + rows;stride, v..v + cols;stride]));
        }
    }
    let columns: Tensor<5> = Tensor::stack(taps, 2);
    let columns = columns.reshape([n, c * k * k, ho * wo]);
    let mut y = weight.reshape([1, o, c * k * k]).matmul(columns);
    if let Some(b) = bias {
        y = y + b.reshape([1, o, 1]);
    }
    y.reshape([n, o, ho, wo])
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::module::conv2d;
    use burn::tensor::ops::ConvOptions;
    use burn::tensor::{Device, Distribution};

    fn max_abs_diff<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    #[test]
    fn matches_burn_convolution() {
        let dev = Device::flex();
        for (k, s) in [(3, 1), (3, 2), (5, 2), (7, 1)] {
            let x = Tensor::<4>::random([2, 3, 9, 12], Distribution::Normal(0.0, 1.0), &dev);
            let w = Tensor::<4>::random([4, 3, k, k], Distribution::Normal(0.0, 1.0), &dev);
            let b = Tensor::<1>::random([4], Distribution::Normal(0.0, 1.0), &dev);
            let reference = conv2d(x.clone(), w.clone(), Some(b.clone()), ConvOptions::new([s, s], [0, 0], [1, 1], 1));
            let ours = conv2d_im2col(x, w, Some(b), s);
            assert_eq!(ours.dims(), reference.dims());
            assert!(max_abs_diff(ours, reference) < 1e-4, "k={k} s={s}");
        }
    }

    #[test]
    fn gradients_match_burn_convolution() {
        let dev = Device::flex().autodiff();
        let x = Tensor::<4>::random([1, 3, 7, 10], Distribution::Normal(0.0, 1.0), &dev).require_grad();
        let w = Tensor::<4>::random([2, 3, 3, 3], Distribution::Normal(0.0, 1.0), &dev).require_grad();
        let g_ref = conv2d(x.clone(), w.clone(), None, ConvOptions::new([2, 2], [0, 0], [1, 1], 1)).sum().backward();
        let g = conv2d_im2col(x.clone(), w.clone(), None, 2).sum().backward();
        assert!(max_abs_diff(x.grad(&g).unwrap(), x.grad(&g_ref).unwrap()) < 1e-4);
        assert!(max_abs_diff(w.grad(&g).unwrap(), w.grad(&g_ref).unwrap()) < 1e-4);
    }
}
