//! Absolute trajectory error on short snippets, exactly as SfMLearner's `compute_ate`
//! (`kitti_eval/pose_evaluation_utils.py`, Zhou et al. 2017).
//!
//! A trajectory of `n` poses is cut into the `n − L + 1` overlapping snippets of `L`
//! consecutive poses (SfMLearner: `L = 5`, one per target frame), and each snippet is expressed
//! relative to its first pose, `P₀⁻¹·Pⱼ`, for the ground truth and the prediction alike. For
//! the snippet's camera positions `g_j` (truth) and `p_j` (prediction):
//! 1. `p_j += g_0 − p_0` (the first positions coincide; no rotation alignment, both snippets
//!    already share the first frame's axes);
//! 2. `s = Σ g_j·p_j / Σ |p_j|²` (least-squares scale);
//! 3. `ATE = √(Σ |s·p_j − g_j|²) / L` (sic: the root of the sum, divided by the count).
//!
//! The reported numbers are the mean and (population) standard deviation over all snippets.

use crate::camera::Pose;
use glam::DVec3;

/// SfMLearner's snippet length.
pub const DEFAULT_SNIPPET: usize = 5;

/// SfMLearner's `compute_ate` on matched positions (same length, at least 1).
///
/// ```
/// use cylstereo::eval::compute_ate;
/// use glam::DVec3;
/// let gt = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
/// // A prediction at half the scale aligns exactly.
/// let pred = [DVec3::ZERO, DVec3::X * 0.5, DVec3::X];
/// assert!(compute_ate(&gt, &pred) < 1e-12);
/// ```
pub fn compute_ate(gt: &[DVec3], pred: &[DVec3]) -> f64 {
    debug_assert_eq!(gt.len(), pred.len());
    let offset = gt[0] - pred[0];
    let shifted: Vec<DVec3> = pred.iter().map(|p| *p + offset).collect();
    let num: f64 = gt.iter().zip(&shifted).map(|(g, p)| g.dot(*p)).sum();
    let den: f64 = shifted.iter().map(|p| p.length_squared()).sum();
    // With every shifted position at the origin any scale gives the same error; 0 avoids 0/0.
    let scale = if den > 0.0 { num / den } else { 0.0 };
    let sq: f64 = gt.iter().zip(&shifted).map(|(g, p)| (*p * scale - *g).length_squared()).sum();
    sq.sqrt() / gt.len() as f64
}

/// Camera positions of `poses[start..start + len]` relative to the first of them.
pub fn snippet_positions(poses: &[Pose], start: usize, len: usize) -> Vec<DVec3> {
    let first = poses[start];
    poses[start..start + len].iter().map(|p| p.relative_to(&first).translation).collect()
}

/// ATE of every `len`-pose snippet of two matched trajectories (same length), in order.
/// Trajectories shorter than `len` give no snippet.
pub fn snippet_ates(gt: &[Pose], pred: &[Pose], len: usize) -> Vec<f64> {
    debug_assert_eq!(gt.len(), pred.len());
    if len == 0 || gt.len() < len {
        return Vec::new();
    }
    (0..=gt.len() - len)
        .map(|i| compute_ate(&snippet_positions(gt, i, len), &snippet_positions(pred, i, len)))
        .collect()
}

/// Mean and population standard deviation (numpy's `std`); zeros for an empty list.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ate_matches_a_hand_computed_value() {
        // gt (0,0,0), (1,0,0); pred (5,5,5), (5,6,5) → shifted (0,0,0), (0,1,0);
        // s = 0 / 1 = 0; error = √(0 + 1) / 2.
        let gt = [DVec3::ZERO, DVec3::X];
        let pred = [DVec3::splat(5.0), DVec3::new(5.0, 6.0, 5.0)];
        assert!((compute_ate(&gt, &pred) - 0.5).abs() < 1e-12);
        // gt (0,0,0), (2,0,0), (2,2,0); pred (0,0,0), (1,0,0), (1,0,0):
        // s = (2 + 2) / 2 = 2 → residuals 0, 0, (0,−2,0) → √4 / 3.
        let gt = [DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0), DVec3::new(2.0, 2.0, 0.0)];
        let pred = [DVec3::ZERO, DVec3::X, DVec3::X];
        assert!((compute_ate(&gt, &pred) - 2.0 / 3.0).abs() < 1e-12);
        // A still prediction: any scale fits equally badly.
        assert!((compute_ate(&gt, &[DVec3::ONE; 3]) - 12f64.sqrt() / 3.0).abs() < 1e-12);
    }

    #[test]
    fn snippets_are_relative_to_their_first_pose() {
        let poses: Vec<Pose> = (0..7)
            .map(|i| Pose::from_yaw_pitch_roll(0.1 * i as f64, 0.0, 0.0, DVec3::new(i as f64, 0.0, 3.0)))
            .collect();
        let s = snippet_positions(&poses, 2, 5);
        assert!(s[0].length() < 1e-12);
        // A rigidly moved copy of the trajectory gives the same snippets, hence zero error.
        let moved = Pose::from_yaw_pitch_roll(1.0, 0.2, -0.1, DVec3::new(10.0, -2.0, 4.0));
        let other: Vec<Pose> = poses.iter().map(|p| moved.compose(p)).collect();
        let ates = snippet_ates(&poses, &other, 5);
        assert_eq!(ates.len(), 3);
        assert!(ates.iter().all(|a| *a < 1e-9), "{ates:?}");
        assert!(snippet_ates(&poses[..4], &other[..4], 5).is_empty());
    }

    #[test]
    fn mean_std_is_numpys() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert!((m - 2.5).abs() < 1e-12 && (s - 1.25f64.sqrt()).abs() < 1e-12);
    }
}
