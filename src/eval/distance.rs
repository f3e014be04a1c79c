//! Depth errors by distance: where in depth a prediction goes wrong.
//!
//! The pixels an image's evaluation scores ([`super::evaluate_depth`]: inside the caps, after
//! its median scaling and clamping) are split by their ground-truth depth `d` into the doubling
//! ranges `[0, 5)`, `[5, 10)`, `[10, 20)`, `[20, 40)` and `[40, ∞)` m (the last ends at the upper
//! cap), and each range keeps the sums
//!
//! ```text
//! n,   Σ |d − p| / d,   Σ [max(d/p, p/d) < 1.25],   Σ ln(p / d)
//! ```
//!
//! of its `n` pixels with prediction `p`. Summed over images (pixels pooled, not averaged per
//! image: far ranges are a few pixels of most images), they give each range's share of the
//! pixels, its `abs_rel`, its `δ < 1.25` and its **bias** `exp(mean ln(p/d))`, the geometric mean
//! of prediction over truth: 1 unbiased, below 1 predicted too near. Median scaling makes an
//! image's bias 1 overall, so a range's bias says how the prediction's depth ordering is
//! stretched or squeezed against the truth's.
//!
//! ```
//! use cylstereo::eval::distance::DistanceSums;
//! let sums = DistanceSums::of(&[2.0, 50.0], &[2.0, 25.0]);
//! assert_eq!(sums.bins[0].pixels, 1);
//! let far = sums.summaries()[4];
//! assert!((far.bias - 0.5).abs() < 1e-12 && far.a1 == 0.0 && far.share == 0.5 && far.from == 40.0);
//! ```

use super::depth::{DELTA, delta};
use serde::Serialize;

/// Upper ends (m) of the distance ranges but the last, which runs to the evaluation's cap.
pub const DISTANCE_EDGES: [f64; 4] = [5.0, 10.0, 20.0, 40.0];

/// Number of distance ranges.
pub const DISTANCE_BINS: usize = DISTANCE_EDGES.len() + 1;

/// The sums of one distance range.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BinSums {
    /// Pixels in the range.
    pub pixels: usize,
    /// `Σ |d − p| / d`.
    pub abs_rel: f64,
    /// Pixels with `max(d/p, p/d) < 1.25`.
    pub a1: usize,
    /// `Σ ln(p / d)`.
    pub log_ratio: f64,
}

/// The sums of every distance range, nearest first.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DistanceSums {
    /// One per range of [`DISTANCE_EDGES`].
    pub bins: [BinSums; DISTANCE_BINS],
}

/// One range's errors, from its sums.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BinSummary {
    /// Lower end of the range (m).
    pub from: f64,
    /// Upper end (m); infinite for the last range (it ends at the evaluation's cap).
    pub to: f64,
    /// Pixels in the range.
    pub pixels: usize,
    /// Its share of all the pixels summed.
    pub share: f64,
    /// Mean `|d − p| / d`.
    pub abs_rel: f64,
    /// Share with `δ < 1.25`.
    pub a1: f64,
    /// `exp(mean ln(p/d))`: below 1, predicted too near.
    pub bias: f64,
}

/// The range of ground-truth depth `d`.
fn bin_of(d: f64) -> usize {
    DISTANCE_EDGES.iter().position(|&e| d < e).unwrap_or(DISTANCE_EDGES.len())
}

impl DistanceSums {
    /// The sums of paired ground truth `gt` and (scaled, clamped, positive) predictions `pred`.
    pub fn of(gt: &[f64], pred: &[f64]) -> Self {
        let mut s = Self::default();
        for (&d, &p) in gt.iter().zip(pred) {
            let b = &mut s.bins[bin_of(d)];
            b.pixels += 1;
            b.abs_rel += (d - p).abs() / d;
            b.a1 += usize::from(delta(d, p) < DELTA);
            b.log_ratio += (p / d).ln();
        }
        s
    }

    /// Adds `other`'s sums to these.
    pub fn add(&mut self, other: &Self) {
        for (a, b) in self.bins.iter_mut().zip(&other.bins) {
            a.pixels += b.pixels;
            a.abs_rel += b.abs_rel;
            a.a1 += b.a1;
            a.log_ratio += b.log_ratio;
        }
    }

    /// Every range's errors, nearest first (an empty range has zero pixels and NaN errors).
    pub fn summaries(&self) -> [BinSummary; DISTANCE_BINS] {
        let total = self.bins.iter().map(|b| b.pixels).sum::<usize>().max(1) as f64;
        std::array::from_fn(|i| {
            let b = &self.bins[i];
            let n = b.pixels as f64;
            let (from, to) = range_of(i);
            BinSummary {
                from,
                to,
                pixels: b.pixels,
                share: n / total,
                abs_rel: b.abs_rel / n,
                a1: b.a1 as f64 / n,
                bias: (b.log_ratio / n).exp(),
            }
        })
    }
}

/// The ends (m) of range `i`: `[0, 5)`, …, `[40, ∞)`.
pub fn range_of(i: usize) -> (f64, f64) {
    let from = if i == 0 { 0.0 } else { DISTANCE_EDGES[i - 1] };
    (from, DISTANCE_EDGES.get(i).copied().unwrap_or(f64::INFINITY))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_belong_to_the_range_above() {
        assert_eq!(bin_of(0.0), 0);
        assert_eq!(bin_of(4.999), 0);
        assert_eq!(bin_of(5.0), 1);
        assert_eq!(bin_of(39.9), 3);
        assert_eq!(bin_of(40.0), 4);
        assert_eq!(bin_of(1e6), 4);
        assert_eq!(range_of(0), (0.0, 5.0));
        assert_eq!(range_of(4), (40.0, f64::INFINITY));
    }

    #[test]
    fn pooled_sums_weigh_pixels_not_images() {
        // One image with 3 near pixels exact, one with a single near pixel 2× too far.
        let mut s = DistanceSums::of(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]);
        s.add(&DistanceSums::of(&[1.0], &[2.0]));
        let near = s.summaries()[0];
        assert_eq!((near.pixels, near.share), (4, 1.0));
        assert!((near.abs_rel - 0.25).abs() < 1e-12 && (near.a1 - 0.75).abs() < 1e-12);
        assert!((near.bias - 2f64.powf(0.25)).abs() < 1e-12);
        let empty = s.summaries()[2];
        assert!(empty.pixels == 0 && empty.share == 0.0 && empty.abs_rel.is_nan() && empty.bias.is_nan());
    }
}
