//! Ground-truth depth supervision (`--supervision gt|both`): Eigen et al.'s scale-invariant log
//! loss at every disparity scale.
//!
//! # The loss
//! For one image with predicted depth `p = 1/D` (the depth network's disparity `D`) and ground
//! truth `d`, over its `n` valid pixels (finite `d`, `0.1 m < d < 80 m`),
//!
//! ```text
//! g_i = ln p_i − ln d_i,     L = (1/n) Σ g_i² − λ·((1/n) Σ g_i)²,     λ = 0.85
//! ```
//!
//! (Eigen, Puhrsch & Fergus 2014, eq. 4). `L` is the variance of the log error plus `(1 − λ)`
//! times its squared mean: `λ = 1` ignores a global scale of the prediction entirely, `λ = 0` is
//! the plain log-MSE. BTS (Lee et al. 2019) and AdaBins (Bhat et al. 2021) train with
//! `λ = 0.85`, which we copy: the loss is dominated by the scale-free structure term (what a
//! monocular network can infer reliably), while the remaining 15 % of the squared mean anchors the
//! metric scale of the synthetic ground truth so that the depth does not drift to an arbitrary
//! scale. (Those papers also take `10·√L`; we keep `L` itself, whose weight against the
//! photometric term `--gt-weight` sets.) `L` is computed per image (each image's own mean log
//! error, as Eigen's definition) and averaged over the images of the batch that have a valid
//! pixel.
//!
//! # Scales
//! The term is `(1/S) Σ_s L_s` over the [`NUM_SCALES`] disparity outputs, the same
//! equal-weight average as the photometric term ([`super::loss`]). The ground truth on the
//! network grid ([`super::data::Sample::gt`], nearest pixel as validation does) is brought to
//! scale `s` by repeated NaN-aware 2×2 **min-pooling** ([`min_pool2`]), the grid of the images'
//! 2×2 average pooling (`⌈h/2⌉` rows, partial windows pool what they cover): each coarse pixel
//! takes the nearest valid surface under it. Averaging would invent depths between a foreground
//! edge and the background that no surface has; the minimum keeps a real depth, biased towards
//! the foreground the network's coarse disparity also sees.

use super::loss::NUM_SCALES;
use burn::tensor::{Device, Tensor, TensorData};

/// `λ` of the scale-invariant loss (BTS, AdaBins).
pub const SI_LAMBDA: f64 = 0.85;
/// Ground truth at or below this distance (m) is ignored: closer than any surface the synthetic
/// camera sees by design, and where a log error would be dominated by rounding.
pub const GT_MIN_DEPTH: f32 = 0.1;
/// Ground truth at or beyond this distance (m) is ignored (the usual KITTI evaluation cap, also
/// [`crate::eval`]'s default): far surfaces are few pixels with little parallax.
pub const GT_MAX_DEPTH: f32 = 80.0;

/// True when `d` is a usable ground-truth depth.
pub fn valid_gt(d: f32) -> bool {
    d.is_finite() && d > GT_MIN_DEPTH && d < GT_MAX_DEPTH
}

/// Halves a row-major `w × h` map (width rounded down, height up, as
/// [`super::view::CylView::scaled`]) by taking the minimum valid value of each 2×2 window
/// ([`valid_gt`]); windows without one are NaN.
pub fn min_pool2(map: &[f32], w: usize, h: usize) -> (Vec<f32>, usize, usize) {
    let (w2, h2) = (w / 2, h.div_ceil(2));
    let mut out = vec![f32::NAN; w2 * h2];
    for y in 0..h2 {
        for x in 0..w2 {
            let mut best = f32::NAN;
            for yy in 2 * y..(2 * y + 2).min(h) {
                for xx in 2 * x..2 * x + 2 {
                    let d = map[yy * w + xx];
                    if valid_gt(d) && (best.is_nan() || d < best) {
                        best = d;
                    }
                }
            }
            out[y * w2 + x] = best;
        }
    }
    (out, w2, h2)
}

