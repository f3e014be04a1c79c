//! `cylstereo synth`: render synthetic panoramic drives with ground truth in the training layout
//! (see [`crate::synth::dataset`]).

use super::{OutputArgs, parse_size, progress_bar};
use crate::synth::{DatasetConfig, write_dataset};
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Number of towns; the last one is the held-out test town (at least 2).
    #[arg(long, default_value_t = 4)]
    pub towns: usize,
    /// Drives per town (cars and bicycle helmets alternate).
    #[arg(long, default_value_t = 5)]
    pub drives: usize,
    /// Frames per drive, at 5 fps.
    #[arg(long, default_value_t = 1000)]
    pub frames: usize,
    /// Full 360° frame size WIDTHxHEIGHT of the cylindrical panoramas.
    #[arg(long, value_parser = parse_size, default_value = "512x128")]
    pub size: (u32, u32),
    /// Output folder (created; must be empty or missing unless --force).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Master seed: the same seed and flags give byte-identical files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Standard deviation of additive sensor noise on sRGB values in [0, 1] (0 = none).
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// tan of the half vertical field of view of the cylinder (1 = ±45°).
    #[arg(long, default_value_t = 1.0)]
    pub h_max: f64,
    /// Horizontal fields of view (degrees) of the crops written for every frame.
    #[arg(long, value_delimiter = ',', default_values_t = crate::synth::dataset::DEFAULT_FOVS)]
    pub fov: Vec<u32>,
    /// Minimum camera motion (m) between consecutive frames of a training sample; targets with
    /// less motion on either side are static and left out of the lists.
    #[arg(long, default_value_t = crate::synth::dataset::DEFAULT_MIN_STEP)]
    pub min_step: f64,
    /// Moving cars and people that come within this distance (m) of a drive's camera are left
    /// out of that drive, so none drives through the camera; 0 keeps them all (datasets made
    /// before this rule, e.g. the default model's).
    #[arg(long, default_value_t = crate::synth::clearance::CLEARANCE)]
    pub clearance: f64,
    /// Share of the training towns' drives listed in val.txt instead of train.txt.
    #[arg(long, default_value_t = crate::synth::dataset::DEFAULT_VAL_FRACTION)]
    pub val_fraction: f64,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `synth`.
pub fn run(args: SynthArgs) -> Result<()> {
    let cfg = DatasetConfig {
        towns: args.towns,
        drives: args.drives,
        frames: args.frames,
        width: args.size.0,
        height: args.size.1,
        h_max: args.h_max,
        seed: args.seed,
        noise: args.noise,
        fovs: args.fov,
        min_step: args.min_step,
        clearance: args.clearance,
        val_fraction: args.val_fraction,
        ..DatasetConfig::default()
    };
    cfg.validate()?;
    if !args.out.force && !is_empty_or_missing(&args.output)? {
        bail!(
            "{}: output folder exists and is not empty (pass --force to write into it)",
            args.output.display()
        );
    }
    let total = (cfg.towns * cfg.drives * cfg.frames) as u64;
    let bar = progress_bar(total, "frames");
    let start = Instant::now();
    let summary = write_dataset(&cfg, &args.output, args.out.force, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let c = summary.manifest.split.counts;
    eprintln!(
        "{}: {} frames in {secs:.1} s ({:.1} frames/s); samples: {} train, {} val, {} test",
        args.output.display(),
        summary.frames,
        summary.frames as f64 / secs.max(1e-9),
        c.train,
        c.val,
        c.test
    );
    Ok(())
}

fn is_empty_or_missing(dir: &Path) -> Result<bool> {
    if !dir.exists() {
        return Ok(true);
    }
    if !dir.is_dir() {
        bail!("{}: output exists and is not a folder", dir.display());
    }
    let mut entries = std::fs::read_dir(dir).with_context(|| format!("{}: cannot list folder", dir.display()))?;
    Ok(entries.next().is_none())
}
