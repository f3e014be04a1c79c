//! One-pixel shifts of `[B, C, H, W]` maps, the building block of the finite differences and
//! box filters of the losses. Columns wrap around the seam (column `W` is column 0) unless
//! `wrap` is off (the `--no-wrap` ablation), where the edge column is repeated instead; rows
//! always repeat the edge row (top and bottom are real borders).

use burn::tensor::Tensor;

/// `out[.., c] = x[.., c + k]` for `k = ±1`, column index taken mod `W` (`wrap`) or clamped.
pub fn shift_cols(x: Tensor<4>, k: i64, wrap: bool) -> Tensor<4> {
    let w = x.dims()[3];
    if wrap {
        return x.roll_dim(-k, 3);
    }
    match k {
        1 => Tensor::cat(vec![x.clone().narrow(3, 1, w - 1), x.narrow(3, w - 1, 1)], 3),
        -1 => Tensor::cat(vec![x.clone().narrow(3, 0, 1), x.narrow(3, 0, w - 1)], 3),
        _ => panic!("shift_cols: k must be ±1"),
    }
}

/// `out[.., r, ..] = x[.., r + k, ..]` for `k = ±1`, row index clamped to the image.
pub fn shift_rows(x: Tensor<4>, k: i64) -> Tensor<4> {
    let h = x.dims()[2];
    if h == 1 {
        return x;
    }
    match k {
        1 => Tensor::cat(vec![x.clone().narrow(2, 1, h - 1), x.narrow(2, h - 1, 1)], 2),
        -1 => Tensor::cat(vec![x.clone().narrow(2, 0, 1), x.narrow(2, 0, h - 1)], 2),
        _ => panic!("shift_rows: k must be ±1"),
    }
}

/// 3×3 box mean (separable), wrapping or clamping horizontally as [`shift_cols`].
pub fn box3(x: Tensor<4>, wrap: bool) -> Tensor<4> {
    let h = (shift_cols(x.clone(), -1, wrap) + x.clone() + shift_cols(x, 1, wrap)) / 3.0;
    (shift_rows(h.clone(), -1) + h.clone() + shift_rows(h, 1)) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn row(v: Vec<f32>) -> Tensor<4> {
        let n = v.len();
        Tensor::from_data(TensorData::new(v, [1, 1, 1, n]), &Device::flex())
    }

    #[test]
    fn columns_wrap_or_clamp() {
        let get = |t: Tensor<4>| t.into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(get(shift_cols(row(vec![0.0, 1.0, 2.0]), 1, true)), vec![1.0, 2.0, 0.0]);
        assert_eq!(get(shift_cols(row(vec![0.0, 1.0, 2.0]), -1, true)), vec![2.0, 0.0, 1.0]);
        assert_eq!(get(shift_cols(row(vec![0.0, 1.0, 2.0]), 1, false)), vec![1.0, 2.0, 2.0]);
        assert_eq!(get(shift_cols(row(vec![0.0, 1.0, 2.0]), -1, false)), vec![0.0, 0.0, 1.0]);
    }
}
