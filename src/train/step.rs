//! One optimisation step: forward both networks, the objective, backward, Adam.
//!
//! With [`super::loss::Supervision::Gt`] only the depth network runs: the pose network gets no
//! gradient and keeps its initial weights (and no optimiser state), which saves its forward and
//! backward passes; a later run with `both` on the same weights would start it from scratch.

use super::data::Batch;
use super::gt::GtPyramid;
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
    /// Ground-truth term (before its weight), with ground-truth supervision; the self-supervised
    /// parts are 0 when only ground truth supervises.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gt: Option<f64>,
}

/// The objective's parts of `models` on `batch` (forward only), self-supervised.
pub fn forward_loss(models: &TrainModels, objective: &Objective, batch: &Batch) -> LossParts {
    forward_loss_with_gt(models, objective, batch, None)
}

/// The objective's parts of `models` on `batch` with its ground truth `gt` (required when the
/// objective's supervision uses ground truth; panics without it).
pub fn forward_loss_with_gt(
    models: &TrainModels,
    objective: &Objective,
    batch: &Batch,
    gt: Option<&GtPyramid>,
) -> LossParts {
    let supervision = objective.config().supervision;
    let disps = models.depth.forward(batch.target.clone()).0.to_vec();
    let parts = if supervision.photometric() {
        let pose = models.pose.forward(batch.target.clone(), &batch.sources);
        let pred = Predictions { disps: disps.clone(), poses: pose.poses, masks: pose.masks };
        objective.compute(batch.target.clone(), &batch.sources, &pred)
    } else {
        LossParts::zero(&batch.target.device())
    };
    if !supervision.ground_truth() {
        return parts;
    }
    let gt = gt.expect("ground-truth supervision needs the batch's ground truth");
    objective.add_ground_truth(parts, &disps, gt)
}

fn scalar(t: burn::tensor::Tensor<1>) -> f64 {
    f64::from(t.into_scalar::<f32>())
}

/// Runs one self-supervised step with learning rate `lr`, returning the updated networks and the
/// losses before the update.
pub fn train_step(
    models: TrainModels,
    optim: &mut ModuleOptimizer,
    objective: &Objective,
    batch: &Batch,
    lr: f64,
) -> (TrainModels, StepLosses) {
    train_step_with_gt(models, optim, objective, batch, None, lr)
}

/// [`train_step`] with the batch's ground truth `gt` ([`forward_loss_with_gt`]).
pub fn train_step_with_gt(
    models: TrainModels,
    optim: &mut ModuleOptimizer,
    objective: &Objective,
    batch: &Batch,
    gt: Option<&GtPyramid>,
    lr: f64,
) -> (TrainModels, StepLosses) {
    let parts = forward_loss_with_gt(&models, objective, batch, gt);
    let losses = StepLosses {
        total: scalar(parts.total.clone().detach()),
        photometric: scalar(parts.photometric.detach()),
        smooth: scalar(parts.smooth.detach()),
        explain: scalar(parts.explain.detach()),
        gt: parts.gt.map(|t| scalar(t.detach())),
    };
    let grads = GradientsParams::from_grads(parts.total.backward(), &models);
    (optim.step(lr, models, grads), losses)
}
