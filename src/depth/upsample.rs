//! Wrap-aware 2× bilinear upsampling of the coarse disparities inside the network.
//!
//! # The maths
//!
//! Bilinear upsampling with half-pixel centres (`align_corners = false`, SfMLearner's
//! `F.interpolate(scale_factor=2)`) samples the input at `o/2 − 1/4` for output column `o`:
//! `out[2m] = ¾·x[m] + ¼·x[m−1]` and `out[2m+1] = ¾·x[m] + ¼·x[m+1]`. An ordinary
//! implementation clamps `x[−1]` to `x[0]` and `x[W]` to `x[W−1]`; on a cylinder they are
//! `x[W−1]` and `x[0]`. [`upsample2x`] applies these two formulas along the rows (clamped: the
//! top and bottom of the cylinder are real borders) and then along the columns (wrapped, or
//! clamped without `wrap`), interleaving the even and odd outputs. Rolling the input by `r`
//! rolls the output by `2r`.
//!
//! It is written with shifts, sums and reshapes rather than burn's `interpolate`, whose
//! backward pass the GPU (cubecl) backends do not implement for bilinear mode: `train --device
//! gpu` needs every op differentiable there. The result equals `interpolate`'s (tested).

use burn::tensor::Tensor;

/// `[N, C, H, W] → [N, C, 2H, 2W]` bilinear, wrapping horizontally when `wrap`.
///
/// ```
/// use burn::tensor::{Device, Tensor, TensorData};
/// use cylstereo::depth::upsample2x;
/// let x = Tensor::<4>::from_data(TensorData::new(vec![0.0f32, 4.0], [1, 1, 1, 2]), &Device::flex());
/// let y: Vec<f32> = upsample2x(x, true).into_data().to_vec().unwrap();
/// // ¾·x[m] + ¼·(the neighbour on the side of each half-pixel), column −1 being column 1.
/// assert_eq!(y, [1.0, 1.0, 3.0, 3.0, 1.0, 1.0, 3.0, 3.0]);
/// ```
pub fn upsample2x(x: Tensor<4>, wrap: bool) -> Tensor<4> {
    let rows = upsample_axis(x, 2, false);
    upsample_axis(rows, 3, wrap)
}

/// Doubles axis `dim` (2 or 3) of `x`: output `2m` is `¾·x[m] + ¼·x[m−1]`, output `2m+1` is
/// `¾·x[m] + ¼·x[m+1]`, the neighbours beyond the ends taken from the other end (`wrap`) or
/// clamped to the end itself.
fn upsample_axis(x: Tensor<4>, dim: usize, wrap: bool) -> Tensor<4> {
    let mut dims = x.dims();
    let n = dims[dim];
    let (first, last) = (x.clone().narrow(dim, 0, 1), x.clone().narrow(dim, n - 1, 1));
    let (before, after) = if wrap { (last, first) } else { (first, last) };
    let prev = if n > 1 { Tensor::cat(vec![before, x.clone().narrow(dim, 0, n - 1)], dim) } else { before };
    let next = if n > 1 { Tensor::cat(vec![x.clone().narrow(dim, 1, n - 1), after], dim) } else { after };
    let centre = x * 0.75;
    let even = centre.clone() + prev * 0.25;
    let odd = centre + next * 0.25;
    dims[dim] = 2 * n;
    Tensor::stack::<5>(vec![even, odd], dim + 1).reshape(dims)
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

    /// The same numbers as burn's bilinear `interpolate` (half-pixel centres), which clamps at
    /// every border: without `wrap` everywhere, with `wrap` away from the seam columns.
    #[test]
    fn equals_bilinear_interpolation() {
        use burn::tensor::module::interpolate;
        use burn::tensor::ops::{InterpolateMode, InterpolateOptions};
        let (h, w) = (5, 7);
        let v: Vec<f32> = (0..2 * 3 * h * w).map(|k| ((k * 37 % 101) as f32).sin()).collect();
        let x = Tensor::<4>::from_data(TensorData::new(v, [2, 3, h, w]), &Device::flex());
        let options = InterpolateOptions::new(InterpolateMode::Bilinear)
            .with_align_corners(false)
            .with_output_size([2 * h, 2 * w]);
        let reference = interpolate(x.clone(), options).into_data().try_into_vec::<f32>().unwrap();
        for wrap in [false, true] {
            let ours = upsample2x(x.clone(), wrap).into_data().try_into_vec::<f32>().unwrap();
            assert_eq!(ours.len(), reference.len());
            for (k, (a, b)) in ours.iter().zip(&reference).enumerate() {
                let col = k % (2 * w);
                if wrap && (col == 0 || col == 2 * w - 1) {
                    continue;
                }
                assert!((a - b).abs() < 1e-6, "wrap {wrap}, element {k}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_single_row_or_column_is_copied() {
        let x = Tensor::<4>::from_data(TensorData::new(vec![2.0f32], [1, 1, 1, 1]), &Device::flex());
        for wrap in [false, true] {
            let y = upsample2x(x.clone(), wrap).into_data().try_into_vec::<f32>().unwrap();
            assert_eq!(y, [2.0; 4]);
        }
    }
}
