//! `cylstereo export-weights`: the depth network of a training run, in the depth command's
//! weights format ([`cylstereo::depth::save_weights`]).

use super::WeightsOutArgs;
use super::train::command_line;
use anyhow::Result;
use burn::optim::AdamConfig;
use burn::tensor::Device;
use clap::Args;
use cylstereo::depth::{WeightsInfo, save_weights};
use cylstereo::train::checkpoint::{TrainState, load_checkpoint};
use cylstereo::train::config::TrainConfig;
use cylstereo::train::loss::Supervision;
use std::path::{Path, PathBuf};

/// Arguments of `export-weights`.
#[derive(Debug, Args)]
pub struct ExportWeightsArgs {
    /// Run folder written by `cylstereo train`.
    pub run: PathBuf,
    /// Output and record.
    #[command(flatten)]
    pub to: WeightsOutArgs,
}

/// What the weights' metadata records of their training: the steps done, the command that
/// retrains them (the run's configuration with the steps actually done, into a run folder
/// `RUN`, so the record does not depend on where the run lived) and `note`.
fn training_description(state: &TrainState, note: Option<&str>) -> String {
    let config = TrainConfig { steps: state.step, ..state.config.clone() };
    let how = match config.loss.supervision {
        Supervision::None => "self-supervised (SfMLearner on the cylinder)",
        Supervision::Gt => "supervised by synthetic ground-truth depth (scale-invariant log loss)",
        Supervision::Both => "self-supervised (SfMLearner on the cylinder) plus synthetic ground-truth depth",
    };
    let mut text = format!("{how} for {} steps; retrain: {}", state.step, command_line(&config, Path::new("RUN")));
    if let Some(note) = note {
        text += "; ";
        text += note;
    }
    text
}

/// Writes the depth network of the checkpoint in `run` to `output` with its training record;
/// returns the checkpoint's step.
pub fn export(run: &Path, output: &Path, note: Option<&str>, force: bool) -> Result<u64> {
    let device = Device::flex();
    let (state, models, _) = load_checkpoint(run, &device, AdamConfig::new().init())?;
    let info = WeightsInfo {
        config: state.depth_config(),
        input_size: state.config.size,
        h_max: state.h_max,
        training_data: training_description(&state, note),
        version: env!("CARGO_PKG_VERSION").to_string(),
    };
    save_weights(output, &models.depth, &info, force)?;
    Ok(state.step)
}

/// Runs `export-weights`.
pub fn run(args: ExportWeightsArgs) -> Result<()> {
    let step = export(&args.run, &args.to.output, args.to.note.as_deref(), args.to.out.force)?;
    eprintln!("{}: depth network of {} after {step} steps", args.to.output.display(), args.run.display());
    Ok(())
}
