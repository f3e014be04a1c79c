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
}

impl TrainConfig {
    /// Wrap padding and wrapped loss neighbourhoods on (off for `--no-wrap` or a crop narrower
    /// than 360°, whose edges are real borders).
    pub fn wrap(&self) -> bool {
        self.loss.wrap && self.fov == 360
    }
}
