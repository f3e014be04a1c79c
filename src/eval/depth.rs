//! Depth metrics exactly as SfMLearner's `eval_depth.py` / `compute_errors` (Zhou et al. 2017,
//! after Eigen et al. 2014).
//!
//! Per image: the valid pixels are those with `min < gt < max` (NaN ground truth never is);
//! the prediction is multiplied by `median(gt)/median(pred)` over them (numpy's median: the
//! mean of the two middle values for an even count), then clamped to `[min, max]`. Over those
//! pixels, with `n` of them:
//! * `abs_rel = mean(|gt − pred| / gt)`, `sq_rel = mean((gt − pred)² / gt)`;
//! * `rmse = √mean((gt − pred)²)`, `rmse_log = √mean((ln gt − ln pred)²)`;
//! * `δ < 1.25^k` (`a1`, `a2`, `a3`) = share of pixels with `max(gt/pred, pred/gt) < 1.25^k`.
//!
//! A dataset's metrics are the plain means of the per-image values.

use super::band::ElevationBand;
use super::distance::DistanceSums;
use crate::pano::DepthMap;
use serde::Serialize;

/// SfMLearner's default lower depth cap (m).
pub const DEFAULT_MIN_DEPTH: f64 = 1e-3;
/// SfMLearner's default upper depth cap (m), KITTI's LiDAR range.
pub const DEFAULT_MAX_DEPTH: f64 = 80.0;

/// The seven standard depth metrics.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DepthErrors {
    /// Mean absolute relative error.
    pub abs_rel: f64,
    /// Mean squared relative error.
    pub sq_rel: f64,
    /// Root mean squared error (m).
    pub rmse: f64,
    /// Root mean squared error of `ln d`.
    pub rmse_log: f64,
    /// Share with `δ < 1.25`.
    pub a1: f64,
    /// Share with `δ < 1.25²`.
    pub a2: f64,
    /// Share with `δ < 1.25³`.
    pub a3: f64,
}

/// How to compare one prediction with its ground truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthEvalOptions {
    /// Ground truth must exceed this (m); predictions are clamped up to it.
    pub min_depth: f64,
    /// Ground truth must be below this (m); predictions are clamped down to it.
    pub max_depth: f64,
    /// Scale each prediction by `median(gt)/median(pred)` (for scale-ambiguous monocular
    /// depth); off for metric predictions.
    pub median_scaling: bool,
    /// Evaluate only the rows of this elevation band (the median scale is then the band's own);
    /// `None`: every row.
    pub band: Option<ElevationBand>,
    /// Read a NaN prediction as infinitely far (the product's sky beyond the network's band):
    /// it counts as the upper cap and is left out of the median scale. Off: NaN is an error.
    pub nan_is_far: bool,
}

impl Default for DepthEvalOptions {
    fn default() -> Self {
        Self {
            min_depth: DEFAULT_MIN_DEPTH,
            max_depth: DEFAULT_MAX_DEPTH,
            median_scaling: true,
            band: None,
            nan_is_far: false,
        }
    }
}

/// The metrics of one image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImageDepthResult {
    /// Metrics.
    #[serde(flatten)]
    pub errors: DepthErrors,
    /// Factor applied to the prediction (1 without median scaling).
    pub scale: f64,
    /// Pixels evaluated.
    pub pixels: usize,
    /// The same pixels' error sums by ground-truth distance.
    pub by_distance: DistanceSums,
}

