//! Bilinear sampling of a cylindrical image that **wraps horizontally** (column `W` is column 0;
//! for a crop, samples beyond its edges are masked like rows) and **masks samples outside the
//! vertical band** instead of reading zeros.
//!
//! At continuous `(x, y)`: `x₀ = ⌊x⌋`, `f = x − x₀`, columns `x₀ mod W` and `(x₀ + 1) mod W`;
//! rows likewise from `y` clamped to `[0, H − 1]`; the value is the usual bilinear blend, which
//! is differentiable in `x`, `y` and the image. A sample is valid when
//! `y ∈ [−½, H − ½)` ([`crate::camera::Cylinder::row_inside`]); the half-pixel border rows read
//! the edge row.

use burn::tensor::{Int, Tensor};

/// A sampled image and where it is valid.
#[derive(Debug, Clone)]
pub struct Sampled {
    /// Samples, `[B, C, H, W]` (the query grid's shape).
    pub image: Tensor<4>,
    /// 1 where the sample lies inside the vertical band, else 0, `[B, 1, H, W]`.
    pub valid: Tensor<4>,
}

/// Samples `src` (`[B, C, Hs, Ws]`, `Hs ≥ 2`) at the points `(x, y)` (`[B, N]` each, in source
/// pixel coordinates), returning a `[B, C, out_h, out_w]` image (`out_h·out_w = N`). With
/// `wrap` off (a crop), columns are treated like rows: clamped, and valid in `[−½, W − ½)`.
pub fn sample_wrap(src: Tensor<4>, x: Tensor<2>, y: Tensor<2>, out_hw: [usize; 2], wrap: bool) -> Sampled {
    let [b, c, hs, ws] = src.dims();
    assert!(hs >= 2 && ws >= 2, "sampling needs at least two rows and columns");
    let [_, n] = x.dims();
    let inside =
        |t: &Tensor<2>, len: usize| t.clone().greater_equal_elem(-0.5).bool_and(t.clone().lower_elem(len as f64 - 0.5));
    let mut valid = inside(&y, hs);
    let w = ws as i64;
    let (ix0, ix1, fx) = if wrap {
        let x0 = x.clone().floor();
        let fx = x - x0.clone();
        let ix0 = (x0.int().remainder_scalar(w) + w).remainder_scalar(w);
        let ix1 = (ix0.clone() + 1).remainder_scalar(w);
        (ix0, ix1, fx)
    } else {
        valid = valid.bool_and(inside(&x, ws));
        let xc = x.clamp(0.0, ws as f64 - 1.0);
        let x0 = xc.clone().floor().clamp(0.0, ws as f64 - 2.0);
        let fx = xc - x0.clone();
        let ix0 = x0.int();
        (ix0.clone(), ix0 + 1, fx)
    };
    let valid = valid.float();
    let fx = fx.reshape([b, 1, n]);
    let yc = y.clamp(0.0, hs as f64 - 1.0);
    let y0 = yc.clone().floor().clamp(0.0, hs as f64 - 2.0);
    let fy = (yc - y0.clone()).reshape([b, 1, n]);
    let iy0 = y0.int() * w;
    let iy1 = iy0.clone() + w;
    let flat = src.reshape([b, c, hs * ws]);
    let gather = |idx: Tensor<2, Int>| flat.clone().gather(2, idx.reshape([b, 1, n]).expand([b, c, n]));
    let top = gather(iy0.clone() + ix0.clone()) * (fx.clone().neg() + 1.0) + gather(iy0 + ix1.clone()) * fx.clone();
    let bottom = gather(iy1.clone() + ix0) * (fx.clone().neg() + 1.0) + gather(iy1 + ix1) * fx;
    let image = top * (fy.clone().neg() + 1.0) + bottom * fy;
    let [oh, ow] = out_hw;
    Sampled { image: image.reshape([b, c, oh, ow]), valid: valid.reshape([b, 1, oh, ow]) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn t2(v: Vec<f32>) -> Tensor<2> {
        let n = v.len();
        Tensor::from_data(TensorData::new(v, [1, n]), &Device::flex())
    }

    /// One channel, 2×4: row 0 = 0, 1, 2, 3; row 1 = 10 … 13.
    fn two_by_four() -> Tensor<4> {
        let v = vec![0.0f32, 1.0, 2.0, 3.0, 10.0, 11.0, 12.0, 13.0];
        Tensor::from_data(TensorData::new(v, [1, 1, 2, 4]), &Device::flex())
    }

    #[test]
    fn wraps_across_the_seam_and_masks_rows_outside() {
        let src = two_by_four();
        let s = sample_wrap(src, t2(vec![3.5, -0.5, 7.5, 1.0, 1.0]), t2(vec![0.0, 0.0, 0.0, -0.6, 1.4]), [1, 5], true);
        let v = s.image.into_data().try_to_vec::<f32>().unwrap();
        let m = s.valid.into_data().try_to_vec::<f32>().unwrap();
        // Halfway between column 3 (3.0) and column 0 (0.0), from either side of the seam.
        assert!((v[0] - 1.5).abs() < 1e-6 && (v[1] - 1.5).abs() < 1e-6 && (v[2] - 1.5).abs() < 1e-6);
        assert_eq!(m, vec![1.0, 1.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn crops_clamp_and_mask_columns_beyond_their_edges() {
        let src = two_by_four();
        let s = sample_wrap(src, t2(vec![3.4, -0.4, 3.6, 1.5]), t2(vec![0.0, 0.0, 0.0, 0.5]), [1, 4], false);
        let v = s.image.into_data().try_to_vec::<f32>().unwrap();
        let m = s.valid.into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(m, vec![1.0, 1.0, 0.0, 1.0]);
        assert!((v[0] - 3.0).abs() < 1e-6 && v[1].abs() < 1e-6 && (v[3] - 6.5).abs() < 1e-5, "{v:?}");
    }
}
