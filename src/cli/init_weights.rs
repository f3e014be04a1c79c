//! `cylstereo init-weights`: write a randomly initialised (untrained) depth network, or a trained
//! one widened to more channels computing the same function (`--widen`).

use super::{NetShapeArgs, OutputArgs};
use anyhow::{Result, bail};
use burn::tensor::Device;
use clap::Args;
use cylstereo::depth::{DispNetConfig, WeightsInfo, check_input_size, load_weights, save_weights, widen};
use std::path::PathBuf;

/// Arguments of `init-weights`.
#[derive(Debug, Args)]
pub struct InitWeightsArgs {
    /// Output weights (.safetensors).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Channel multiplier and cylinder size.
    #[command(flatten)]
    pub net: NetShapeArgs,
    /// tan of the network cylinder's half vertical FOV; default: square pixels at the equator,
    /// π·H/W (0.785 = ±38° for 512x128).
    #[arg(long)]
    pub h_max: Option<f64>,
    /// Zero padding instead of wrap padding (the ablation).
    #[arg(long)]
    pub no_wrap: bool,
    /// Random seed of the initialisation (with --widen: of the copied channels and their shares).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Trained weights to widen to --width (Net2WiderNet: the same function with more channels,
    /// to train on with `train --init-depth`); their size, h_max and padding are kept.
    #[arg(long, value_name = "WEIGHTS", conflicts_with_all = ["size", "h_max", "no_wrap"])]
    pub widen: Option<PathBuf>,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `init-weights`.
pub fn run(args: InitWeightsArgs) -> Result<()> {
    args.net.check_width()?;
    if let Some(from) = &args.widen {
        return run_widen(&args, from);
    }
    let (w, h) = args.net.size;
    check_input_size(w as usize, h as usize).map_err(|e| anyhow::anyhow!("--size: {e}"))?;
    // Square pixels at the equator: 2·h_max/H = 2π/W.
    let h_max = args.h_max.unwrap_or(std::f64::consts::PI * f64::from(h) / f64::from(w));
    if !(h_max.is_finite() && h_max > 0.0) {
        bail!("--h-max {h_max} must be positive");
    }
    let config = DispNetConfig::new(args.net.width).with_wrap(!args.no_wrap);
    let device = Device::flex();
    device.seed(args.seed);
    let model = config.init(&device);
    let info = WeightsInfo::untrained(config, (w, h), h_max, args.seed);
    save_weights(&args.output, &model, &info, args.out.force)?;
    println!(
        "{}: untrained DispNet, width {}, {} parameters, {w}x{h}, h_max {h_max}, wrap {}",
        args.output.display(),
        args.net.width,
        burn::module::Module::num_params(&model),
        !args.no_wrap
    );
    Ok(())
}

/// `init-weights --widen FROM`.
fn run_widen(args: &InitWeightsArgs, from: &std::path::Path) -> Result<()> {
    let device = Device::flex();
    let (narrow, info) = load_weights(from, &device)?;
    let wide = widen(&narrow, args.net.width, args.seed).map_err(|e| anyhow::anyhow!("{}: {e}", from.display()))?;
    let info = WeightsInfo {
        config: DispNetConfig { width: args.net.width, ..info.config },
        training_data: format!(
            "widened from width {} to {} (Net2WiderNet, seed {}; not trained since) of {}: {}",
            info.config.width,
            args.net.width,
            args.seed,
            from.display(),
            info.training_data
        ),
        version: env!("CARGO_PKG_VERSION").to_string(),
        ..info
    };
    save_weights(&args.output, &wide, &info, args.out.force)?;
    println!(
        "{}: {} widened to width {} ({} → {} parameters, the same disparities)",
        args.output.display(),
        from.display(),
        args.net.width,
        burn::module::Module::num_params(&narrow),
        burn::module::Module::num_params(&wide)
    );
    Ok(())
}
