//! `cylstereo export-weights`: the depth network of a training run, in the depth command's
//! weights format ([`crate::depth::save_weights`]).

use super::OutputArgs;
use crate::depth::{WeightsInfo, save_weights};
use crate::train::checkpoint::load_checkpoint;
use anyhow::Result;
use burn::optim::AdamConfig;
use burn::tensor::Device;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `export-weights`.
#[derive(Debug, Args)]
pub struct ExportWeightsArgs {
    /// Run folder written by `cylstereo train`.
    pub run: PathBuf,
    /// Output weights (.safetensors).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `export-weights`.
pub fn run(args: ExportWeightsArgs) -> Result<()> {
    let device = Device::flex();
    let (state, models, _) = load_checkpoint(&args.run, &device, AdamConfig::new().init())?;
    let info = WeightsInfo {
        config: state.depth_config(),
        input_size: state.config.size,
        h_max: state.h_max,
        training_data: format!(
            "cylstereo train on {} ({} steps, seed {})",
            state.config.data.display(),
            state.step,
            state.config.seed
        ),
        version: env!("CARGO_PKG_VERSION").to_string(),
    };
    save_weights(&args.output, &models.depth, &info, args.out.force)?;
    eprintln!(
        "{}: depth network of {} after {} steps",
        args.output.display(),
        args.run.display(),
        state.step
    );
    Ok(())
}