/// Why one image cannot be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DepthEvalError {
    /// Prediction and ground truth differ in size.
    #[error("prediction is {pw}x{ph} but the ground truth is {gw}x{gh}")]
    SizeMismatch {
        /// Prediction width.
        pw: u32,
        /// Prediction height.
        ph: u32,
        /// Ground-truth width.
        gw: u32,
        /// Ground-truth height.
        gh: u32,
    },
    /// No ground-truth pixel lies strictly between the caps.
    #[error("no ground-truth pixel lies in ({min}, {max}) m")]
    NoValidPixel {
        /// Lower cap.
        min: f64,
        /// Upper cap.
        max: f64,
    },
    /// A prediction where the ground truth is valid is not finite and positive.
    #[error("predicted depth at pixel ({x}, {y}) is {value}; it must be finite and > 0")]
    BadPrediction {
        /// Column.
        x: u32,
        /// Row.
        y: u32,
        /// Value.
        value: f32,
    },
    /// The caps are not `0 ≤ min < max`.
    #[error("depth caps {min}..{max} must satisfy 0 <= min < max")]
    BadCaps {
        /// Lower cap.
        min: f64,
        /// Upper cap.
        max: f64,
    },
}

/// The threshold of the `δ < 1.25ᵏ` accuracies.
pub const DELTA: f64 = 1.25;

/// `δ = max(gt/pred, pred/gt)` of one pixel: 1 when exact, the factor it is off by otherwise.
pub fn delta(gt: f64, pred: f64) -> f64 {
    (gt / pred).max(pred / gt)
}

/// SfMLearner's `compute_errors(gt, pred)` over paired values (both positive).
///
/// ```
/// use cylstereo::eval::compute_errors;
/// let e = compute_errors(&[1.0, 2.0], &[1.0, 4.0]);
/// assert!((e.abs_rel - 0.5).abs() < 1e-12); // (0/1 + 2/2) / 2
/// assert_eq!(e.a1, 0.5);
/// ```
pub fn compute_errors(gt: &[f64], pred: &[f64]) -> DepthErrors {
    debug_assert_eq!(gt.len(), pred.len());
    let n = gt.len() as f64;
    let mut e = DepthErrors::default();
    let (mut se, mut sle) = (0.0, 0.0);
    for (&g, &p) in gt.iter().zip(pred) {
        let thresh = delta(g, p);
        e.a1 += f64::from(u8::from(thresh < DELTA));
        e.a2 += f64::from(u8::from(thresh < DELTA * DELTA));
        e.a3 += f64::from(u8::from(thresh < DELTA * DELTA * DELTA));
        let d = g - p;
        se += d * d;
        let dl = g.ln() - p.ln();
        sle += dl * dl;
        e.abs_rel += d.abs() / g;
        e.sq_rel += d * d / g;
    }
    e.a1 /= n;
    e.a2 /= n;
    e.a3 /= n;
    e.abs_rel /= n;
    e.sq_rel /= n;
    e.rmse = (se / n).sqrt();
    e.rmse_log = (sle / n).sqrt();
    e
}

/// numpy's `median`: the middle value, or the mean of the two middle values for an even count.
/// `values` is reordered; it must not be empty.
pub fn median(values: &mut [f64]) -> f64 {
    let n = values.len();
    let k = n / 2;
    let (lower, &mut mid, _) = values.select_nth_unstable_by(k, f64::total_cmp);
    if n % 2 == 1 {
        mid
    } else {
        let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + mid)
    }
}

