//! The networks trained together, as one module so one optimiser steps both.

use super::pose_net::{PoseExpNet, PoseNetConfig};
use crate::depth::{DispNet, DispNetConfig};
use burn::module::{Module, ModuleMapper, Param, ParamId};
use burn::tensor::{Device, Tensor};

/// Depth and pose networks.
#[derive(Module, Debug)]
pub struct TrainModels {
    /// The depth network (what `export-weights` writes).
    pub depth: DispNet,
    /// The pose (and explainability) network.
    pub pose: PoseExpNet,
}

/// Gives parameters the ids `0, 1, 2, …` in traversal order.
struct Renumber(u64);

impl ModuleMapper for Renumber {
    fn map_float<const D: usize>(&mut self, mut param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        param.id = ParamId::from(self.0);
        self.0 += 1;
        param
    }
}

impl TrainModels {
    /// Randomly initialised networks on `device` (seed the device first for reproducibility).
    pub fn init(depth: DispNetConfig, pose: PoseNetConfig, device: &Device) -> Self {
        Self { depth: depth.init(device), pose: pose.init(device) }.renumbered()
    }

    /// The same networks with deterministic parameter ids. The optimiser keys its state by
    /// parameter id, and loading weights creates fresh random ids, so a checkpoint's optimiser
    /// state matches the reloaded networks only through ids that depend on structure alone.
    pub fn renumbered(self) -> Self {
        self.map(&mut Renumber(0))
    }
}
