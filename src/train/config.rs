//! Options of a training run (stored in its checkpoints, so `--resume` continues with them).

use super::loss::LossConfig;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// SfMLearner's learning rate.
pub const DEFAULT_LR: f64 = 2e-4;
/// SfMLearner's Adam β₁ (β₂ = 0.999, burn's default, is also theirs).
pub const ADAM_BETA1: f32 = 0.9;
/// SfMLearner's batch size.
pub const DEFAULT_BATCH: usize = 4;

/// A step decay of the learning rate: `lr · factor` from step `step` on (Monodepth2 decays by
/// 10× for the last quarter of its schedule).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LrDecay {
    /// First step (0-based: the number of steps already done) taken at the decayed rate.
    pub step: u64,
    /// Multiplier of the learning rate from then on.
    pub factor: f64,
}

/// Everything that determines a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Dataset folder ([`super::data`]).
    pub data: PathBuf,
    /// Depth network channel multiplier.
    pub width: f64,
    /// Network input `(W, H)`; `W` a multiple of 128.
    pub size: (u32, u32),
    /// Steps to run in total.
    pub steps: u64,
    /// Samples per batch.
    pub batch: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Learning-rate decay (none: constant, as SfMLearner). Absent in checkpoints written before
    /// it existed, which read as `None`.
    #[serde(default)]
    pub lr_decay: Option<LrDecay>,
    /// Seed of the initialisation and the sample order.
    pub seed: u64,
    /// Horizontal field of view of the crop to train on (degrees; 360 = full cylinder).
    pub fov: u32,
    /// Objective.
    pub loss: LossConfig,
    /// Predict explainability masks.
    pub explainability: bool,
    /// Checkpoint every this many steps (and at the end).
    pub checkpoint_every: u64,
    /// Validate every this many steps (0 = never; also at the end when validation data exist).
    pub val_every: u64,
    /// Validation samples used per validation (the first ones of `val.txt`).
    pub val_samples: usize,
    /// Augment each training sample ([`super::augment`]). Absent in checkpoints written before
    /// it existed, which read as off.
    #[serde(default)]
    pub augment: bool,
    /// Depth weights (.safetensors of the same width and padding) the depth network starts
    /// from instead of a random initialisation, e.g. the bundled model to fine-tune it; the pose
    /// network always starts afresh. Absent in older checkpoints, which read as `None`.
    #[serde(default)]
    pub init_depth: Option<PathBuf>,
}

impl TrainConfig {
    /// Learning rate of the step taken after `done` steps.
    pub fn lr_at(&self, done: u64) -> f64 {
        match self.lr_decay {
            Some(d) if done >= d.step => self.lr * d.factor,
            _ => self.lr,
        }
    }

    /// Wrap padding and wrapped loss neighbourhoods on (off for `--no-wrap` or a crop narrower
    /// than 360°, whose edges are real borders).
    pub fn wrap(&self) -> bool {
        self.loss.wrap && self.fov == 360
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learning_rate_decays_from_its_step_on() {
        let json = r#"{"data":"d","width":0.25,"size":[256,64],"steps":10,"batch":4,"lr":0.001,
            "seed":0,"fov":360,"loss":{"ssim":false,"smooth":"SecondOrder","smooth_weight":0.2,
            "explain_weight":0.2,"min_reprojection":false,"auto_mask":false,"wrap":true},
            "explainability":false,"checkpoint_every":5,"val_every":0,"val_samples":1}"#;
        // A configuration saved before `lr_decay` (and supervision, augmentation) existed still
        // loads, without decay, self-supervised, not augmented.
        let mut config: TrainConfig = serde_json::from_str(json).unwrap();
        assert_eq!(config.lr_decay, None);
        assert_eq!(config.loss.supervision, super::super::loss::Supervision::None);
        assert_eq!(config.loss.gt_weight, 1.0);
        assert!(!config.augment);
        assert_eq!(config.init_depth, None);
        assert_eq!(config.lr_at(1_000_000), 0.001);
        config.lr_decay = Some(LrDecay { step: 6, factor: 0.1 });
        assert_eq!(config.lr_at(5), 0.001);
        assert!((config.lr_at(6) - 1e-4).abs() < 1e-12);
    }
}
