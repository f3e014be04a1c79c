//! One optimisation step: forward both networks, the objective, backward, Adam.

use super::data::Batch;
use super::loss::{LossParts, Objective, Predictions};
use super::models::TrainModels;
use burn::optim::{GradientsParams, ModuleOptimizer};
use serde::{Deserialize, Serialize};

/// Scalar losses of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepLosses {
    /// The objective.
    pub total: f64,
    /// Photometric term.
    pub photometric: f64,
    /// Smoothness term (before its weight).
    pub smooth: f64,
    /// Explainability term (before its weight).
    pub explain: f64,
}

/// The objective's parts of `models` on `batch` (forward only).
pub fn forward_loss(models: &TrainModels, objective: &Objective, batch: &Batch) -> LossParts {
    let disps = models.depth.forward(batch.target.clone()).0.to_vec();
    let pose = models.pose.forward(batch.target.clone(), &batch.sources);
    let pred = Predictions {
        disps,
        poses: pose.poses,
        masks: pose.masks,
    };
    objective.compute(batch.target.clone(), &batch.sources, &pred)
}

fn scalar(t: burn::tensor::Tensor<1>) -> f64 {
    f64::from(t.into_scalar::<f32>())
}

/// Runs one step with learning rate `lr`, returning the updated networks and the losses before
/// the update.
pub fn train_step(
    models: TrainModels,
    optim: &mut ModuleOptimizer,
    objective: &Objective,
    batch: &Batch,
    lr: f64,
) -> (TrainModels, StepLosses) {
    let parts = forward_loss(&models, objective, batch);
    let losses = StepLosses {
        total: scalar(parts.total.clone().detach()),
        photometric: scalar(parts.photometric.detach()),
        smooth: scalar(parts.smooth.detach()),
        explain: scalar(parts.explain.detach()),
    };
    let grads = GradientsParams::from_grads(parts.total.backward(), &models);
    (optim.step(lr, models, grads), losses)
}