/// One scale of a batch's ground truth as tensors.
#[derive(Debug, Clone)]
pub struct GtScale {
    /// `ln d` where valid, 0 elsewhere, `[B, 1, h, w]`.
    pub log_depth: Tensor<4>,
    /// 1 where the ground truth is valid, else 0, `[B, 1, h, w]`.
    pub valid: Tensor<4>,
}

impl GtScale {
    /// Stacks row-major `w × h` maps (NaN or out of range = invalid) into a batch on `device`.
    pub fn from_maps(maps: &[&[f32]], (w, h): (usize, usize), device: &Device) -> Self {
        let b = maps.len();
        let mut log = Vec::with_capacity(b * w * h);
        let mut valid = Vec::with_capacity(b * w * h);
        for m in maps {
            assert_eq!(m.len(), w * h, "ground-truth map size");
            for &d in *m {
                let ok = valid_gt(d);
                log.push(if ok { d.ln() } else { 0.0 });
                valid.push(if ok { 1.0f32 } else { 0.0 });
            }
        }
        let t = |v: Vec<f32>| Tensor::<4>::from_data(TensorData::new(v, [b, 1, h, w]), device);
        Self { log_depth: t(log), valid: t(valid) }
    }
}

/// A batch's ground truth at every scale of the objective, finest first.
#[derive(Debug, Clone)]
pub struct GtPyramid {
    /// Scales `0 … NUM_SCALES − 1`.
    pub scales: Vec<GtScale>,
}

impl GtPyramid {
    /// The pyramid of maps on the network grid `size` (`(W, H)`), one per sample.
    pub fn new(maps: &[&[f32]], size: (u32, u32), device: &Device) -> Self {
        let (mut w, mut h) = (size.0 as usize, size.1 as usize);
        let mut level: Vec<Vec<f32>> = maps.iter().map(|m| m.to_vec()).collect();
        let mut scales = Vec::with_capacity(NUM_SCALES);
        for s in 0..NUM_SCALES {
            if s > 0 {
                level = level.iter().map(|m| min_pool2(m, w, h).0).collect();
                (w, h) = (w / 2, h.div_ceil(2));
            }
            let refs: Vec<&[f32]> = level.iter().map(Vec::as_slice).collect();
            scales.push(GtScale::from_maps(&refs, (w, h), device));
        }
        Self { scales }
    }
}

/// The scale-invariant log loss of predicted depths `pred` (`[B, 1, h, w]`, positive) against
/// `gt` with weight `lambda` (`λ` of the [module formula](self)): per image
/// `mean(g²) − λ·mean(g)²` over its valid pixels, `g = ln pred − ln d`, averaged over images
/// with at least one valid pixel (0 when none has).
pub fn si_log_loss(pred: Tensor<4>, gt: &GtScale, lambda: f64) -> Tensor<1> {
    si_log_loss_of_log(pred.log(), gt, lambda)
}

/// [`si_log_loss`] given `ln pred`.
pub fn si_log_loss_of_log(log_pred: Tensor<4>, gt: &GtScale, lambda: f64) -> Tensor<1> {
    let valid = gt.valid.clone();
    let g = (log_pred - gt.log_depth.clone()) * valid.clone();
    let n = valid.sum_dims(&[2, 3]);
    let n_safe = n.clone().clamp_min(1.0);
    let mean = g.clone().sum_dims(&[2, 3]) / n_safe.clone();
    let mean_sq = g.square().sum_dims(&[2, 3]) / n_safe;
    let per_image = mean_sq - mean.square() * lambda;
    let has = n.greater_elem(0.0).float();
    (per_image * has.clone()).sum() / has.sum().clamp_min(1.0)
}