/// Evaluates one predicted depth map against its ground truth as SfMLearner's `eval_depth.py`
/// does (see the module documentation).
pub fn evaluate_depth(
    gt: &DepthMap,
    pred: &DepthMap,
    opts: &DepthEvalOptions,
) -> Result<ImageDepthResult, DepthEvalError> {
    let (min, max) = (opts.min_depth, opts.max_depth);
    if !(min >= 0.0 && max > min) {
        return Err(DepthEvalError::BadCaps { min, max });
    }
    if (gt.width, gt.height) != (pred.width, pred.height) {
        return Err(DepthEvalError::SizeMismatch { pw: pred.width, ph: pred.height, gw: gt.width, gh: gt.height });
    }
    let w = gt.width as usize;
    let rows: Vec<bool> = (0..gt.height).map(|y| opts.band.is_none_or(|b| b.contains_row(y, gt.height))).collect();
    let mut g = Vec::new();
    let mut p = Vec::new();
    for (i, (&gv, &pv)) in gt.data.iter().zip(&pred.data).enumerate() {
        if !rows[i / w] {
            continue;
        }
        let gv = f64::from(gv);
        // NaN compares false, so invalid ground truth drops out here.
        if !(gv > min && gv < max) {
            continue;
        }
        let pv = if pv.is_nan() && opts.nan_is_far { f32::INFINITY } else { pv };
        if !(pv > 0.0 && (pv.is_finite() || opts.nan_is_far)) {
            return Err(DepthEvalError::BadPrediction { x: (i % w) as u32, y: (i / w) as u32, value: pv });
        }
        g.push(gv);
        p.push(f64::from(pv));
    }
    if g.is_empty() {
        return Err(DepthEvalError::NoValidPixel { min, max });
    }
    let scale = if opts.median_scaling {
        // Over the finite predictions (all of them unless NaN reads as far).
        let (mut fg, mut fp): (Vec<f64>, Vec<f64>) = g.iter().zip(&p).filter(|(_, p)| p.is_finite()).unzip();
        if fp.is_empty() { 1.0 } else { median(&mut fg) / median(&mut fp) }
    } else {
        1.0
    };
    for v in &mut p {
        *v = (*v * scale).clamp(min, max);
    }
    Ok(ImageDepthResult {
        errors: compute_errors(&g, &p),
        scale,
        pixels: g.len(),
        by_distance: DistanceSums::of(&g, &p),
    })
}

