//! Wrap-aware 2× bilinear upsampling of the coarse disparities inside the network.
//!
//! # The maths
//!
//! Bilinear upsampling with half-pixel centres (`align_corners = false`, SfMLearner's
//! `F.interpolate(scale_factor=2)`) samples the input at `o/2 − 1/4` for output column `o`:
//! `out[2m] = ¾·x[m] + ¼·x[m−1]` and `out[2m+1] = ¾·x[m] + ¼·x[m+1]`. An ordinary
//! implementation clamps `x[−1]` to `x[0]` and `x[W]` to `x[W−1]`; on a cylinder they are
//! `x[W−1]` and `x[0]`. [`upsample2x`] pads one wrapped column on each side
//! ([`wrap_pad_w`]`(x, 1, 1)`, width `W+2`), upsamples that to `2(W+2)` (padded column `m+1` is
//! input column `m`, so output column `o` of the result is column `o + 2` of the padded output)
//! and keeps columns `2 … 2W+1`. Rows are clamped at the top and bottom, as in the original.
//! Rolling the input by `r` rolls the output by `2r`.

use super::wrap::wrap_pad_w;
use burn::tensor::Tensor;
use burn::tensor::module::interpolate;
use burn::tensor::ops::{InterpolateMode, InterpolateOptions};

/// `[N, C, H, W] → [N, C, 2H, 2W]` bilinear, wrapping horizontally when `wrap`.
pub fn upsample2x(x: Tensor<4>, wrap: bool) -> Tensor<4> {
    let [_, _, h, w] = x.dims();
    let options = |width| {
        InterpolateOptions::new(InterpolateMode::Bilinear).with_align_corners(false).with_output_size([2 * h, width])
    };
    if wrap {
        interpolate(wrap_pad_w(x, 1, 1), options(2 * (w + 2))).narrow(3, 2, 2 * w)
    } else {
        interpolate(x, options(2 * w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    #[test]
    fn wraps_the_seam_columns() {
        let x = Tensor::<4>::from_data(TensorData::new(vec![0.0f32, 4., 8., 12.], [1, 1, 1, 4]), &Device::flex());
        let y = upsample2x(x.clone(), true).into_data().try_into_vec::<f32>().unwrap();
        // out[0] = ¾·x[0] + ¼·x[3] = 3, out[7] = ¾·x[3] + ¼·x[0] = 9.
        let expect = [3.0, 1.0, 3.0, 5.0, 7.0, 9.0, 11.0, 9.0];
        for (a, b) in y.iter().zip(expect) {
            assert!((a - b).abs() < 1e-5, "{y:?}");
        }
        let clamped = upsample2x(x, false).into_data().try_into_vec::<f32>().unwrap();
        assert!((clamped[0] - 0.0).abs() < 1e-5 && (clamped[7] - 12.0).abs() < 1e-5, "{clamped:?}");
    }
}