/// The ground-truth term `(1/S) Σ_s L_s` of disparities `disps` (finest first, depth `1/D`)
/// against `gt`.
pub fn gt_loss(disps: &[Tensor<4>], gt: &GtPyramid) -> Tensor<1> {
    let mut total: Option<Tensor<1>> = None;
    for (disp, g) in disps.iter().zip(&gt.scales) {
        // ln(1/D) = −ln D: no reciprocal needed.
        let term = si_log_loss_of_log(disp.clone().log().neg(), g, SI_LAMBDA);
        total = Some(match total {
            Some(t) => t + term,
            None => term,
        });
    }
    total.expect("at least one scale") / disps.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scalar(t: Tensor<1>) -> f64 {
        f64::from(t.into_scalar::<f32>())
    }

    fn map(v: &[f32], w: usize, h: usize, dev: &Device) -> Tensor<4> {
        Tensor::from_data(TensorData::new(v.to_vec(), [1, 1, h, w]), dev)
    }

    #[test]
    fn min_pooling_skips_invalid_values_and_covers_odd_rows() {
        let nan = f32::NAN;
        // 4×3: the last row pools alone (ceil mode).
        let m = [
            5.0, nan, 2.0, 3.0, //
            4.0, 0.05, 90.0, nan, //
            nan, nan, 7.0, 1.0,
        ];
        let (p, w, h) = min_pool2(&m, 4, 3);
        assert_eq!((w, h), (2, 2));
        assert_eq!(p[0], 4.0);
        assert_eq!(p[1], 2.0);
        assert!(p[2].is_nan());
        assert_eq!(p[3], 1.0);
    }

    #[test]
    fn pyramid_has_the_objective_sizes() {
        let dev = Device::flex();
        let m = vec![3.0f32; 128 * 36];
        let p = GtPyramid::new(&[&m, &m], (128, 36), &dev);
        let dims: Vec<[usize; 4]> = p.scales.iter().map(|s| s.valid.dims()).collect();
        assert_eq!(dims, [[2, 1, 36, 128], [2, 1, 18, 64], [2, 1, 9, 32], [2, 1, 5, 16]]);
    }

    /// The per-image mean: an image scaled by 2 and one by 3 both lose nothing with λ = 1 (a
    /// batch-wide mean would not see them as scale-free).
    #[test]
    fn each_image_has_its_own_scale() {
        let dev = Device::flex();
        let gt = [1.0f32, 2.0, 4.0, 8.0];
        let g = GtScale::from_maps(&[&gt, &gt], (2, 2), &dev);
        let pred: Vec<f32> = gt.iter().map(|d| 2.0 * d).chain(gt.iter().map(|d| 3.0 * d)).collect();
        let pred = Tensor::<4>::from_data(TensorData::new(pred, [2, 1, 2, 2]), &dev);
        assert!(scalar(si_log_loss(pred, &g, 1.0)).abs() < 1e-6);
        // No valid pixel at all: zero, not NaN.
        let none = GtScale::from_maps(&[&[f32::NAN; 4]], (2, 2), &dev);
        assert_eq!(scalar(si_log_loss(map(&[1.0; 4], 2, 2, &dev), &none, 0.85)), 0.0);
    }

    #[test]
    fn gradient_is_finite_with_invalid_pixels() {
        let dev = Device::flex().autodiff();
        let gt = [2.0f32, f32::NAN, 0.0, 3.0];
        let g = GtScale::from_maps(&[&gt], (2, 2), &dev);
        let pred = map(&[1.0, 1.0, 1.0, 1.0], 2, 2, &dev).require_grad();
        let grads = si_log_loss(pred.clone(), &g, SI_LAMBDA).backward();
        let gp = pred.grad(&grads).unwrap().into_data().try_to_vec::<f32>().unwrap();
        assert!(gp.iter().all(|v| v.is_finite()));
        assert_eq!((gp[1], gp[2]), (0.0, 0.0));
        // Both valid pixels too near: the (1 − λ) mean term pushes the overall depth up.
        assert!(gp[0] + gp[3] < 0.0, "{gp:?}");
    }
}
