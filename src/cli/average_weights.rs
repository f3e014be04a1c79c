//! `cylstereo average-weights`: the parameter-wise mean of weight files, snapshots of one
//! training run ([`cylstereo::depth::average`]).

use super::WeightsOutArgs;
use anyhow::{Result, bail};
use burn::tensor::Device;
use clap::Args;
use cylstereo::depth::{WeightsInfo, average, load_weights, save_weights};
use std::path::PathBuf;

/// Arguments of `average-weights`.
#[derive(Debug, Args)]
pub struct AverageWeightsArgs {
    /// Weight files to average: snapshots of one run (`train --snapshots`), all of one width,
    /// cylinder size, h_max and padding.
    #[arg(required = true, num_args = 2..)]
    pub weights: Vec<PathBuf>,
    /// Output and record.
    #[command(flatten)]
    pub to: WeightsOutArgs,
}

/// The shape a weight file's metadata gives its network, as compared between files.
fn shape(info: &WeightsInfo) -> String {
    let (w, h) = info.input_size;
    format!("width {}, {w}x{h}, h_max {}, wrap {}", info.config.width, info.h_max, info.config.wrap)
}

/// Runs `average-weights`.
pub fn run(args: AverageWeightsArgs) -> Result<()> {
    let device = Device::flex();
    let (nets, infos): (Vec<_>, Vec<_>) =
        args.weights.iter().map(|path| load_weights(path, &device)).collect::<Result<Vec<_>, _>>()?.into_iter().unzip();
    let first = &infos[0];
    for (path, info) in args.weights.iter().zip(&infos).skip(1) {
        if shape(info) != shape(first) {
            bail!("{}: {} differs from {}'s {}", path.display(), shape(info), args.weights[0].display(), shape(first));
        }
    }
    let mean = average(&nets)?;
    let names: Vec<String> = args.weights.iter().map(|p| p.display().to_string()).collect();
    let mut record = format!(
        "mean of {} weight files (weight averaging): {}; the first's record: {}",
        names.len(),
        names.join(", "),
        first.training_data
    );
    if let Some(note) = &args.to.note {
        record += "; ";
        record += note;
    }
    let info = WeightsInfo { training_data: record, version: env!("CARGO_PKG_VERSION").to_string(), ..first.clone() };
    save_weights(&args.to.output, &mean, &info, args.to.out.force)?;
    println!("{}: mean of {} networks ({})", args.to.output.display(), nets.len(), shape(&info));
    Ok(())
}