/// The mean of each metric over images (SfMLearner's final numbers); zeros for an empty list.
pub fn mean_errors(results: &[DepthErrors]) -> DepthErrors {
    let n = results.len().max(1) as f64;
    let mut m = DepthErrors::default();
    for r in results {
        m.abs_rel += r.abs_rel / n;
        m.sq_rel += r.sq_rel / n;
        m.rmse += r.rmse / n;
        m.rmse_log += r.rmse_log / n;
        m.a1 += r.a1 / n;
        m.a2 += r.a2 / n;
        m.a3 += r.a3 / n;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(v: &[f32]) -> DepthMap {
        DepthMap { width: v.len() as u32, height: 1, data: v.to_vec() }
    }

    #[test]
    fn metrics_match_hand_computed_values() {
        // gt = (2, 4, 10), pred = (1, 5, 10) without scaling.
        let e = compute_errors(&[2.0, 4.0, 10.0], &[1.0, 5.0, 10.0]);
        let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        close(e.abs_rel, (0.5 + 0.25 + 0.0) / 3.0);
        close(e.sq_rel, (1.0 / 2.0 + 1.0 / 4.0 + 0.0) / 3.0);
        close(e.rmse, (2.0f64 / 3.0).sqrt());
        close(e.rmse_log, (((2f64).ln().powi(2) + (1.25f64).ln().powi(2)) / 3.0).sqrt());
        // δ = 2, 1.25, 1: only 1 is < 1.25 (strictly); 1.25 < 1.5625; 2 ≥ 1.953125.
        close(e.a1, 1.0 / 3.0);
        close(e.a2, 2.0 / 3.0);
        close(e.a3, 2.0 / 3.0);
    }

    #[test]
    fn median_is_numpys() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut [7.0]), 7.0);
    }

    #[test]
    fn median_scaling_caps_and_nan_ground_truth() {
        // Valid gt: 2, 4 (NaN and 100 > 80 are dropped); medians 3 and 1.5 → scale 2.
        let gt = map(&[2.0, f32::NAN, 4.0, 100.0]);
        let pred = map(&[1.0, -5.0, 2.0, 7.0]);
        let r = evaluate_depth(&gt, &pred, &DepthEvalOptions::default()).unwrap();
        assert_eq!(r.pixels, 2);
        assert!((r.scale - 2.0).abs() < 1e-12);
        assert!(r.errors.abs_rel.abs() < 1e-12 && r.errors.a1 == 1.0);
        // Clamping: a scaled prediction above the cap counts as the cap.
        let opts = DepthEvalOptions { max_depth: 3.0, median_scaling: false, ..DepthEvalOptions::default() };
        let r = evaluate_depth(&map(&[2.0]), &map(&[50.0]), &opts).unwrap();
        assert!((r.errors.abs_rel - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_band_evaluates_its_rows_only_with_its_own_scale() {
        use crate::camera::ProjectionKind;
        // A 1×4 equirectangular map: rows at ±67.5° (outer) and ±22.5° (inner). The inner rows'
        // prediction is exact up to scale 2; the outer rows' is wrong in ratio (1 vs 3).
        let gt = DepthMap { width: 1, height: 4, data: vec![1.0, 2.0, 4.0, 3.0] };
        let pred = DepthMap { width: 1, height: 4, data: vec![5.0, 1.0, 2.0, 5.0] };
        let inner = ElevationBand::new(0.0, 45.0, ProjectionKind::Equirect).unwrap();
        let r =
            evaluate_depth(&gt, &pred, &DepthEvalOptions { band: Some(inner), ..DepthEvalOptions::default() }).unwrap();
        assert_eq!(r.pixels, 2);
        assert!((r.scale - 2.0).abs() < 1e-12 && r.errors.abs_rel < 1e-12);
        let outer = ElevationBand::new(45.0, 75.0, ProjectionKind::Equirect).unwrap();
        let r =
            evaluate_depth(&gt, &pred, &DepthEvalOptions { band: Some(outer), ..DepthEvalOptions::default() }).unwrap();
        assert_eq!(r.pixels, 2);
        // Medians 2 and 5: scaled predictions 2 and 2 against 1 and 3.
        assert!((r.errors.abs_rel - 0.5 * (1.0 + 1.0 / 3.0)).abs() < 1e-12);
        // NaN reads as far: it is clamped to the cap and left out of the median.
        let gt = map(&[2.0, 4.0, 40.0]);
        let pred = map(&[1.0, 2.0, f32::NAN]);
        let opts = DepthEvalOptions { max_depth: 50.0, nan_is_far: true, ..DepthEvalOptions::default() };
        let r = evaluate_depth(&gt, &pred, &opts).unwrap();
        assert!((r.scale - 2.0).abs() < 1e-12);
        assert!((r.errors.abs_rel - (50.0 - 40.0) / 40.0 / 3.0).abs() < 1e-12);
        assert!(evaluate_depth(&gt, &pred, &DepthEvalOptions::default()).is_err());
        // A band with no valid pixel is an error, as an image without ground truth.
        let polar = ElevationBand::new(80.0, 90.0, ProjectionKind::Equirect).unwrap();
        let opts = DepthEvalOptions { band: Some(polar), ..DepthEvalOptions::default() };
        assert!(matches!(evaluate_depth(&gt, &pred, &opts), Err(DepthEvalError::NoValidPixel { .. })));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let o = DepthEvalOptions::default();
        assert!(matches!(
            evaluate_depth(&map(&[1.0]), &map(&[1.0, 2.0]), &o),
            Err(DepthEvalError::SizeMismatch { .. })
        ));
        assert!(matches!(
            evaluate_depth(&map(&[f32::NAN]), &map(&[1.0]), &o),
            Err(DepthEvalError::NoValidPixel { .. })
        ));
        let e = evaluate_depth(&map(&[1.0, 2.0]), &map(&[1.0, f32::NAN]), &o).unwrap_err();
        assert!(matches!(e, DepthEvalError::BadPrediction { x: 1, y: 0, value } if value.is_nan()), "{e}");
        let caps = DepthEvalOptions { min_depth: 5.0, max_depth: 1.0, ..o };
        assert!(matches!(evaluate_depth(&map(&[1.0]), &map(&[1.0]), &caps), Err(DepthEvalError::BadCaps { .. })));
    }
}
