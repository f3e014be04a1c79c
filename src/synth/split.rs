//! Training samples from drives: 3-frame sequences without static frames, and the
//! train/validation split.
//!
//! A sample is a target frame `t` with its neighbours `t − 1` and `t + 1` (SfMLearner's
//! sequence length 3). Like SfMLearner, which drops frames where the car stands still, a target
//! is kept only when the ground-truth camera centre moves at least `min_step` metres from
//! `t − 1` to `t` **and** from `t` to `t + 1`, so both source frames give parallax.

use super::drive::DriveSample;

/// Target frames of one drive: every `t ∈ [1, n − 2]` whose camera moved at least `min_step`
/// metres over both neighbouring frame intervals.
///
/// ```
/// use cylstereo::camera::Pose;
/// use cylstereo::synth::split::moving_targets;
/// use cylstereo::synth::DriveSample;
/// use glam::{DQuat, DVec3};
/// let at = |z: f64| DriveSample { time: 0.0, pose: Pose::new(DQuat::IDENTITY, DVec3::new(0.0, 0.0, z)), speed: 0.0 };
/// // Frames 2 and 3 stand still: targets 2 and 3 are static.
/// let drive = [at(0.0), at(1.0), at(2.0), at(2.0), at(3.0), at(4.0)];
/// assert_eq!(moving_targets(&drive, 0.5), vec![1, 4]);
/// ```
pub fn moving_targets(drive: &[DriveSample], min_step: f64) -> Vec<usize> {
    let step = |a: usize, b: usize| drive[a].pose.translation.distance(drive[b].pose.translation);
    (1..drive.len().saturating_sub(1)).filter(|&t| step(t - 1, t) >= min_step && step(t, t + 1) >= min_step).collect()
}

/// Which training drives (indices into a list of `n` drives) go to validation: `round(n·fraction)`
/// of them, at least one when `n ≥ 2` and `fraction > 0`, never all, spread evenly over the
/// list (so, with drives listed town by town, over the towns). Whole drives are held out so that
/// no validation frame also appears in a training sequence.
///
/// ```
/// use cylstereo::synth::split::validation_drives;
/// assert_eq!(validation_drives(15, 0.1), vec![7, 14]);
/// assert_eq!(validation_drives(2, 0.1), vec![1]);
/// assert!(validation_drives(1, 0.1).is_empty());
/// ```
pub fn validation_drives(n: usize, fraction: f64) -> Vec<usize> {
    if n < 2 || fraction <= 0.0 {
        return Vec::new();
    }
    let k = ((n as f64 * fraction).round() as usize).clamp(1, n - 1);
    // The last drive of each of k equal stretches of the list.
    (1..=k).map(|i| (i * n).div_ceil(k) - 1).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Pose;
    use glam::{DQuat, DVec3};

    #[test]
    fn short_drives_have_no_targets() {
        let s = DriveSample { time: 0.0, pose: Pose::new(DQuat::IDENTITY, DVec3::ZERO), speed: 0.0 };
        assert!(moving_targets(&[s, s], 0.0).is_empty());
        assert_eq!(moving_targets(&[s, s, s], 0.0), vec![1]);
        assert!(moving_targets(&[s, s, s], 0.1).is_empty());
    }

    #[test]
    fn validation_is_a_proper_subset() {
        for n in 2..40 {
            let v = validation_drives(n, 0.2);
            assert!(!v.is_empty() && v.len() < n, "{n}: {v:?}");
            assert!(v.windows(2).all(|w| w[0] < w[1]) && *v.last().unwrap() < n);
        }
    }
}
